// Bulk simple shear under Lees-Edwards boundaries: the shear stress from
// the virial, the velocity profile of the box copies and the power
// balance (/analysis/bulk_shear).
#include <cmath>
#include <cstdio>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "analysis/common.hpp"
#include "analysis/pair_forces.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

// At every energy sample of the measured window:
//  * the shear stress tau = -sigma_xy, sigma_xy = (1/A) [sum_pairs f_x r_y
//    + sum_i m u_x u_y] (the stress analysis's convention, compressive
//    positive; f the force on i from j, r = r_i - r_j through the sheared
//    images, u = v - the affine flow), by part: contact, attraction,
//    viscous, kinetic. tau > 0 when the foam resists a positive shear.
//    Its error: the standard error of 10 block means of the window;
//  * the pressure (sigma_xx + sigma_yy)/2, all parts;
//  * the power balance: tau gamma_dot A, the work the boundaries do, against
//    the pair dissipation sum g |v_i - v_j|^2 (and the one-body terms'
//    power), which it equals on average in a steady state;
//  * v_x of the box copies (v_x - k U for a bubble k periods up) in 20
//    bins of y, and the shear rate fitted to it over the whole box (each
//    bin's mean v_x against its bubbles' mean y).
class BulkShearAnalysis final : public Analysis {
 public:
  static constexpr int kBins = 20, kBlocks = 10, kParts = 4;
  BulkShearAnalysis(const AnalysisContext& c, double rate) : c_(c), rate_(rate), vx_(kBins, 0.0), n_(kBins, 0.0) {}
  std::string name() const override { return "bulk_shear"; }
  long next_sample(long step) const override { return next_multiple(step, c_.observables_every); }
  void sample(long, double, const System& sys, const Energies* e) override {
    if (!e) return;
    const Domain& d = sys.domain;
    const auto& p = sys.p;
    const double inv_A = 1.0 / (d.Lx * d.Ly);
    double part[kParts] = {0, 0, 0, 0}, diag = 0;  // sum f_x r_y by part; sum of f_x r_x + f_y r_y
    for_each_pair_force(sys, [&](std::uint32_t, std::uint32_t, double dx, double dy, const double (&f)[3][2]) {
      for (int q = 0; q < 3; ++q) {
        part[q] += f[q][0] * dy;
        diag += f[q][0] * dx + f[q][1] * dy;
      }
    });
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const double ux = p.vx[i] - rate_ * (p.y[i] - d.mid_y());
      part[3] += sys.mass * ux * p.vy[i];
      diag += sys.mass * (ux * ux + p.vy[i] * p.vy[i]);
      const double k = floor_exact(p.y[i] * d.inv_Ly);
      const std::size_t b = bin_of((p.y[i] - d.Ly * k) / d.Ly, kBins);
      vx_[b] += p.vx[i] - d.le_U * k;
      ym_[b] += p.y[i] - d.Ly * k;
      n_[b] += 1;
    }
    double tau = 0;
    for (int q = 0; q < kParts; ++q) {
      parts_[q] += -part[q] * inv_A;
      tau += -part[q] * inv_A;
    }
    series_.push_back(tau);
    pressure_ += 0.5 * diag * inv_A;
    dissipation_ += e->pair.dissipation;
    for (double w : e->body_power) body_power_ += w;
    count_ += 1;
  }
  void write(H5mdWriter& w) const override {
    const double n = count_ > 0 ? count_ : kNaN;
    // Each bin's mean v_x against its bubbles' mean y (not the bin's
    // centre: in a layered foam the two differ), least squares over bins.
    std::vector<double> y(kBins), v(kBins), ym(kBins);
    double sy = 0, sv = 0, syy = 0, syv = 0, m = 0;
    for (std::size_t k = 0; k < std::size_t(kBins); ++k) {
      y[k] = (double(k) + 0.5) * c_.Ly / kBins;
      const bool any = n_[k] > 0;
      v[k] = any ? vx_[k] / n_[k] : kNaN;
      ym[k] = any ? ym_[k] / n_[k] : kNaN;
      if (!any) continue;
      sy += ym[k]; sv += v[k]; syy += ym[k] * ym[k]; syv += ym[k] * v[k]; m += 1;
    }
    double mean = 0, err = kNaN;
    for (double s : series_) mean += s;
    mean = series_.empty() ? kNaN : mean / double(series_.size());
    const std::size_t nb = series_.size() / kBlocks;
    if (nb > 0) {
      std::vector<double> bm(kBlocks, 0.0);
      for (int k = 0; k < kBlocks; ++k)
        for (std::size_t q = 0; q < nb; ++q) bm[std::size_t(k)] += series_[std::size_t(k) * nb + q] / double(nb);
      double bmean = 0, sd = 0;
      mean_std(bm, bmean, sd);
      err = sd / std::sqrt(double(kBlocks));
    }
    w.write_analysis(name(), "y", y, {std::size_t(kBins)}, "<R>");
    w.write_analysis(name(), "vx", v, {std::size_t(kBins)}, "<R>/tau");
    w.write_analysis(name(), "y_mean", ym, {std::size_t(kBins)}, "<R>");
    w.write_analysis(name(), "shear_stress_series", series_, {series_.size()}, "F0/<R>");
    w.set_analysis_attr(name(), "shear_rate", rate_);
    w.set_analysis_attr(name(), "shear_rate_measured", m >= 2 ? (m * syv - sy * sv) / (m * syy - sy * sy) : kNaN);
    w.set_analysis_attr(name(), "shear_stress", mean);
    w.set_analysis_attr(name(), "shear_stress_err", err);
    const char* names[kParts] = {"shear_stress_contact", "shear_stress_attraction", "shear_stress_viscous", "shear_stress_kinetic"};
    for (int q = 0; q < kParts; ++q) w.set_analysis_attr(name(), names[q], parts_[q] / n);
    w.set_analysis_attr(name(), "pressure", pressure_ / n);
    w.set_analysis_attr(name(), "power_in", mean * rate_ * c_.Lx * c_.Ly);
    w.set_analysis_attr(name(), "dissipation_rate", dissipation_ / n);
    w.set_analysis_attr(name(), "body_power", body_power_ / n);
    w.set_analysis_attr(name(), "samples", count_);
  }
  void state(StateIO& a) override {
    a.io("parts", parts_); a.io("pressure", pressure_); a.io("dissipation", dissipation_);
    a.io("body_power", body_power_); a.io("count", count_); a.io("vx", vx_); a.io("y_mean", ym_); a.io("n", n_); a.io("series", series_);
  }

 private:
  AnalysisContext c_;
  double rate_;
  std::vector<double> parts_ = std::vector<double>(kParts, 0.0);
  double pressure_ = 0, dissipation_ = 0, body_power_ = 0, count_ = 0;
  std::vector<double> vx_, ym_ = std::vector<double>(kBins, 0.0), n_, series_;
};

}  // namespace

