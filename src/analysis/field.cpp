// The Eulerian field on a grid: velocity, density, area fraction, vorticity, flux through sections.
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

// The Eulerian field: over the measured window, every `every` steps, the
// mobile bubbles' velocities summed in the grid cell of their centre
// (cells of Lx/nx by Ly/ny; a centre outside [0, Ly) in a channel counts in
// the edge row), with their number and area. Written: the cell centres,
// the mean v_x, v_y and speed |<v>| per cell (NaN where no bubble came),
// the number density and area fraction (per cell area and sample), and the
// vorticity dv_y/dx - dv_x/dy of the mean field by central differences
// (periodic in x, and in y in a periodic box; one-sided at a channel's
// edge rows). Sections: the area flux through each segment, per sample
// sum_i pi R_i^2 (v_i . n) / (2 h) over the bubbles whose centre lies
// within h of the segment (along its normal n, between its end points),
// its mean and standard deviation over the samples; n = (y1 - y0, -(x1 -
// x0)) / length, to the right of the direction from (x0, y0) to (x1, y1)
// (a section drawn upwards counts the flow along +x).
class EulerianField final : public Analysis {
 public:
  EulerianField(const FieldSpec& s, const AnalysisContext& c)
      : s_(s), c_(c), nx_(std::size_t(s.nx)),
        ny_(std::size_t(s.ny > 0 ? s.ny : std::max(1L, std::lround(double(s.nx) * c.Ly / c.Lx)))),
        sum_(4 * nx_ * ny_, 0.0), q_(s.sections.size() / 4) {}
  std::string name() const override { return "field"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const Domain& d = sys.domain;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const std::size_t cx = bin_of(d.wrap_x(p.x[i]) / c_.Lx, long(nx_)), cy = bin_of(d.wrap_y(p.y[i]) / c_.Ly, long(ny_));
      double* cell = sum_.data() + 4 * (cy * nx_ + cx);
      cell[0] += p.vx[i];
      cell[1] += p.vy[i];
      cell[2] += 1;
      cell[3] += M_PI * p.radius[i] * p.radius[i];
    }
    const double h = s_.half_width;
    for (std::size_t k = 0; k < q_.size(); ++k) {
      const double x0 = s_.sections[4 * k] * c_.Lx, y0 = s_.sections[4 * k + 1] * c_.Ly;
      const double ex = s_.sections[4 * k + 2] * c_.Lx - x0, ey = s_.sections[4 * k + 3] * c_.Ly - y0;
      const double len = std::sqrt(ex * ex + ey * ey), nx = ey / len, ny = -ex / len;
      double q = 0;
      for (std::size_t i = 0; i < p.n_mobile; ++i) {
        const double px = d.wrap_dx(p.x[i] - x0 - 0.5 * ex) + 0.5 * ex, py = d.wrap_dy(p.y[i] - y0 - 0.5 * ey) + 0.5 * ey;
        const double along = (px * ex + py * ey) / len, across = px * nx + py * ny;
        if (along < 0 || along > len || std::abs(across) > h) continue;
        q += M_PI * p.radius[i] * p.radius[i] * (p.vx[i] * nx + p.vy[i] * ny);
      }
      q_[k].push_back(q / (2 * h));
    }
    periodic_ = d.periodic_y;
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = nx_ * ny_;
    const double hx = c_.Lx / double(nx_), hy = c_.Ly / double(ny_), ns = samples_ > 0 ? double(samples_) : kNaN;
    std::vector<double> xc(nx_), yc(ny_), vx(n), vy(n), speed(n), density(n), area(n), vort(n, kNaN);
    for (std::size_t a = 0; a < nx_; ++a) xc[a] = (double(a) + 0.5) * hx;
    for (std::size_t b = 0; b < ny_; ++b) yc[b] = (double(b) + 0.5) * hy;
    for (std::size_t k = 0; k < n; ++k) {
      const double* cell = sum_.data() + 4 * k;
      vx[k] = cell[2] > 0 ? cell[0] / cell[2] : kNaN;
      vy[k] = cell[2] > 0 ? cell[1] / cell[2] : kNaN;
      speed[k] = std::hypot(vx[k], vy[k]);
      density[k] = cell[2] / (ns * hx * hy);
      area[k] = cell[3] / (ns * hx * hy);
    }
    auto at = [&](const std::vector<double>& f, long a, long b) {
      a = (a % long(nx_) + long(nx_)) % long(nx_);
      if (periodic_) b = (b % long(ny_) + long(ny_)) % long(ny_);
      return f[std::size_t(b) * nx_ + std::size_t(a)];
    };
    for (long b = 0; b < long(ny_); ++b)
      for (long a = 0; a < long(nx_); ++a) {
        // d/dy: central, or one-sided in a channel's edge rows (and none
        // with a single row).
        const bool lo = !periodic_ && b == 0, hi = !periodic_ && b == long(ny_) - 1;
        if (ny_ < 2 || nx_ < 3) continue;
        const double dvy_dx = (at(vy, a + 1, b) - at(vy, a - 1, b)) / (2 * hx);
        const double dvx_dy = lo ? (at(vx, a, b + 1) - at(vx, a, b)) / hy
                                 : hi ? (at(vx, a, b) - at(vx, a, b - 1)) / hy : (at(vx, a, b + 1) - at(vx, a, b - 1)) / (2 * hy);
        vort[std::size_t(b) * nx_ + std::size_t(a)] = dvy_dx - dvx_dy;
      }
    const std::vector<std::size_t> shape = {ny_, nx_};
    w.write_analysis(name(), "x", xc, {nx_}, "<R>");
    w.write_analysis(name(), "y", yc, {ny_}, "<R>");
    w.write_analysis(name(), "vx", vx, shape, "<R>/tau");
    w.write_analysis(name(), "vy", vy, shape, "<R>/tau");
    w.write_analysis(name(), "speed", speed, shape, "<R>/tau");
    w.write_analysis(name(), "number_density", density, shape, "1/<R>^2");
    w.write_analysis(name(), "area_fraction", area, shape, "");
    w.write_analysis(name(), "vorticity", vort, shape, "1/tau");
    if (!q_.empty()) {
      std::vector<double> m(q_.size()), sd(q_.size());
      for (std::size_t k = 0; k < q_.size(); ++k) {
        double a = 0, b = 0;
        for (double v : q_[k]) a += v;
        a /= double(std::max<std::size_t>(1, q_[k].size()));
        for (double v : q_[k]) b += (v - a) * (v - a);
        m[k] = q_[k].empty() ? kNaN : a;
        sd[k] = q_[k].size() > 1 ? std::sqrt(b / double(q_[k].size() - 1)) : kNaN;
      }
      w.write_analysis(name(), "section_flux", m, {m.size()}, "<R>^2/tau");
      w.write_analysis(name(), "section_flux_std", sd, {sd.size()}, "<R>^2/tau");
      w.write_analysis(name(), "sections", s_.sections, {q_.size(), 4}, "");
    }
    w.set_analysis_attr(name(), "samples", double(samples_));
    w.set_analysis_attr(name(), "parameters", "{\"nx\": " + std::to_string(nx_) + ", \"ny\": " + std::to_string(ny_) +
                                                  ", \"every\": " + std::to_string(s_.every) + ", \"half_width\": " +
                                                  fmt_num(s_.half_width, 6) + "}");
  }
  void state(StateIO& a) override {
    a.io("sum", sum_);
    a.io("q", q_);
    a.io("samples", samples_);
  }

 private:
  FieldSpec s_;
  AnalysisContext c_;
  std::size_t nx_, ny_;
  std::vector<double> sum_;              // per cell: sum v_x, sum v_y, count, area
  std::vector<std::vector<double>> q_;   // per section: the flux at each sample
  bool periodic_ = false;
  long samples_ = 0;
};

}  // namespace

std::unique_ptr<Analysis> make_field(const FieldSpec& s, const AnalysisContext& c) { return std::make_unique<EulerianField>(s, c); }

extern const StoredForm kFieldForm{"/analysis/field", [](const StoredGroup& g, const Scene&) {
  const auto x = g.doubles("x"), y = g.doubles("y");
  std::printf("    %zu x %zu cells, %s samples: vx, vy, speed, number_density, area_fraction, vorticity\n", x.size(),
              y.size(), g.attr("samples").c_str());
  if (g.has("section_flux")) {
    const auto q = g.doubles("section_flux"), sd = g.doubles("section_flux_std");
    const auto sec = g.doubles("sections");
    for (std::size_t k = 0; k < q.size(); ++k)
      std::printf("    section (%g, %g)-(%g, %g): area flux %.6g (std %.3g) <R>^2/tau\n", sec[4 * k], sec[4 * k + 1],
                  sec[4 * k + 2], sec[4 * k + 3], q[k], sd[k]);
  }
}, {}};

}  // namespace foamjam
