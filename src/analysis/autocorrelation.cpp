// The velocity autocorrelation of the bubbles' fluctuations (FFT, analysis/signal.hpp).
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
#include "analysis/mobile_slots.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

// Velocity autocorrelation: for every mobile bubble, its velocity
// fluctuation dv_i(t), sampled every `every` steps (memory: 16 bytes x
// bubbles x samples): fluctuation "instantaneous_mean" takes v_i(t) - <v>(t),
// the mean of all mobile bubbles at that sample removed; "per_bubble" takes
// v_i(t) as it is, so a motion all bubbles share (the stick-slip of the
// whole foam) stays in. At the end each bubble's autocovariance (its own
// time mean removed, in both forms; FFT, zero padded) is summed over
// bubbles, per component and for both, and normalised:
// C(lag) = sum_i <dv_i(t) . dv_i(t + lag)> / sum_i <|dv_i|^2>, C_x and C_y
// likewise with one component; a 1/e decay time for each.
class VelocityAutocorrelation final : public Analysis {
 public:
  VelocityAutocorrelation(const AutocorrelationSpec& s, const AnalysisContext& c) : s_(s), c_(c) {}
  std::string name() const override { return "autocorrelation"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const std::size_t nm = p.n_mobile;
    if (slot_.empty()) {  // fixed at the first sample
      slot_ = mobile_slots(p);
      n_ = nm;
    }
    double mx = 0, my = 0;
    if (s_.fluctuation == "instantaneous_mean") {
      for (std::size_t i = 0; i < nm; ++i) { mx += p.vx[i]; my += p.vy[i]; }
      mx /= double(nm); my /= double(nm);
    }
    const std::size_t base = vx_.size();
    vx_.resize(base + nm);
    vy_.resize(base + nm);
    for (std::size_t i = 0; i < nm; ++i) {
      vx_[base + slot_[p.id[i]]] = p.vx[i] - mx;
      vy_[base + slot_[p.id[i]]] = p.vy[i] - my;
    }
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const double dts = c_.dt * double(s_.every);
    const std::size_t L = std::min<std::size_t>(std::size_t(std::lround(s_.max_lag / dts)),
                                                samples_ > 0 ? samples_ - 1 : 0);
    // Per component: the sum over bubbles of each bubble's autocovariance.
    std::vector<double> sum[2], series(samples_);
    int k = 0;
    for (const auto* comp : {&vx_, &vy_}) {
      sum[k].assign(L + 1, 0.0);
      for (std::size_t i = 0; i < n_ && samples_ > 1; ++i) {
        for (std::size_t t = 0; t < samples_; ++t) series[t] = (*comp)[t * n_ + i];
        const auto c = autocovariance(series, L);
        for (std::size_t l = 0; l <= L && l < c.size(); ++l) sum[k][l] += c[l];
      }
      ++k;
    }
    std::vector<double> C(L + 1), Cx(L + 1), Cy(L + 1), lag(L + 1);
    const double s0 = sum[0][0] + sum[1][0];
    for (std::size_t l = 0; l <= L; ++l) {
      lag[l] = double(l) * dts;
      C[l] = s0 > 0 ? (sum[0][l] + sum[1][l]) / s0 : 0.0;
      Cx[l] = sum[0][0] > 0 ? sum[0][l] / sum[0][0] : 0.0;
      Cy[l] = sum[1][0] > 0 ? sum[1][l] / sum[1][0] : 0.0;
    }
    w.write_analysis(name(), "lag", lag, {L + 1}, "tau");
    w.write_analysis(name(), "C", C, {L + 1}, "1 (normalised)");
    w.write_analysis(name(), "C_x", Cx, {L + 1}, "1 (normalised)");
    w.write_analysis(name(), "C_y", Cy, {L + 1}, "1 (normalised)");
    w.set_analysis_attr(name(), "decay_time", decay_time(C, dts));
    w.set_analysis_attr(name(), "decay_time_x", decay_time(Cx, dts));
    w.set_analysis_attr(name(), "decay_time_y", decay_time(Cy, dts));
    w.set_analysis_attr(name(), "samples", double(samples_));
    w.set_analysis_attr(name(), "bubbles", double(n_));
    std::ostringstream p;
    p << "{\"every\": " << s_.every << ", \"max_lag\": " << s_.max_lag << ", \"fluctuation\": \"" << s_.fluctuation
      << "\", \"meaning\": \""
      << (s_.fluctuation == "per_bubble" ? "v_i, each bubble's time mean removed"
                                         : "v_i - instantaneous mean of mobile bubbles, each bubble's time mean removed")
      << "\"}";
    w.set_analysis_attr(name(), "parameters", p.str());
    w.set_analysis_attr(name(), "fluctuation", s_.fluctuation);
  }

 private:
  AutocorrelationSpec s_;
  AnalysisContext c_;
  std::vector<std::uint32_t> slot_;
  std::size_t n_ = 0, samples_ = 0;
  std::vector<double> vx_, vy_;  // [sample][bubble]

 public:
  void state(StateIO& a) override {
    a.io("slot", slot_); a.io("n", n_); a.io("samples", samples_); a.io("vx", vx_); a.io("vy", vy_);
  }
};

}  // namespace

std::unique_ptr<Analysis> make_autocorrelation(const AutocorrelationSpec& s, const AnalysisContext& c) {
  return std::make_unique<VelocityAutocorrelation>(s, c);
}

extern const StoredForm kAutocorrelationForm{"/analysis/autocorrelation", [](const StoredGroup& g, const Scene&) {
  const std::string fl = g.attr("fluctuation");
  std::printf("    1/e decay time %s tau (x: %s, y: %s; fluctuation %s; %s bubbles, %s samples)\n",
              g.attr("decay_time").c_str(), g.attr("decay_time_x").c_str(), g.attr("decay_time_y").c_str(),
              fl.empty() ? "instantaneous_mean" : fl.c_str(), g.attr("bubbles").c_str(), g.attr("samples").c_str());
}, {}};

}  // namespace foamjam