std::unique_ptr<Analysis> make_bulk_shear(const AnalysisContext& ctx, double shear_rate) {
  return std::make_unique<BulkShearAnalysis>(ctx, shear_rate);
}

extern const StoredForm kBulkShearForm{"/analysis/bulk_shear", [](const StoredGroup& g, const Scene&) {
  auto at = [&](const char* k) { return g.attr(k); };
  std::printf("    bulk shear (Lees-Edwards), gamma_dot = %s (profile's fit %s) 1/tau: shear stress %s +- %s F0/<R> "
              "(contact %s, attraction %s, viscous %s, kinetic %s; %s samples)\n",
              at("shear_rate").c_str(), at("shear_rate_measured").c_str(), at("shear_stress").c_str(),
              at("shear_stress_err").c_str(), at("shear_stress_contact").c_str(), at("shear_stress_attraction").c_str(),
              at("shear_stress_viscous").c_str(), at("shear_stress_kinetic").c_str(), at("samples").c_str());
  std::printf("    pressure %s F0/<R>; power in tau gamma_dot A %s, pair dissipation %s, one-body terms %s F0 <R>/tau\n",
              at("pressure").c_str(), at("power_in").c_str(), at("dissipation_rate").c_str(), at("body_power").c_str());
}, {{"shear_stress", "shear_stress"}, {"shear_rate", "shear_rate"}}};

}  // namespace foamjam
