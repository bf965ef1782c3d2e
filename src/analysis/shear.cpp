// Plane Couette: the wall shear stress, the bulk shear rate and the power balance (/analysis/shear).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/signal.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

// Sheared walls (make_shear_balance in analysis.hpp). The stress error is
// the standard error of the mean of sigma over 10 equal blocks of the
// window (the samples themselves are correlated).
class ShearBalanceAnalysis final : public Analysis {
 public:
  static constexpr int kBins = 20, kBlocks = 10;
  ShearBalanceAnalysis(const AnalysisContext& c, double U) : c_(c), vx_(kBins, 0.0), n_(kBins, 0.0) { b_.U = U; }
  std::string name() const override { return "shear"; }
  long next_sample(long step) const override { return next_multiple(step, c_.observables_every); }
  void sample(long, double, const System& sys, const Energies* e) override {
    if (!e) return;
    const double Lx = c_.Lx;
    const double top = -e->boundary.top_fx / Lx, bottom = e->boundary.bottom_fx / Lx;
    top_ += top;
    bottom_ += bottom;
    series_.push_back(0.5 * (top + bottom));
    power_ += 0.5 * b_.U * (e->boundary.bottom_fx - e->boundary.top_fx);
    dissipation_ += e->pair.dissipation;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      const std::size_t k = bin_of(sys.p.y[i] / c_.Ly, kBins);
      vx_[k] += sys.p.vx[i];
      n_[k] += 1;
    }
    count_ += 1;
  }
  void finish(long, double, const System&) override {
    b_.samples = long(count_);
    b_.shear_rate_nominal = b_.U / c_.Ly;
    if (count_ == 0) return;
    b_.stress_top = top_ / count_;
    b_.stress_bottom = bottom_ / count_;
    b_.stress = 0.5 * (b_.stress_top + b_.stress_bottom);
    b_.power_in = power_ / count_;
    b_.dissipation = dissipation_ / count_;
    // Block means of sigma: the spread of 10 block means over sqrt(10).
    const std::size_t nb = series_.size() / kBlocks;
    if (nb > 0) {
      std::vector<double> m(kBlocks, 0.0);
      for (int k = 0; k < kBlocks; ++k)
        for (std::size_t q = 0; q < nb; ++q) m[std::size_t(k)] += series_[std::size_t(k) * nb + q] / double(nb);
      double mean = 0, var = 0;
      for (double v : m) mean += v / kBlocks;
      for (double v : m) var += (v - mean) * (v - mean) / (kBlocks - 1);
      b_.stress_err = std::sqrt(var / kBlocks);
    }
    // The bulk shear rate: least squares of the bins' mean v_x against y
    // over the central half (y in [Ly/4, 3 Ly/4]).
    double sy = 0, sv = 0, syy = 0, syv = 0, w = 0;
    for (int k = 0; k < kBins; ++k) {
      const double y = (k + 0.5) * c_.Ly / kBins;
      if (n_[std::size_t(k)] == 0 || y < 0.25 * c_.Ly || y > 0.75 * c_.Ly) continue;
      const double v = vx_[std::size_t(k)] / n_[std::size_t(k)];
      sy += y; sv += v; syy += y * y; syv += y * v; w += 1;
    }
    b_.shear_rate = w >= 2 ? (w * syv - sy * sv) / (w * syy - sy * sy) : kNaN;
  }
  void write(H5mdWriter& w) const override {
    std::vector<double> y(kBins), v(kBins);
    for (int k = 0; k < kBins; ++k) {
      y[std::size_t(k)] = (k + 0.5) * c_.Ly / kBins;
      v[std::size_t(k)] = n_[std::size_t(k)] > 0 ? vx_[std::size_t(k)] / n_[std::size_t(k)] : kNaN;
    }
    w.write_analysis(name(), "y", y, {std::size_t(kBins)}, "<R>");
    w.write_analysis(name(), "vx", v, {std::size_t(kBins)}, "<R>/tau");
    w.set_analysis_attr(name(), "wall_speed", b_.U);
    w.set_analysis_attr(name(), "shear_stress", b_.stress);
    w.set_analysis_attr(name(), "shear_stress_err", b_.stress_err);
    w.set_analysis_attr(name(), "shear_stress_top", b_.stress_top);
    w.set_analysis_attr(name(), "shear_stress_bottom", b_.stress_bottom);
    w.set_analysis_attr(name(), "power_in", b_.power_in);
    w.set_analysis_attr(name(), "dissipation_rate", b_.dissipation);
    w.set_analysis_attr(name(), "shear_rate", b_.shear_rate);
    w.set_analysis_attr(name(), "shear_rate_nominal", b_.shear_rate_nominal);
    w.set_analysis_attr(name(), "samples", double(b_.samples));
  }
  const ShearBalance& balance() const { return b_; }
  void state(StateIO& a) override {
    a.io("top", top_); a.io("bottom", bottom_); a.io("power", power_); a.io("dissipation", dissipation_);
    a.io("count", count_); a.io("vx", vx_); a.io("n", n_); a.io("series", series_);
  }

 private:
  AnalysisContext c_;
  double top_ = 0, bottom_ = 0, power_ = 0, dissipation_ = 0, count_ = 0;
  std::vector<double> vx_, n_, series_;
  ShearBalance b_;
};

}  // namespace



std::unique_ptr<Analysis> make_shear_balance(const AnalysisContext& ctx, double wall_speed) {
  return std::make_unique<ShearBalanceAnalysis>(ctx, wall_speed);
}

ShearBalance shear_balance(const std::vector<std::unique_ptr<Analysis>>& analyses) {
  for (const auto& a : analyses)
    if (const auto* d = dynamic_cast<const ShearBalanceAnalysis*>(a.get())) return d->balance();
  return {};
}

extern const StoredForm kShearForm{"/analysis/shear", [](const StoredGroup& g, const Scene&) {
  auto at = [&](const char* k) { return g.attr(k); };
  std::printf("    plane Couette, U = %s: shear stress %s +- %s F0/<R> (top %s, bottom %s; %s samples)\n",
              at("wall_speed").c_str(), at("shear_stress").c_str(), at("shear_stress_err").c_str(),
              at("shear_stress_top").c_str(), at("shear_stress_bottom").c_str(), at("samples").c_str());
  std::printf("    shear rate in the bulk %s (nominal U/Ly %s) 1/tau; power in %s, dissipation %s F0 <R>/tau\n",
              at("shear_rate").c_str(), at("shear_rate_nominal").c_str(), at("power_in").c_str(),
              at("dissipation_rate").c_str());
}, {{"shear_stress", "shear_stress"}, {"shear_rate", "shear_rate"}}};

}  // namespace foamjam
