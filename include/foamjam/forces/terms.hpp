#pragma once
// The pair terms of the bubble model (docs/model.md), one small evaluator each.
// Pair geometry: d = |r_i - r_j|, n = (r_i - r_j)/d, Rs = R_i + R_j,
// overlap delta = Rs - d (> 0 overlapping, < 0 a gap of -delta).
// A conservative term returns the normal force on i along n (positive
// pushes i away from j) and its pair energy; a viscous term returns the
// coefficient g such that the force on i is -g (v_i - v_j).
// All are symmetric in (i, j), so the force on j is the exact negation.
#include <algorithm>
#include <array>
#include <cstdint>
#include <tuple>

#include "foamjam/core/fields.hpp"

namespace foamjam {

// Term bits: the step is compiled for the set a scene enables.
enum TermBits : unsigned {
  kRepulsion = 1u,
  kAttraction = 2u,
  kAttractionSmooth = 4u,  // with kAttraction: the smooth cutoff
  kViscous = 8u,
  kViscousExtended = 16u,
  kTermMaskCount = 32u,
};

// Each law is one evaluator, the single source of its formulas: active(delta)
// (where it acts), force(delta, inv_Rs) (normal force on i along n) and
// energy(delta, inv_Rs) for conservative laws, coefficient(delta) for
// viscous ones, and stiffness(inv_Rs) = max |dF/d delta| over the range it
// acts in (the stability bounds). The pair loop (src/forces/pair_loop.hpp),
// the stability bounds, the implicit scheme's matrix and the stress
// analysis call these, through the sums below. An evaluator carries the
// constants derived from its parameters, so a caller's arithmetic is its.

// Repulsion: F = k_r delta n for delta > 0, k_r = F0/Rs; E = k_r delta^2 / 2.
struct Repulsion {
  double F0 = 1.0;
  bool active(double delta) const { return delta > 0; }
  double force(double delta, double inv_Rs) const { return F0 * inv_Rs * delta; }
  double energy(double delta, double inv_Rs) const { return 0.5 * F0 * inv_Rs * delta * delta; }
  double stiffness(double inv_Rs) const { return F0 * inv_Rs; }
};

// Attraction in the band -eps <= delta <= 0, k_a = alpha k_r; the cutoff
// (template Smooth) is a scene choice.
//  hard (paper): F = k_a delta n, jumping from -k_a eps to 0 at the cutoff.
//    E = k_a delta^2 / 2 (the paper's "attractive energy"). The pair
//    potential U = E - k_a eps^2/2 inside the band, 0 outside, is
//    continuous, so the force is conservative (-dU/dr) away from the kink.
//    |dF/d delta| = k_a.
//  smooth (foamjam's alternative): F = k_a delta (1 - delta^2/eps^2) n,
//    continuous, equal to the hard force to first order near contact and
//    tapering to 0 at the cutoff; E = k_a (delta^2/2 - delta^4/(4 eps^2)),
//    and U = E - k_a eps^2/4 is C^1 at the cutoff. dF/d delta =
//    k_a (1 - 3 delta^2/eps^2), largest in size (2 k_a) at the band edge.
// Both E vanish at contact; well depth W = E(-eps) (hard: k_a eps^2/2,
// smooth: k_a eps^2/4) is released when a pair leaves the band.
struct Attraction {
  double F0 = 1.0, alpha = 1.0, eps = 0.1;
  // Derived constants, set by the constructor (set the parameters through
  // it, not one by one): alpha F0 and 1/eps^2.
  double ka0 = 1.0, inv_eps2 = 100.0;
  Attraction() = default;
  Attraction(double F0_, double alpha_, double eps_)
      : F0(F0_), alpha(alpha_), eps(eps_), ka0(alpha_ * F0_), inv_eps2(1.0 / (eps_ * eps_)) {}
  bool active(double delta) const { return (delta <= 0) & (delta >= -eps); }
  template <bool Smooth>
  double force(double delta, double inv_Rs) const {
    double f = ka0 * inv_Rs * delta;
    if constexpr (Smooth) f *= 1.0 - delta * delta * inv_eps2;
    return f;
  }
  template <bool Smooth>
  double energy(double delta, double inv_Rs) const {
    const double ka = ka0 * inv_Rs, d2 = delta * delta;
    if constexpr (Smooth) return ka * (0.5 * d2 - 0.25 * d2 * d2 * inv_eps2);
    return 0.5 * ka * d2;
  }
  template <bool Smooth>
  double well(double inv_Rs) const { return (Smooth ? 0.25 : 0.5) * (ka0 * inv_Rs) * eps * eps; }
  template <bool Smooth>
  double stiffness(double inv_Rs) const { return (Smooth ? 2.0 : 1.0) * (ka0 * inv_Rs); }
};

// Contact viscosity: F = -b (v_i - v_j) for delta > 0.
struct ViscousContact {
  double b = 1.0;
  bool active(double delta) const { return delta > 0; }
  double coefficient(double) const { return b; }
};

// Extended viscosity: F = -b (v_i - v_j) eta/(eta - delta) for
// -eps_v <= delta <= 0 (equal to the contact value at delta = 0). The
// min() keeps the formula finite where the law is inactive (the pair
// loop evaluates it branch-free and discards it there).
struct ViscousExtended {
  double b = 1.0, eta = 0.05, eps_v = 0.1;
  double b_eta = 0.05;  // derived, set by the constructor: b eta
  ViscousExtended() = default;
  ViscousExtended(double b_, double eta_, double eps_v_) : b(b_), eta(eta_), eps_v(eps_v_), b_eta(b_ * eta_) {}
  bool active(double delta) const { return (delta <= 0) & (delta >= -eps_v); }
  double coefficient(double delta) const { return b_eta / (eta - std::min(delta, 0.0)); }
};

// One-body terms: a force on each mobile bubble from its own state, not
// from a pair. Each is one struct: its scene section (key, doc, `on`, its
// parameters with their registry, as a scene section's), force() added to
// the bubble's force start and coefficient(), its share of the diagonal of
// the viscous coupling (the stability bounds and the implicit scheme's
// matrix; 0 for a term that does not depend on v). BodyTerms lists them:
// the scene (forces.<key>), the force start (ForceStart), the stability
// bounds, the implicit matrix and the observables (<key>_power) walk that
// list, so a new one-body term is its struct and its entry in the list.
// They act only where the drive does (EvalRequest::drive: runs, not the
// minimiser), and a scene without one compiles the start loops without them.

// Plate drag: F_i = -b_p (v_i - v_bg(y_i)), the friction of a quasi-2D foam
// against its confining plates; with a background flow v_bg it is the
// mean-field (drag against an imposed affine flow) variant of the bubble
// model. v_bg = (vx_bg + shear_rate (y - Ly/2), vy_bg).
struct PlateDrag {
  static constexpr const char* key = "plate_drag";
  static constexpr const char* doc = "one-body drag -b_p (v_i - v_bg) against the confining plates, v_bg = (vx_bg + shear_rate (y - Ly/2), vy_bg)";
  bool on = false;
  double b_p = 1.0, vx_bg = 0.0, vy_bg = 0.0, shear_rate = 0.0;
  double coefficient() const { return b_p; }
  // y_mid = y - Ly/2.
  void force(double y_mid, double vx, double vy, double& fx, double& fy) const {
    fx -= b_p * (vx - (vx_bg + shear_rate * y_mid));
    fy -= b_p * (vy - vy_bg);
  }
  FOAMJAM_FIELDS(PlateDrag,
      {"b_p", &S::b_p, "b", Range::positive(), {}, "drag coefficient per bubble"},
      {"vx_bg", &S::vx_bg, "<R>/tau", Range::any(), {}, "background velocity along x (at y = Ly/2)"},
      {"vy_bg", &S::vy_bg, "<R>/tau", Range::any(), {}, "background velocity along y"},
      {"shear_rate", &S::shear_rate, "1/tau", Range::any(), {}, "background shear d v_bg,x / dy"})
};

using BodyTerms = std::tuple<PlateDrag>;
inline constexpr std::size_t kBodyTerms = std::tuple_size_v<BodyTerms>;

inline bool any_on(const BodyTerms& b) {
  return std::apply([](const auto&... t) { return (t.on || ...); }, b);
}
// Sum of the terms' coefficients (0 when none is on).
inline double body_coefficient(const BodyTerms& b) {
  return std::apply([](const auto&... t) { return ((t.on ? t.coefficient() : 0.0) + ... + 0.0); }, b);
}
// Adds the force of every term that is on to (fx, fy).
inline void body_force(const BodyTerms& b, double y_mid, double vx, double vy, double& fx, double& fy) {
  std::apply([&](const auto&... t) { ((t.on ? t.force(y_mid, vx, vy, fx, fy) : void()), ...); }, b);
}
// Each term's force on one bubble (0 for a term that is off), in list order.
inline std::array<std::array<double, 2>, kBodyTerms> body_forces(const BodyTerms& b, double y_mid, double vx, double vy) {
  std::array<std::array<double, 2>, kBodyTerms> out{};
  std::size_t k = 0;
  std::apply([&](const auto&... t) { ((t.on ? t.force(y_mid, vx, vy, out[k][0], out[k][1]) : void(), ++k), ...); }, b);
  return out;
}

// What one pair contributes to the sampled energies (ForceParams::energy).
struct PairEnergy {
  double elastic = 0, attractive = 0, well = 0;
  bool contact = false, band = false;
};

// The pair laws' evaluators with their parameters (the pair loop keeps a
// local copy of these, the sums below take them).
struct PairLaws {
  Repulsion repulsion;
  Attraction attraction;
  ViscousContact viscous;
  ViscousExtended viscous_extended;
};

// The terms of one scene with their parameters: the step context of forces.
struct ForceParams : PairLaws {
  unsigned mask = 0;
  double range = 0;       // max interaction reach beyond contact: delta >= -range
  // Drive: F_p x_hat on mobile bubbles with 0 <= x mod Lx < edge. The
  // paper's inlet drive has edge = H; the body force edge = +inf (every
  // mobile bubble); the plug drive moves edge at each evaluation so that it
  // holds its N_d bubbles (System::set_drive).
  bool drive = false;
  double F_p = 0;         // per-bubble force [F0]
  double H = 0;           // inlet length [<R>] (also the origin of x')
  double edge = 0;        // driven where x mod Lx < edge [<R>]
  // Wall backstop stiffness kb [F0] (0: off): ForceStart::wall_backstop_fy.
  double backstop = 0;
  // The obstacle's backstop stiffness [F0] (0: off, or no obstacle):
  // Domain::obstacle_push, an extra of ForceStart::set.
  double obstacle_backstop = 0;
  // The constriction's backstop stiffness [F0] (0: off, or no
  // constriction): Domain::constriction_push, an extra of ForceStart::set,
  // in place of the straight walls' (backstop is then 0).
  double constriction_backstop = 0;
  BodyTerms body;  // the one-body terms, as the scene gives them
};

// The sums over the terms enabled in mask m: the one place the laws
// combine. The pair loop passes its compile-time mask (the tests on m
// fold away, so only the scene's terms are compiled in); the stability
// bounds and the implicit matrix pass the scene's mask at run time.
inline double normal_force(const PairLaws& fp, unsigned m, double delta, double inv_Rs) {
  // The laws' ranges do not overlap (repulsion delta > 0, attraction
  // delta <= 0), so at most one acts: a select, not a sum (one masked
  // blend in the pair loop's SIMD lanes, not two adds).
  double fn = 0;
  if (m & kAttraction) {
    const double fa = (m & kAttractionSmooth) ? fp.attraction.force<true>(delta, inv_Rs)
                                              : fp.attraction.force<false>(delta, inv_Rs);
    fn = fp.attraction.active(delta) ? fa : 0.0;
  }
  if (m & kRepulsion) fn = fp.repulsion.active(delta) ? fp.repulsion.force(delta, inv_Rs) : fn;
  return fn;
}

// The viscous coefficient g of a pair (0 when no viscous law acts): the
// force on i is -g (v_i - v_j).
inline double viscous_coefficient(const PairLaws& fp, unsigned m, double delta) {
  double g = 0;
  if (m & kViscous) g = fp.viscous.active(delta) ? fp.viscous.coefficient(delta) : 0.0;
  if (m & kViscousExtended) {
    const double ge = fp.viscous_extended.coefficient(delta);
    g = fp.viscous_extended.active(delta) ? ge : g;  // the ranges do not overlap
  }
  return g;
}
inline double viscous_coefficient(const ForceParams& fp, double delta) { return viscous_coefficient(fp, fp.mask, delta); }

// max |dF_n/d delta| of the conservative laws acting at delta.
inline double stiffness(const PairLaws& fp, unsigned m, double delta, double inv_Rs) {
  double k = 0;
  if ((m & kRepulsion) && fp.repulsion.active(delta)) k += fp.repulsion.stiffness(inv_Rs);
  if ((m & kAttraction) && fp.attraction.active(delta))
    k += (m & kAttractionSmooth) ? fp.attraction.stiffness<true>(inv_Rs) : fp.attraction.stiffness<false>(inv_Rs);
  return k;
}

inline PairEnergy pair_energy(const PairLaws& fp, unsigned m, double delta, double inv_Rs) {
  PairEnergy e;
  if ((m & kRepulsion) && fp.repulsion.active(delta)) {
    e.elastic = fp.repulsion.energy(delta, inv_Rs);
    e.contact = true;
  }
  if ((m & kAttraction) && fp.attraction.active(delta)) {
    const bool sm = m & kAttractionSmooth;
    e.attractive = sm ? fp.attraction.energy<true>(delta, inv_Rs) : fp.attraction.energy<false>(delta, inv_Rs);
    e.well = sm ? fp.attraction.well<true>(inv_Rs) : fp.attraction.well<false>(inv_Rs);
    e.band = true;
  }
  return e;
}

}  // namespace foamjam
