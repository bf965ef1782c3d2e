// Jam detection on the mean v_x of the mobile bubbles, and its verdict.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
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

// Jam detection: the mean v_x of mobile bubbles is sampled every `every`
// steps, to the end of the run; once t >= transient + window, each sample
// closes a trailing window, "stuck" when its mean is below the threshold.
// "first": jammed at the first stuck window. "persistent": jammed while the
// windows have stayed stuck since the last one that was not; a stuck
// stretch that ends counts as a slip.
class Jam final : public Analysis {
 public:
  Jam(const JamSpec& s, const AnalysisContext& c)
      : s_(s), c_(c), persistent_(s.criterion.as<JamCriterion>() == JamCriterion::persistent), win_(s.window, s.threshold, c.dt, s.every) {}
  std::string name() const override { return "jam"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    time_.push_back(t);
    win_.sample(sys, c_.Lx);
    if (t + 1e-9 < c_.transient + s_.window || !win_.full()) return;
    v_.last_mean_vx = win_.mean_vx();
    v_.last_mean_flux = win_.mean_flux();
    const bool stuck = win_.stuck();
    if (v_.t_first_stuck >= 0) v_.max_mean_vx = std::max(v_.max_mean_vx, v_.last_mean_vx);
    if (stuck && v_.t_first_stuck < 0) v_.t_first_stuck = t;
    if (stuck && !v_.jammed) {
      v_.jammed = true;
      v_.t_jam = t;
    } else if (persistent_ && !stuck && v_.jammed) {
      v_.jammed = false;
      v_.t_jam = -1;
      ++v_.slips;
    }
  }
  bool stop_requested() const override { return s_.stop && !persistent_ && v_.jammed; }
  void write(H5mdWriter& w) const override {
    w.write_analysis(name(), "time", time_, {time_.size()}, "tau");
    const auto& m = win_.mean_vx_series();
    const auto& f = win_.flux_series();
    w.write_analysis(name(), "mean_vx", m, {m.size()}, "<R>/tau");
    w.write_analysis(name(), "flux", f, {f.size()}, "<R>^2/tau (sum pi R^2 v_x / Lx)");
    w.set_analysis_attr(name(), "jammed", v_.jammed ? 1.0 : 0.0);
    w.set_analysis_attr(name(), "t_jam", v_.t_jam);
    w.set_analysis_attr(name(), "t_first_stuck", v_.t_first_stuck);
    w.set_analysis_attr(name(), "slips", double(v_.slips));
    w.set_analysis_attr(name(), "last_window_mean_vx", v_.last_mean_vx);
    w.set_analysis_attr(name(), "max_window_mean_vx", v_.max_mean_vx);
    std::ostringstream p;
    p << "{\"window\": " << s_.window << ", \"threshold\": " << s_.threshold << ", \"criterion\": \"" << s_.criterion.name()
      << "\", \"stop\": " << (s_.stop ? "true" : "false") << ", \"every\": " << s_.every << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }
  const JamVerdict& verdict() const { return v_; }

 private:
  JamSpec s_;
  AnalysisContext c_;
  bool persistent_;
  JamWindow win_;
  std::vector<double> time_;
  JamVerdict v_;

 public:
  void state(StateIO& a) override {
    a.io("time", time_); a.io("mean_vx", win_.mean_vx_series()); a.io("flux", win_.flux_series());
    a.io("jammed", v_.jammed); a.io("t_jam", v_.t_jam); a.io("last_mean_vx", v_.last_mean_vx);
    a.io("last_mean_flux", v_.last_mean_flux); a.io("t_first_stuck", v_.t_first_stuck);
    a.io("slips", v_.slips); a.io("max_mean_vx", v_.max_mean_vx);
  }
};

}  // namespace

JamWindow::JamWindow(double window_tau, double threshold, double dt, long every)
    : w_(std::max<std::size_t>(1, std::size_t(std::lround(window_tau / (dt * double(every)))))), threshold_(threshold) {}

void JamWindow::sample(const System& sys, double Lx) {
  double sum = 0, flux = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    sum += sys.p.vx[i];
    flux += M_PI * sys.p.radius[i] * sys.p.radius[i] * sys.p.vx[i];
  }
  mean_vx_.push_back(sys.p.n_mobile ? sum / double(sys.p.n_mobile) : 0.0);
  flux_.push_back(flux / Lx);
}

double JamWindow::trailing(const std::vector<double>& v) const {
  const std::size_t n = std::min(v.size(), w_);
  double acc = 0;
  for (std::size_t k = v.size() - n; k < v.size(); ++k) acc += v[k];
  return n ? acc / double(n) : 0.0;
}

std::unique_ptr<Analysis> make_jam(const JamSpec& s, const AnalysisContext& c) { return std::make_unique<Jam>(s, c); }

JamVerdict jam_verdict(const std::vector<std::unique_ptr<Analysis>>& analyses) {
  for (const auto& a : analyses)
    if (const auto* j = dynamic_cast<const Jam*>(a.get())) return j->verdict();
  return {};
}

extern const StoredForm kJamForm{"/analysis/jam", [](const StoredGroup& g, const Scene&) {
  const bool j = g.attr("jammed") == "1";
  std::printf("    %s (last window mean v_x %s)\n", j ? ("jammed at t = " + g.attr("t_jam")).c_str() : "flowing",
              g.attr("last_window_mean_vx").c_str());
}, {{"jammed", "jammed"}}};

}  // namespace foamjam
