// The virial stress: totals, profiles across and along the box, wall stresses.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/forces/terms.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"
#include "analysis/pair_forces.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

// Virial stress sigma_ab = (1/A) sum_pairs f_a r_b (f the force on i from
// j, r = r_i - r_j; compressive positive, so the pressure of repelling
// bubbles is > 0) in four parts: contact (repulsion, and the wall
// backstop), attraction, viscous, and kinetic (m v_a v_b per mobile
// bubble, lab frame; under Lees-Edwards boundaries v relative to the
// affine shear flow). Pair forces come from for_each_pair_force
// (analysis/pair_forces.hpp), the evaluators the pair loop calls. Across the channel each pair is split over
// the y-bins its segment crosses (Irving-Kirkwood), so sigma_xy of a bin is
// the mean over its planes y = Y of the x-force the material below Y
// exerts on the material above, per length Lx: the bins next to the walls
// give the wall stresses. Along the box each pair sits at its midpoint.
// Wall stresses also from the forces on the fixed bubbles: bottom wall
// (y < Ly/2) tau = sum f_x / Lx, sigma_n = -sum f_y / Lx; top wall tau =
// sum f_x / Lx, sigma_n = sum f_y / Lx (both > 0 for a foam pressed on the
// walls and flowing along +x); mu_wall = tau / sigma_n.
class Stress final : public Analysis {
 public:
  static constexpr int kParts = 4, kComps = 4;  // parts: contact, attraction, viscous, kinetic; xx, xy, yx, yy
  Stress(const StressSpec& s, const AnalysisContext& c)
      : s_(s), ch_{c}, y_(std::size_t(kParts * kComps * s.bins), 0.0), x_(std::size_t(kParts * kComps * s.x_bins), 0.0),
        total_(kParts * kComps, 0.0), wall_(4, 0.0) {}
  std::string name() const override { return "stress"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const double Ly = ch_.c.Ly;
    periodic_ = sys.domain.periodic_y;
    for_each_pair_force(sys, [&](std::uint32_t, std::uint32_t j, double dx, double dy, const double (&f)[3][2]) {
      for (int q = 0; q < 3; ++q) {
        if (f[q][0] == 0 && f[q][1] == 0) continue;
        add(q, f[q][0], f[q][1], dx, dy, p.y[j], sys.domain.box_x(p.x[j] + 0.5 * dx, p.y[j] + 0.5 * dy));
      }
    });
    // The backstop pushes a bubble from the wall line (y = 0 or Ly) below
    // or above it: a contact segment from the line to the centre.
    for_each_backstop_force(sys, [&](std::size_t i, double fy, double line) {
      add(0, 0.0, fy, 0.0, p.y[i] - line, line, sys.domain.wrap_x(p.x[i]));
      wall_[fy > 0 ? 1 : 3] += fy > 0 ? fy : -fy;  // the reaction on that wall
    });
    // Under Lees-Edwards boundaries the kinetic part is that of the
    // velocity relative to the affine shear flow (the same in every image).
    const Domain& dom = sys.domain;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const double ux = dom.lees_edwards ? p.vx[i] - dom.le_rate * (p.y[i] - dom.mid_y()) : p.vx[i];
      const double mv[4] = {sys.mass * ux * ux, sys.mass * ux * p.vy[i], sys.mass * p.vy[i] * ux,
                            sys.mass * p.vy[i] * p.vy[i]};
      const std::size_t by = bin_of(dom.wrap_y(p.y[i]) / Ly, s_.bins), bx = bin_of(dom.box_x(p.x[i], p.y[i]) / ch_.c.Lx, s_.x_bins);
      for (int c = 0; c < kComps; ++c) {
        total_[std::size_t(3 * kComps + c)] += mv[c];
        y_[idx(3, by, c, s_.bins)] += mv[c];
        x_[idx(3, bx, c, s_.x_bins)] += mv[c];
      }
    }
    for (std::size_t i = p.n_mobile; i < p.size(); ++i) {
      const bool bottom = p.y[i] < sys.domain.mid_y();
      wall_[bottom ? 0 : 2] += p.fx[i];
      wall_[bottom ? 1 : 3] += bottom ? -p.fy[i] : p.fy[i];
    }
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const double Lx = ch_.c.Lx, Ly = ch_.c.Ly, n = samples_ > 0 ? double(samples_) : kNaN;
    const std::size_t nb = std::size_t(s_.bins), nxb = std::size_t(s_.x_bins);
    std::vector<double> yc(nb), xc(nxb), sy(y_.size()), sx(x_.size()), tot(total_.size());
    for (std::size_t b = 0; b < nb; ++b) yc[b] = (double(b) + 0.5) * Ly / double(nb);
    for (std::size_t b = 0; b < nxb; ++b) xc[b] = (double(b) + 0.5) * Lx / double(nxb);
    const double ay = Lx * Ly / double(nb), ax = Lx * Ly / double(nxb);
    for (std::size_t k = 0; k < y_.size(); ++k) sy[k] = y_[k] / (n * ay);
    for (std::size_t k = 0; k < x_.size(); ++k) sx[k] = x_[k] / (n * ax);
    for (std::size_t k = 0; k < total_.size(); ++k) tot[k] = total_[k] / (n * Lx * Ly);
    const std::string parts = "parts: contact, attraction, viscous, kinetic; components: xx, xy, yx, yy";
    w.write_analysis(name(), "y", yc, {nb}, "<R>");
    w.write_analysis(name(), "x", xc, {nxb}, "<R>");
    w.write_analysis(name(), "sigma_y", sy, {std::size_t(kParts), nb, std::size_t(kComps)}, "F0/<R>");
    w.write_analysis(name(), "sigma_x", sx, {std::size_t(kParts), nxb, std::size_t(kComps)}, "F0/<R>");
    w.write_analysis(name(), "sigma", tot, {std::size_t(kParts), std::size_t(kComps)}, "F0/<R>");
    w.set_analysis_attr(name(), "layout", parts);
    auto sum = [&](int c) { double s = 0; for (int q = 0; q < kParts; ++q) s += tot[std::size_t(q * kComps + c)]; return s; };
    w.set_analysis_attr(name(), "pressure", 0.5 * (sum(0) + sum(3)));
    w.set_analysis_attr(name(), "sigma_xy", sum(1));
    // The walls' stresses (a periodic box has none).
    if (!periodic_) {
      const double tb = wall_[0] / (n * Lx), nb_ = wall_[1] / (n * Lx), tt = wall_[2] / (n * Lx), nt = wall_[3] / (n * Lx);
      w.set_analysis_attr(name(), "wall_shear_bottom", tb);
      w.set_analysis_attr(name(), "wall_shear_top", tt);
      w.set_analysis_attr(name(), "wall_normal_bottom", nb_);
      w.set_analysis_attr(name(), "wall_normal_top", nt);
      w.set_analysis_attr(name(), "mu_wall", (tb + tt) / (nb_ + nt));
      w.set_analysis_attr(name(), "wall_force_x", (tb + tt) * Lx);  // = 2 Lx <tau_wall>
      // The same from the stress next to each wall (the outermost y-bins).
      double sb = 0, st = 0;
      for (int q = 0; q < kParts; ++q) {
        sb += sy[idx(q, 0, 1, s_.bins)];
        st += sy[idx(q, nb - 1, 1, s_.bins)];
      }
      w.set_analysis_attr(name(), "sigma_xy_bottom_bin", sb);
      w.set_analysis_attr(name(), "sigma_xy_top_bin", st);
    }
    w.set_analysis_attr(name(), "samples", double(samples_));
    w.set_analysis_attr(name(), "parameters", "{\"bins\": " + std::to_string(s_.bins) + ", \"x_bins\": " +
                                                  std::to_string(s_.x_bins) + ", \"every\": " + std::to_string(s_.every) + "}");
  }
  void state(StateIO& a) override {
    a.io("y", y_);
    a.io("x", x_);
    a.io("total", total_);
    a.io("wall", wall_);
    a.io("samples", samples_);
  }

 private:
  static std::size_t idx(int part, std::size_t b, int c, long n) {
    return (std::size_t(part) * std::size_t(n) + b) * kComps + std::size_t(c);
  }
  // Part q of a pair: force (fx, fy) on i, r_i - r_j = (dx, dy), y_j the
  // y of the j end, xm the x of the midpoint.
  void add(int q, double fx, double fy, double dx, double dy, double yj, double xm) {
    const double w4[4] = {fx * dx, fx * dy, fy * dx, fy * dy};
    for (int c = 0; c < kComps; ++c) total_[std::size_t(q * kComps + c)] += w4[c];
    const std::size_t bx = bin_of(xm / ch_.c.Lx, s_.x_bins);
    for (int c = 0; c < kComps; ++c) x_[idx(q, bx, c, s_.x_bins)] += w4[c];
    const double Ly = ch_.c.Ly;
    if (!periodic_) {
      spread(q, std::min(yj, yj + dy), std::max(yj, yj + dy), 0.0, w4);
      return;
    }
    // Periodic in y: from the j end in [0, Ly), a segment crossing y = 0
    // or Ly is split there, each piece weighted by its share.
    const double y0 = yj - Ly * std::floor(yj / Ly);
    const double lo = std::min(y0, y0 + dy), hi = std::max(y0, y0 + dy), len = hi - lo;
    if (lo < 0) { spread(q, lo + Ly, Ly, len, w4); spread(q, 0.0, hi, len, w4); }
    else if (hi > Ly) { spread(q, lo, Ly, len, w4); spread(q, 0.0, hi - Ly, len, w4); }
    else spread(q, lo, hi, 0.0, w4);
  }
  // Irving-Kirkwood in y: the fraction of the segment [lo, hi] in each
  // bin; for a piece of a segment of length len, its share of it (len = 0:
  // the whole segment).
  void spread(int q, double lo, double hi, double len, const double* w4) {
    const double h = ch_.c.Ly / double(s_.bins);
    const std::size_t b0 = bin_of(lo / ch_.c.Ly, s_.bins), b1 = bin_of(hi / ch_.c.Ly, s_.bins);
    const std::size_t last = std::size_t(s_.bins) - 1;
    const double whole = len > 0 ? len : hi - lo;
    for (std::size_t b = b0; b <= b1; ++b) {
      // The end bins reach past 0 and Ly (a wall bubble's centre sits on them).
      const double a = b == 0 ? lo : std::max(lo, double(b) * h), z = b == last ? hi : std::min(hi, double(b + 1) * h);
      const double frac = b1 > b0 ? (z - a) / whole : (len > 0 ? (hi - lo) / len : 1.0);
      for (int c = 0; c < kComps; ++c) y_[idx(q, b, c, s_.bins)] += frac * w4[c];
    }
  }

  StressSpec s_;
  Channel ch_;
  bool periodic_ = false;  // the domain is periodic in y (no walls)
  std::vector<double> y_, x_, total_, wall_;  // wall_: bottom tau, bottom normal, top tau, top normal (sums of forces)
  long samples_ = 0;
};

}  // namespace

