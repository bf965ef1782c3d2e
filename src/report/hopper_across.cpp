#include "report/hopper_across.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "foamjam/analysis/fits.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"

namespace foamjam::report_detail {
namespace {

std::string mean_se(const std::vector<double>& v, int digits) {
  if (v.empty()) return "-";
  double m = 0, sd = 0;
  analysis_detail::mean_std(v, m, sd);
  return fmt_num(m, digits) + (v.size() > 1 ? " +- " + fmt_num(sd / std::sqrt(double(v.size())), 2) : "");
}

}  // namespace

void HopperAcross::collect(const std::string& path, const std::string& prefix, const Scene& s) {
  const std::string g = prefix + "/analysis/outflow";
  if (!h5_exists(path, g) || !h5_exists(path, g + "/clog_start")) return;
  const auto* h = s.domain.as<HopperDomain>();
  if (!h) return;
  const std::string Fp = h5_read_attr(path, prefix + "/parameters", "F_p");
  const double g_F0 = Fp.empty() ? 0.0 : std::stod(Fp) / s.forces.repulsion.F0;
  const double w_d = (h->exit_width - 2 * s.walls.radius) / 2.0;
  const double alpha = s.forces.attraction.on ? s.forces.attraction.alpha : 0.0;
  Trial t;
  const auto start = h5_read_doubles(path, g + "/clog_start");
  t.n_start = std::stod(h5_read_attr(path, g, "n_start"));
  t.drained = h5_read_attr(path, g, "drained") == "1";
  t.lasting = h5_read_attr(path, g, "clogged") == "1";
  if (!start.empty()) {
    t.clogged = true;
    t.flowed = h5_read_doubles(path, g + "/clog_exits")[0];
    t.resumed = h5_read_doubles(path, g + "/clog_end")[0] >= 0;
    t.arch = h5_read_doubles(path, g + "/clog_arch")[0];
    t.left = h5_read_doubles(path, g + "/clog_left")[0];
  } else {
    t.flowed = std::stod(h5_read_attr(path, g, "exits"));
  }
  t.g_F0 = g_F0;
  groups_[{w_d, s.drive.F_d, alpha}].push_back(t);
}

std::vector<std::pair<double, double>> HopperAcross::survival(const std::vector<Trial>& trials) {
  std::vector<double> n;
  std::vector<bool> clogged;
  for (const auto& t : trials) { n.push_back(t.flowed); clogged.push_back(t.clogged); }
  return kaplan_meier(n, clogged);
}

void HopperAcross::print() const {
  if (groups_.empty()) return;
  std::printf("across runs: hopper clogging per (w/d, g/F0, alpha); a clog: the outflow's criterion (clog_time); "
              "P_clog: trials with a clog, binomial se; resumed: first clogs the flow broke later in the run; P_persistent: trials clogged at their end; arch, left: at the first clog; "
              "S(n): Kaplan-Meier P(more than n flowed before a clog), drained or unclogged trials censored\n");
  std::printf("  %6s %9s %6s %6s %14s %8s %14s %14s %14s %10s %8s %8s %8s\n", "w/d", "g/F0", "alpha", "trials", "P_clog", "resumed", "P_persistent",
              "arch", "left", "median n", "S(25)", "S(50)", "S(100)");
  for (const auto& [key, trials] : groups_) {
    const auto& [w_d, F_d, alpha] = key;
    double g_F0 = 0;  // the group's mean: F_p differs by about 1 % with the box
    for (const auto& t : trials) g_F0 += t.g_F0 / double(trials.size());
    std::size_t clogs = 0, resumed = 0, lasting = 0;
    for (const auto& t : trials) lasting += t.lasting;
    std::vector<double> arch, left;
    for (const auto& t : trials) {
      if (!t.clogged) continue;
      ++clogs;
      resumed += t.resumed;
      arch.push_back(t.arch);
      left.push_back(t.left);
    }
    const double n = double(trials.size()), p = double(clogs) / n, pl = double(lasting) / n;
    const auto S = survival(trials);
    auto S_at = [&](double m) {
      double v = 1;
      for (const auto& [k, s] : S) if (k <= m) v = s;
      return v;
    };
    std::string median = "-";
    for (const auto& [k, s] : S) if (s <= 0.5) { median = fmt_num(k, 4); break; }
    auto binomial = [&](double q) { return fmt_num(q, 3) + " +- " + fmt_num(std::sqrt(q * (1 - q) / n), 2); };
    std::printf("  %6.3g %9.3g %6.3g %6zu %14s %8s %14s %14s %14s %10s %8.3f %8.3f %8.3f\n", w_d, g_F0, alpha, trials.size(),
                binomial(p).c_str(), clogs ? (std::to_string(resumed) + "/" + std::to_string(clogs)).c_str() : "-",
                binomial(pl).c_str(), mean_se(arch, 3).c_str(),
                mean_se(left, 3).c_str(), median.c_str(), S_at(25), S_at(50), S_at(100));
  }
}

}  // namespace foamjam::report_detail
