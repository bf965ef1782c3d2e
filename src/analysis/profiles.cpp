// The velocity profile across the channel, the centreline velocity at
// several x' with its fluctuation and sampling floor, and the area flux
// through cross-sections. Sums run serially over bubbles in memory order at
// sample steps: the memory order is a function of the state only, so
// results do not depend on the thread count.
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

class VelocityProfile final : public Analysis {
 public:
  VelocityProfile(const VelocityProfileSpec& s, const AnalysisContext& c)
      : s_(s), ch_{c}, sum_(std::size_t(s.bins), 0.0), count_(std::size_t(s.bins), 0.0) {}
  std::string name() const override { return "velocity_profile"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const double Ly = ch_.c.Ly;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const double xp = ch_.xprime(sys.domain, p.x[i]);
      if (xp < s_.x_from || xp > s_.x_to) continue;
      const std::size_t b = bin_of(p.y[i] / Ly, s_.bins);
      sum_[b] += p.vx[i];
      count_[b] += 1;
    }
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t nb = std::size_t(s_.bins);
    std::vector<double> y(nb), vx(nb), scaled(nb);
    for (std::size_t b = 0; b < nb; ++b) {
      y[b] = (double(b) + 0.5) * ch_.c.Ly / double(nb);
      vx[b] = count_[b] > 0 ? sum_[b] / count_[b] : kNaN;
    }
    // Centreline value: the middle bin (odd bins) or the mean of the two.
    const double vc = nb % 2 ? vx[nb / 2] : 0.5 * (vx[nb / 2 - 1] + vx[nb / 2]);
    for (std::size_t b = 0; b < nb; ++b) scaled[b] = vx[b] / vc;
    w.write_analysis(name(), "y", y, {nb}, "<R>");
    w.write_analysis(name(), "vx", vx, {nb}, "<R>/tau");
    w.write_analysis(name(), "vx_scaled", scaled, {nb}, "1 (v_x / centreline v_x)");
    w.write_analysis(name(), "count", count_, {nb}, "bubble samples per bin");
    w.set_analysis_attr(name(), "centreline_vx", vc);
    w.set_analysis_attr(name(), "samples", double(samples_));
    if (s_.fit) {
      const PlugFit f = fit_plug_profile(y, vx, ch_.c.Ly);
      std::vector<double> curve(nb);
      for (std::size_t b = 0; b < nb; ++b)
        curve[b] = f.V - f.A * (std::exp(-y[b] / f.ell) + std::exp(-(ch_.c.Ly - y[b]) / f.ell));
      w.write_analysis(name(), "fit_vx", curve, {nb}, "<R>/tau");
      w.set_analysis_attr(name(), "fit_form", "V - A (exp(-y/l) + exp(-(Ly - y)/l))");
      w.set_analysis_attr(name(), "fit_V", f.V);
      w.set_analysis_attr(name(), "fit_A", f.A);
      w.set_analysis_attr(name(), "fit_l", f.ell);
      w.set_analysis_attr(name(), "fit_r2", f.r2);
    }
    std::ostringstream p;
    p << "{\"bins\": " << s_.bins << ", \"x_from\": " << s_.x_from << ", \"x_to\": " << s_.x_to
      << ", \"every\": " << s_.every << ", \"fit\": " << (s_.fit ? "true" : "false") << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }

 private:
  VelocityProfileSpec s_;
  Channel ch_;
  std::vector<double> sum_, count_;
  long samples_ = 0;

 public:
  void state(StateIO& a) override { a.io("sum", sum_); a.io("count", count_); a.io("samples", samples_); }
};

// Time series of one value per x' position; shared by centreline and flux.
class PerSection : public Analysis {
 protected:
  PerSection(std::vector<double> xp, double hw, long every, const AnalysisContext& c)
      : xp_(std::move(xp)), hw_(hw), every_(every), ch_{c}, series_(xp_.size()) {}
  // The value at section k (it may keep per-sample statistics of its own).
  virtual double value(std::size_t k, const System& sys) = 0;
  virtual std::string units() const = 0;
  virtual std::string extra_parameters() const { return ""; }
  // Datasets beyond the series and its moments; means[k] the time means.
  virtual void write_extra(H5mdWriter&, const std::vector<double>&) const {}
  virtual void state_extra(StateIO&) {}

