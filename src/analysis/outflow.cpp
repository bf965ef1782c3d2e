// A hopper's outflow (/analysis/outflow): every exit, the flow rate, the
// clog and the clogging arch.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {

std::vector<std::uint32_t> find_arch(const System& sys, double x0, double x1, double band) {
  const auto& p = sys.p;
  const std::size_t n = p.size(), nm = p.n_mobile;
  const double mid = sys.domain.mid_y();
  // Memory index -> window node (mobile, box x in [x0, x1]); nodes in id order.
  std::vector<long> node(n, -1);
  std::vector<std::size_t> at;  // node -> memory index
  for (std::size_t i = 0; i < nm; ++i) {
    const double x = sys.domain.wrap_x(p.x[i]);
    if (x >= x0 && x <= x1) at.push_back(i);
  }
  std::sort(at.begin(), at.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  for (std::size_t k = 0; k < at.size(); ++k) node[at[k]] = long(k);
  std::vector<std::vector<std::size_t>> adj(at.size());
  std::vector<char> bottom(at.size(), 0), top(at.size(), 0);
  sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
    if (!(delta > -band) || (band == 0 && !(delta > 0))) return;
    const long a = node[i], b = node[j];
    if (a >= 0 && b >= 0) {
      adj[std::size_t(a)].push_back(std::size_t(b));
      adj[std::size_t(b)].push_back(std::size_t(a));
    }
    // A window bubble touching a fixed one: a wall's row below or above mid-height.
    for (const auto& [m, f] : {std::pair<long, std::uint32_t>{a, j}, std::pair<long, std::uint32_t>{b, i}})
      if (m >= 0 && p.is_fixed(f)) (p.y[f] < mid ? bottom : top)[std::size_t(m)] = 1;
  });
  for (auto& v : adj) std::sort(v.begin(), v.end());
  std::vector<long> parent(at.size(), -2);  // -2: not reached; -1: a source
  std::deque<std::size_t> q;
  for (std::size_t k = 0; k < at.size(); ++k)
    if (bottom[k]) { parent[k] = -1; q.push_back(k); }
  long end = -1;
  while (!q.empty() && end < 0) {
    const std::size_t k = q.front();
    q.pop_front();
    if (top[k]) { end = long(k); break; }
    for (std::size_t m : adj[k])
      if (parent[m] == -2) { parent[m] = long(k); q.push_back(m); }
  }
  std::vector<std::uint32_t> ids;
  for (long k = end; k >= 0; k = parent[std::size_t(k)]) ids.push_back(p.id[at[std::size_t(k)]]);
  std::reverse(ids.begin(), ids.end());
  return ids;
}

