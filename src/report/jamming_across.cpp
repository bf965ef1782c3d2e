#include "report/jamming_across.hpp"

#include <cmath>
#include <cstdio>

#include "foamjam/analysis/fits.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"

namespace foamjam::report_detail {
namespace {

struct MeanErr {
  double mean = NAN, sd = NAN, se = NAN;
  std::size_t n = 0;
};
MeanErr mean_err(const std::vector<double>& v) {
  MeanErr r;
  r.n = v.size();
  if (v.empty()) return r;
  analysis_detail::mean_std(v, r.mean, r.sd);
  r.se = r.sd / std::sqrt(double(v.size()));
  return r;
}

std::string pm(const MeanErr& e, int digits) {
  if (e.n == 0) return "-";
  return fmt_num(e.mean, digits) + (std::isfinite(e.se) ? " +- " + fmt_num(e.se, 2) : "");
}

// The slope of log y against log x and whether three points made it.
bool log_slope(const std::vector<double>& x, const std::vector<double>& y, double& slope) {
  if (x.size() < 3) return false;
  std::vector<double> lx, ly;
  for (std::size_t k = 0; k < x.size(); ++k) { lx.push_back(std::log(x[k])); ly.push_back(std::log(y[k])); }
  slope = fit_line(lx, ly).slope;
  return true;
}

}  // namespace

void JammingAcross::collect(const std::string& path, const std::string& prefix, const Scene& s) {
  const std::string g = prefix + "/analysis/compression";
  if (!h5_exists(path, g) || h5_read_attr(path, g, "protocol") != "bisect" || h5_read_attr(path, g, "bracketed") != "1")
    return;
  auto attr = [&](const char* k) { return std::stod(h5_read_attr(path, g, k)); };
  Packing pk;
  pk.phi_c = attr("phi_c");
  pk.Z_c = attr("Z_c");
  pk.excess = std::lround(attr("excess_contacts"));
  const double thr = attr("p_threshold");
  const auto stage = h5_read_doubles(path, g + "/stage"), phi = h5_read_doubles(path, g + "/phi"),
             p = h5_read_doubles(path, g + "/pressure"), z = h5_read_doubles(path, g + "/Z_nonrattler");
  const auto G = h5_exists(path, g + "/G") ? h5_read_doubles(path, g + "/G") : std::vector<double>{};
  std::vector<double> dp, pp, dz, zz, dg, gg;
  for (std::size_t k = 0; k < stage.size(); ++k) {
    if (stage[k] != 4) continue;  // CompressStage::above
    if (!(p[k] > thr)) { ++pk.unjammed_above; continue; }
    if (!(p[k] > 100 * thr)) continue;
    dp.push_back(phi[k] - pk.phi_c);
    pp.push_back(p[k]);
    if (G.size() == stage.size() && G[k] > 0) { dg.push_back(phi[k] - pk.phi_c); gg.push_back(G[k]); }
    if (z[k] > 4) { dz.push_back(phi[k] - pk.phi_c); zz.push_back(z[k] - 4); }
  }
  pk.beta_ok = log_slope(dp, pp, pk.beta);
  pk.gamma_ok = log_slope(dz, zz, pk.gamma);
  pk.shear_ok = log_slope(dg, gg, pk.shear);
  // Built by appending (GCC 12 warns falsely, -Wrestrict, on "x" + temporary).
  std::string family = s.geometry.radii;
  family += s.geometry.bidisperse() ? " " : " w=";
  family += fmt_num(s.geometry.bidisperse() ? s.geometry.ratio : s.geometry.w, 3);
  family += ", alpha ";
  family += fmt_num(s.forces.attraction.on ? s.forces.attraction.alpha : 0.0, 3);
  family += ", ";
  family += s.forces.repulsion.law.name();
  families_[family][s.geometry.N].push_back(pk);
}

void JammingAcross::print() const {
  if (families_.empty()) return;
  std::printf("across runs: jamming points (compress, protocol bisect). phi_c: mean +- s.e. and sd over the packings; "
              "Z_c of the non-rattlers at phi_c; isostatic: packings with 2 (N' - 1) + 1 contacts; beta: p ~ (phi - "
              "phi_c)^beta, gamma: Z - 4 ~ (phi - phi_c)^gamma, G exponent: G ~ (phi - phi_c)^x (with shear_strain), per "
              "packing over its states above phi_c with p > 100 p_threshold, mean +- s.e.\n");
  std::printf("  %-34s %7s %9s %22s %10s %16s %9s %16s %16s %16s %9s\n", "family", "N", "packings", "phi_c", "sd", "Z_c",
              "isostatic", "beta", "gamma", "G exponent", "unjammed");
  for (const auto& [family, byN] : families_) {
    std::vector<double> lx, ly, w;
    for (const auto& [N, pks] : byN) {
      std::vector<double> pc, zc, be, ga, sh;
      long iso = 0, unj = 0;
      for (const auto& k : pks) {
        pc.push_back(k.phi_c);
        zc.push_back(k.Z_c);
        if (k.beta_ok) be.push_back(k.beta);
        if (k.gamma_ok) ga.push_back(k.gamma);
        if (k.shear_ok) sh.push_back(k.shear);
        iso += k.excess == 0;
        unj += k.unjammed_above;
      }
      const MeanErr e = mean_err(pc);
      std::printf("  %-34s %7ld %9zu %22s %10s %16s %9s %16s %16s %16s %9ld\n", family.c_str(), N, pks.size(),
                  pm(e, 6).c_str(), fmt_num(e.sd, 3).c_str(), pm(mean_err(zc), 5).c_str(),
                  (std::to_string(iso) + "/" + std::to_string(pks.size())).c_str(), pm(mean_err(be), 3).c_str(),
                  pm(mean_err(ga), 3).c_str(), pm(mean_err(sh), 3).c_str(), unj);
      if (e.n >= 3 && e.sd > 0) {
        lx.push_back(std::log(double(N)));
        ly.push_back(std::log(e.sd));
        w.push_back(2.0 * double(e.n - 1));  // 1 / var(log sd)
      }
    }
    if (lx.size() < 2) continue;
    // Weighted least squares of log sd against log N.
    double sw = 0, mx = 0, my = 0;
    for (std::size_t k = 0; k < lx.size(); ++k) { sw += w[k]; mx += w[k] * lx[k]; my += w[k] * ly[k]; }
    mx /= sw;
    my /= sw;
    double sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < lx.size(); ++k) { sxx += w[k] * (lx[k] - mx) * (lx[k] - mx); sxy += w[k] * (lx[k] - mx) * (ly[k] - my); }
    std::printf("  %s: width of phi_c against N: sd ~ N^-Omega, Omega = %s +- %s (%zu sizes)\n", family.c_str(),
                fmt_num(-sxy / sxx, 3).c_str(), fmt_num(1 / std::sqrt(sxx), 2).c_str(), lx.size());
  }
}

}  // namespace foamjam::report_detail
