// Mean-square displacement of the mobile bubbles against lag
// (analysis.msd; docs/analysis.md), from their unwrapped positions
// (position + image * edges), so a bubble followed across a periodic
// boundary keeps its path. Every `every` steps the positions are kept in a
// ring of the last max_lag; each sample is the end of one displacement per
// lag on a grid of about 10 lags per decade (every multiple of the sample
// interval up to 10, then quasi-logarithmic, and max_lag), averaged over the bubbles and
// over every time origin in the measured window. With drift "removed" the
// mean displacement of the mobile bubbles over the same interval is taken
// off each (the advection of a driven flow); "kept": raw displacements.
// The non-Gaussian parameter in 2D: alpha_2 = <dr^4> / (2 <dr^2>^2) - 1.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/factories.hpp"
#include "analysis/mobile_slots.hpp"

namespace foamjam {
namespace {

class Msd final : public Analysis {
 public:
  Msd(const MsdSpec& s, const AnalysisContext& c) : s_(s), c_(c) {
    const double interval = double(s.every) * c.dt;
    depth_ = std::max<long>(1, long(std::floor(s.max_lag / interval + 1e-9)));
    // Lags in sample intervals: 1..10, then about 10 per decade.
    for (long l = 1; l < depth_; l = std::max(l + 1, long(std::floor(double(l) * 1.2589254117941673)))) lags_.push_back(l);
    lags_.push_back(depth_);  // max_lag itself
    const std::size_t nl = lags_.size();
    sum2_.assign(nl, 0); sum2x_.assign(nl, 0); sum2y_.assign(nl, 0); sum4_.assign(nl, 0); origins_.assign(nl, 0);
  }
  std::string name() const override { return "msd"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const std::size_t nm = p.n_mobile;
    if (slot_.empty()) {  // fixed at the first sample
      slot_ = mobile_slots(p);
      n_ = nm;
      ring_.assign(std::size_t(depth_ + 1) * 2 * n_, 0.0);
    }
    const double Lx = sys.domain.Lx, Ly = sys.domain.Ly;
    double* cur = ring_.data() + std::size_t(taken_ % (depth_ + 1)) * 2 * n_;
    for (std::size_t k = 0; k < nm; ++k) {
      const std::size_t q = slot_[p.id[k]];
      cur[2 * q] = p.x[k] + double(p.image_x[k]) * Lx;
      cur[2 * q + 1] = p.y[k] + double(p.image_y[k]) * Ly;
    }
    const bool remove = s_.drift == "removed";
    for (std::size_t li = 0; li < lags_.size(); ++li) {
      const long l = lags_[li];
      if (l > taken_) break;
      const double* old = ring_.data() + std::size_t((taken_ - l) % (depth_ + 1)) * 2 * n_;
      double mx = 0, my = 0;
      if (remove) {
        for (std::size_t q = 0; q < n_; ++q) { mx += cur[2 * q] - old[2 * q]; my += cur[2 * q + 1] - old[2 * q + 1]; }
        mx /= double(n_);
        my /= double(n_);
      }
      double s2x = 0, s2y = 0, s4 = 0;
      for (std::size_t q = 0; q < n_; ++q) {
        const double dx = cur[2 * q] - old[2 * q] - mx, dy = cur[2 * q + 1] - old[2 * q + 1] - my;
        const double r2 = dx * dx + dy * dy;
        s2x += dx * dx;
        s2y += dy * dy;
        s4 += r2 * r2;
      }
      sum2x_[li] += s2x;
      sum2y_[li] += s2y;
      sum2_[li] += s2x + s2y;
      sum4_[li] += s4;
      origins_[li] += 1;
    }
    ++taken_;
  }
  void write(H5mdWriter& w) const override {
    std::vector<double> lag, msd, mx, my, ngp, org;
    const double interval = double(s_.every) * c_.dt, n = double(n_);
    for (std::size_t li = 0; li < lags_.size(); ++li) {
      if (origins_[li] == 0) break;
      const double o = origins_[li] * n, m2 = sum2_[li] / o;
      lag.push_back(double(lags_[li]) * interval);
      msd.push_back(m2);
      mx.push_back(sum2x_[li] / o);
      my.push_back(sum2y_[li] / o);
      ngp.push_back(m2 > 0 ? sum4_[li] / o / (2 * m2 * m2) - 1 : kNaNd);
      org.push_back(origins_[li]);
    }
    const std::size_t k = lag.size();
    w.write_analysis(name(), "lag", lag, {k}, "tau");
    w.write_analysis(name(), "msd", msd, {k}, "<R>^2");
    w.write_analysis(name(), "msd_x", mx, {k}, "<R>^2");
    w.write_analysis(name(), "msd_y", my, {k}, "<R>^2");
    w.write_analysis(name(), "non_gaussian", ngp, {k}, "1 (<dr^4> / (2 <dr^2>^2) - 1)");
    w.write_analysis(name(), "origins", org, {k}, "1 (time origins averaged)");
    w.set_analysis_attr(name(), "drift", s_.drift == "removed" ? "removed: the mean displacement of the mobile bubbles over each interval is subtracted"
                                                               : "kept: raw displacements");
    w.set_analysis_attr(name(), "bubbles", double(n_));
    w.set_analysis_attr(name(), "samples", double(taken_));
    std::ostringstream par;
    par << "{\"every\": " << s_.every << ", \"max_lag\": " << s_.max_lag << ", \"drift\": \"" << s_.drift << "\"}";
    w.set_analysis_attr(name(), "parameters", par.str());
  }
  void state(StateIO& a) override {
    a.io("ring", ring_); a.io("sum2", sum2_); a.io("sum2x", sum2x_); a.io("sum2y", sum2y_); a.io("sum4", sum4_);
    a.io("origins", origins_); a.io("taken", taken_); a.io("slot", slot_); a.io("n", n_);
  }

 private:
  MsdSpec s_;
  AnalysisContext c_;
  long depth_ = 1, taken_ = 0;
  std::vector<long> lags_;
  std::vector<std::uint32_t> slot_;
  std::size_t n_ = 0;
  std::vector<double> ring_, sum2_, sum2x_, sum2y_, sum4_, origins_;
};

}  // namespace

std::unique_ptr<Analysis> make_msd(const MsdSpec& s, const AnalysisContext& c) { return std::make_unique<Msd>(s, c); }

extern const StoredForm kMsdForm{"/analysis/msd", [](const StoredGroup& g, const Scene&) {
  const auto lag = g.doubles("lag"), m = g.doubles("msd");
  const auto ng = g.doubles("non_gaussian");
  std::printf("    mean-square displacement of %s bubbles (drift %s):\n", g.attr("bubbles").c_str(),
              g.attr("drift").c_str());
  const std::size_t stride = std::max<std::size_t>(1, lag.size() / 6);
  for (std::size_t k = 0; k < lag.size(); k += stride)
    std::printf("      lag %-8.4g MSD %-12.6g <R>^2  alpha_2 %.3g\n", lag[k], m[k], ng[k]);
  if (!lag.empty() && (lag.size() - 1) % stride != 0)
    std::printf("      lag %-8.4g MSD %-12.6g <R>^2  alpha_2 %.3g\n", lag.back(), m.back(), ng.back());
}, {}};

}  // namespace foamjam