std::unique_ptr<Analysis> make_stress(const StressSpec& s, const AnalysisContext& c) { return std::make_unique<Stress>(s, c); }

StaticStress conservative_stress(const System& sys) {
  StaticStress st;
  auto add = [&](double fx, double fy, double rx, double ry) {
    st.xx += fx * rx;
    st.xy += fx * ry;
    st.yy += fy * ry;
  };
  analysis_detail::for_each_pair_force(sys, [&](std::uint32_t, std::uint32_t, double dx, double dy, const double (&f)[3][2]) {
    add(f[0][0] + f[1][0], f[0][1] + f[1][1], dx, dy);
  });
  const auto& p = sys.p;
  analysis_detail::for_each_backstop_force(sys, [&](std::size_t i, double fy, double line) { add(0.0, fy, 0.0, p.y[i] - line); });
  const double inv_A = 1.0 / (sys.domain.Lx * sys.domain.Ly);
  st.xx *= inv_A;
  st.xy *= inv_A;
  st.yy *= inv_A;
  return st;
}

extern const StoredForm kStressForm{"/analysis/stress", [](const StoredGroup& g, const Scene&) {
  auto at = [&](const char* k) { return g.attr(k); };
  std::printf("    pressure %s, sigma_xy %s F0/<R> (virial, %s samples)\n", at("pressure").c_str(), at("sigma_xy").c_str(),
              at("samples").c_str());
  if (!at("wall_shear_bottom").empty())
    std::printf("    walls: shear %s / %s, normal %s / %s F0/<R> (bottom / top), mu_wall = %s\n",
                at("wall_shear_bottom").c_str(), at("wall_shear_top").c_str(), at("wall_normal_bottom").c_str(),
                at("wall_normal_top").c_str(), at("mu_wall").c_str());
  // Force balance: the x-force the walls take, 2 Lx <tau_wall>, against
  // the drive applied (both as F_d: per F0 Ly).
  const StoredGroup drive(g.path(), kDriveForm.group);
  if (!drive.attr("unit").empty() && !at("wall_force_x").empty())
    std::printf("    force balance: 2 Lx <tau_wall> = %.6g, drive applied %s (as F_d, in F0 Ly)\n",
                std::stod(at("wall_force_x")) / std::stod(drive.attr("unit")), drive.attr("F_d_realised").c_str());
}, {{"pressure", "pressure"}, {"mu_wall", "mu_wall"}}};

}  // namespace foamjam