namespace {

using namespace analysis_detail;

// Each bubble is armed while it can leave: from the start if it is
// upstream of the exit line (the exit's end plus exit_distance), again
// once it re-enters the hopper's top (x below the funnel's start). An armed
// bubble whose x crosses the exit line forward between two checks leaves
// (recorded, disarmed). Checks every `every` steps of the measured window.
// A clog: clog_time since the last exit (or the window's start); the arch
// is found at the clog, in the window from one exit width upstream of the
// exit's straight part to the exit line.
class OutflowAnalysis final : public Analysis {
 public:
  OutflowAnalysis(const OutflowSpec& s, const AnalysisContext& c) : s_(s), c_(c) {}
  std::string name() const override { return "outflow"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const Domain& d = sys.domain;
    const Constriction& h = d.constriction;
    const double line = h.xb + s_.exit_distance, half = 0.5 * d.Lx;
    const auto& p = sys.p;
    if (last_.empty()) {
      t0_ = t_last_ = t;
      last_.assign(p.size(), 0.0);
      armed_.assign(p.size(), 0);
      for (std::size_t i = 0; i < p.n_mobile; ++i) {
        const double x = d.wrap_x(p.x[i]);
        last_[p.id[i]] = x;
        armed_[p.id[i]] = x < line;
      }
      return;
    }
    bool exited = false;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const std::uint32_t id = p.id[i];
      const double x = d.wrap_x(p.x[i]), x0 = last_[id];
      if (x < h.xa) armed_[id] = 1;
      if (armed_[id] && x0 < line && x >= line && x - x0 < half) {
        time_.push_back(t);
        id_.push_back(double(id));
        radius_.push_back(p.radius[i]);
        armed_[id] = 0;
        exited = true;
      }
      last_[id] = x;
    }
    t_end_ = t;
    if (exited) {
      t_last_ = t;
      // A flow that resumes (with stop off) ends the clog: its arch broke.
      clogged_ = false;
      arch_.clear();
    }
    if (!clogged_ && t - t_last_ >= s_.clog_time) {
      clogged_ = true;
      const double w = d.Ly - 2 * h.depth;
      const auto arch = find_arch(sys, h.xa + h.taper - w, line, s_.contact == "band" ? sys.ff.params().attraction.eps : 0.0);
      arch_.assign(arch.begin(), arch.end());
    }
  }
  bool stop_requested() const override { return s_.stop && clogged_; }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "exit_time", time_, {n}, "tau");
    w.write_analysis(name(), "exit_id", id_, {n}, "1");
    w.write_analysis(name(), "exit_radius", radius_, {n}, "<R>");
    w.write_analysis(name(), "arch_id", arch_, {arch_.size()}, "1");
    const double span = (clogged_ ? t_last_ : t_end_) - t0_;
    w.set_analysis_attr(name(), "exits", double(n));
    w.set_analysis_attr(name(), "flow_rate", span > 0 ? double(n) / span : kNaN);
    w.set_analysis_attr(name(), "clogged", clogged_ ? 1.0 : 0.0);
    w.set_analysis_attr(name(), "t_clog", clogged_ ? t_last_ : -1.0);
    w.set_analysis_attr(name(), "arch_size", double(arch_.size()));
    w.set_analysis_attr(name(), "parameters",
                        "{\"every\": " + std::to_string(s_.every) + ", \"exit_distance\": " + fmt_num(s_.exit_distance, 17) +
                            ", \"clog_time\": " + fmt_num(s_.clog_time, 17) + ", \"contact\": \"" + s_.contact + "\"}");
  }
  void state(StateIO& a) override {
    std::vector<double> scal = {t0_, t_last_, t_end_, clogged_ ? 1.0 : 0.0};
    std::vector<double> armed(armed_.begin(), armed_.end());
    a.io("scalars", scal); a.io("last", last_); a.io("armed", armed);
    a.io("time", time_); a.io("id", id_); a.io("radius", radius_); a.io("arch", arch_);
    if (a.loading()) {
      t0_ = scal[0]; t_last_ = scal[1]; t_end_ = scal[2]; clogged_ = scal[3] != 0;
      armed_.assign(armed.begin(), armed.end());
    }
  }

 private:
  OutflowSpec s_;
  AnalysisContext c_;
  double t0_ = 0, t_last_ = 0, t_end_ = 0;
  bool clogged_ = false;
  std::vector<double> last_;  // by id: x at the last check
  std::vector<char> armed_;   // by id
  std::vector<double> time_, id_, radius_, arch_;
};

}  // namespace

std::unique_ptr<Analysis> make_outflow(const OutflowSpec& s, const AnalysisContext& c) {
  return std::make_unique<OutflowAnalysis>(s, c);
}

extern const StoredForm kOutflowForm{"/analysis/outflow", [](const StoredGroup& g, const Scene&) {
  const bool c = g.attr("clogged") == "1";
  std::printf("    %s exits, flow rate %s per tau; %s\n", g.attr("exits").c_str(), g.attr("flow_rate").c_str(),
              c ? ("clogged after t = " + g.attr("t_clog") + ", arch of " + g.attr("arch_size") + " bubbles").c_str()
                : "no clog");
}, {{"clogged", "clogged"}, {"outflow", "exits"}, {"flow_rate", "flow_rate"}, {"arch_size", "arch_size"}}};

}  // namespace foamjam