 public:
  long next_sample(long step) const override { return next_multiple(step, every_); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % every_) return;
    time_.push_back(t);
    for (std::size_t k = 0; k < xp_.size(); ++k) series_[k].push_back(value(k, sys));
  }
  void write(H5mdWriter& w) const override {
    const std::size_t nk = xp_.size(), nt = time_.size();
    std::vector<double> flat(nk * nt), mean(nk), sd(nk), fluct(nk);
    for (std::size_t k = 0; k < nk; ++k) {
      for (std::size_t t = 0; t < nt; ++t) flat[k * nt + t] = series_[k][t];
      mean_std(series_[k], mean[k], sd[k]);
      fluct[k] = sd[k] / mean[k];
    }
    w.write_analysis(name(), "x_prime", xp_, {nk}, "1 ((x - H)/(Lx - H))");
    w.write_analysis(name(), "time", time_, {nt}, "tau");
    w.write_analysis(name(), "value", flat, {nk, nt}, units());
    w.write_analysis(name(), "mean", mean, {nk}, units());
    w.write_analysis(name(), "std", sd, {nk}, units());
    w.write_analysis(name(), "fluctuation", fluct, {nk}, "1 (std/mean)");
    write_extra(w, mean);
    std::ostringstream p;
    p << "{\"x_prime\": " << list(xp_) << ", \"half_width\": " << hw_ << ", \"every\": " << every_
      << extra_parameters() << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }

 protected:
  std::vector<double> xp_;
  double hw_;
  long every_;
  Channel ch_;
  std::vector<double> time_;
  std::vector<std::vector<double>> series_;

 public:
  void state(StateIO& a) override {
    a.io("time", time_); a.io("series", series_);
    state_extra(a);
  }
};

// Mean v_x of mobile bubbles with |x' - x'_k| <= half_width and
// |y - Ly/2| <= band Ly (NaN at a sample with no such bubble). Each sample
// averages n bubbles, so its std/mean over time has a sampling floor: with
// s^2 the spread of the bubbles' v_x within a sample, the mean's own noise
// is s^2/n. Written next to the fluctuation: n per sample (its time mean)
// and noise_floor = sqrt(<s^2/n>) / |<v>|, the fluctuation a steady flow
// with independent bubbles would show.
class Centreline final : public PerSection {
 public:
  Centreline(const CentrelineSpec& s, const AnalysisContext& c)
      : PerSection(s.x_prime, s.half_width, s.every, c), band_(s.band), n_sum_(xp_.size(), 0.0),
        noise_sum_(xp_.size(), 0.0), samples_(xp_.size(), 0.0) {}
  std::string name() const override { return "centreline"; }

 private:
  double value(std::size_t k, const System& sys) override {
    const auto& p = sys.p;
    double s = 0, q = 0, n = 0;
    const double yc = 0.5 * ch_.c.Ly, dy = band_ * ch_.c.Ly;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      if (std::abs(p.y[i] - yc) > dy) continue;
      if (std::abs(ch_.xprime(sys.domain, p.x[i]) - xp_[k]) > hw_) continue;
      s += p.vx[i];
      q += p.vx[i] * p.vx[i];
      n += 1;
    }
    if (n == 0) return kNaN;
    const double m = s / n;
    n_sum_[k] += n;
    if (n > 1) noise_sum_[k] += std::max(0.0, q - n * m * m) / (n - 1) / n;  // s^2 / n
    samples_[k] += 1;
    return m;
  }
  void write_extra(H5mdWriter& w, const std::vector<double>& mean) const override {
    const std::size_t nk = xp_.size();
    std::vector<double> n(nk), floor(nk);
    for (std::size_t k = 0; k < nk; ++k) {
      n[k] = samples_[k] > 0 ? n_sum_[k] / samples_[k] : kNaN;
      floor[k] = samples_[k] > 0 ? std::sqrt(noise_sum_[k] / samples_[k]) / std::abs(mean[k]) : kNaN;
    }
    w.write_analysis(name(), "bubbles_per_sample", n, {nk}, "1 (time mean of n)");
    w.write_analysis(name(), "noise_floor", floor, {nk}, "1 (sqrt(<s^2/n>)/|mean|)");
  }
  void state_extra(StateIO& a) override { a.io("n_sum", n_sum_); a.io("noise_sum", noise_sum_); a.io("samples", samples_); }
  std::string units() const override { return "<R>/tau"; }
  std::string extra_parameters() const override {
    std::ostringstream p;
    p << ", \"band\": " << band_;
    return p.str();
  }
  double band_;
  std::vector<double> n_sum_, noise_sum_, samples_;
};

// Area flux through the slab |x' - x'_k| <= half_width:
// Q = sum_i pi R_i^2 v_x,i / (slab length in x). For a plug of speed U at
// area fraction phi across the channel, Q = phi Ly U.
class Flux final : public PerSection {
 public:
  Flux(const FluxSpec& s, const AnalysisContext& c) : PerSection(s.x_prime, s.half_width, s.every, c) {}
  std::string name() const override { return "flux"; }

 private:
  double value(std::size_t k, const System& sys) override {
    const auto& p = sys.p;
    double s = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i)
      if (std::abs(ch_.xprime(sys.domain, p.x[i]) - xp_[k]) <= hw_) s += M_PI * p.radius[i] * p.radius[i] * p.vx[i];
    return s / (2 * hw_ * (ch_.c.Lx - ch_.c.H));
  }
  std::string units() const override { return "<R>^2/tau"; }
};

}  // namespace

std::unique_ptr<Analysis> make_velocity_profile(const VelocityProfileSpec& s, const AnalysisContext& c) {
  return std::make_unique<VelocityProfile>(s, c);
}
std::unique_ptr<Analysis> make_centreline(const CentrelineSpec& s, const AnalysisContext& c) {
  return std::make_unique<Centreline>(s, c);
}
std::unique_ptr<Analysis> make_flux(const FluxSpec& s, const AnalysisContext& c) { return std::make_unique<Flux>(s, c); }

namespace {
// The centreline's and the flux profile's lines: mean and fluctuation per
// x', with the centreline's sampling floor (files written before it have
// none).
void print_profile(const StoredGroup& g, const Scene&) {
  const auto xp = g.doubles("x_prime");
  const auto m = g.doubles("mean");
  const auto f = g.doubles("fluctuation");
  const bool floor = g.has("noise_floor");
  const auto noise = g.doubles("noise_floor");
  const auto nb = g.doubles("bubbles_per_sample");
  for (std::size_t k = 0; k < xp.size(); ++k) {
    std::printf("    x' = %-5g mean %-12.6g std/mean %.4g", xp[k], m[k], f[k]);
    if (floor && k < noise.size() && k < nb.size())
      std::printf("  (sampling floor %.3g from %.1f bubbles per sample)", noise[k], nb[k]);
    std::printf("\n");
  }
}
}  // namespace

extern const StoredForm kCentrelineForm{"/analysis/centreline", print_profile,
                                        {{"centreline_vx", nullptr, "mean"},
                                         {"fluctuation", nullptr, "fluctuation"},
                                         {"noise_floor", nullptr, "noise_floor"}}};
extern const StoredForm kFluxForm{"/analysis/flux", print_profile, {}};

extern const StoredForm kVelocityProfileForm{"/analysis/velocity_profile", [](const StoredGroup& g, const Scene&) {
  const auto y = g.doubles("y");
  const auto v = g.doubles("vx_scaled");
  const std::size_t stride = std::max<std::size_t>(1, y.size() / 9);
  std::printf("    centreline v_x %s; v_x/v_c", g.attr("centreline_vx").c_str());
  if (stride > 1) std::printf(" (every %zu-th of %zu bins)", stride, y.size());
  std::printf(":");
  for (std::size_t k = 0; k < y.size(); k += stride) std::printf(" %.2f", v[k]);
  std::printf("\n");
  const std::string l = g.attr("fit_l");
  if (!l.empty())
    std::printf("    plug fit V - A (e^{-y/l} + e^{-(Ly-y)/l}): V = %s, A = %s, l = %s, R^2 = %s\n",
                g.attr("fit_V").c_str(), g.attr("fit_A").c_str(), l.c_str(), g.attr("fit_r2").c_str());
}, {}};

}  // namespace foamjam
