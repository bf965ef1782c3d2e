#pragma once
// The pair terms of the bubble model (MODEL.md), one small evaluator each.
// Pair geometry: d = |r_i - r_j|, n = (r_i - r_j)/d, Rs = R_i + R_j,
// overlap delta = Rs - d (> 0 overlapping, < 0 a gap of -delta).
// A conservative term returns the normal force on i along n (positive
// pushes i away from j) and its pair energy; a viscous term returns the
// coefficient g such that the force on i is -g (v_i - v_j).
// All are symmetric in (i, j), so the force on j is the exact negation.
#include <cstdint>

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

// Repulsion: F = k_r delta n for delta > 0, k_r = F0/Rs; E = k_r delta^2 / 2.
struct Repulsion {
  double F0 = 1.0;
  bool active(double delta) const { return delta > 0; }
  double normal(double delta, double inv_Rs) const { return F0 * inv_Rs * delta; }
  double energy(double delta, double inv_Rs) const { return 0.5 * F0 * inv_Rs * delta * delta; }
};

// Attraction in the band -eps <= delta <= 0, k_a = alpha k_r.
//  hard (paper): F = k_a delta n, jumping from -k_a eps to 0 at the cutoff.
//    E = k_a delta^2 / 2 (the paper's "attractive energy"). The pair
//    potential U = E - k_a eps^2/2 inside the band, 0 outside, is
//    continuous, so the force is conservative (-dU/dr) away from the kink.
//  smooth (foamjam's alternative): F = k_a delta (1 - delta^2/eps^2) n,
//    continuous, equal to the hard force to first order near contact and
//    tapering to 0 at the cutoff; E = k_a (delta^2/2 - delta^4/(4 eps^2)),
//    and U = E - k_a eps^2/4 is C^1 at the cutoff.
// Both E vanish at contact; well depth W = E(-eps) (hard: k_a eps^2/2,
// smooth: k_a eps^2/4) is released when a pair leaves the band.
struct Attraction {
  double F0 = 1.0, alpha = 1.0, eps = 0.1;
  bool active(double delta) const { return delta <= 0 && delta >= -eps; }
  double normal_hard(double delta, double inv_Rs) const { return alpha * F0 * inv_Rs * delta; }
  double energy_hard(double delta, double inv_Rs) const { return 0.5 * alpha * F0 * inv_Rs * delta * delta; }
  double normal_smooth(double delta, double inv_Rs) const {
    return alpha * F0 * inv_Rs * delta * (1.0 - delta * delta / (eps * eps));
  }
  double energy_smooth(double delta, double inv_Rs) const {
    const double d2 = delta * delta;
    return alpha * F0 * inv_Rs * (0.5 * d2 - 0.25 * d2 * d2 / (eps * eps));
  }
  double well_depth(bool smooth, double inv_Rs) const {
    return (smooth ? 0.25 : 0.5) * alpha * F0 * inv_Rs * eps * eps;
  }
};

// Contact viscosity: F = -b (v_i - v_j) for delta > 0.
struct ViscousContact {
  double b = 1.0;
  bool active(double delta) const { return delta > 0; }
  double coefficient(double) const { return b; }
};

// Extended viscosity: F = -b (v_i - v_j) eta/(eta - delta) for
// -eps_v <= delta <= 0 (equal to the contact value at delta = 0).
struct ViscousExtended {
  double b = 1.0, eta = 0.05, eps_v = 0.1;
  bool active(double delta) const { return delta <= 0 && delta >= -eps_v; }
  double coefficient(double delta) const { return b * eta / (eta - delta); }
};

// The terms of one scene with their parameters: the step context of forces.
struct ForceParams {
  unsigned mask = 0;
  Repulsion repulsion;
  Attraction attraction;
  ViscousContact viscous;
  ViscousExtended viscous_extended;
  double range = 0;       // max interaction reach beyond contact: delta >= -range
  // Drive: F_p x_hat on mobile bubbles with 0 <= x mod Lx < edge. The
  // paper's inlet drive has edge = H; the body force edge = +inf (every
  // mobile bubble); the plug drive moves edge at each evaluation so that it
  // holds its N_d bubbles (System::set_drive).
  bool drive = false;
  double F_p = 0;         // per-bubble force [F0]
  double H = 0;           // inlet length [<R>] (also the origin of x')
  double edge = 0;        // driven where x mod Lx < edge [<R>]
  // Wall backstop stiffness kb [F0] (0: off): ForceStart::fy0.
  double backstop = 0;
};

// The viscous coefficient g of a pair at overlap delta with the scene's
// terms (0 when no viscous term acts): for estimates and the implicit
// integrator's coupling matrix, equal to the pair loop's.
inline double viscous_coefficient(const ForceParams& fp, double delta) {
  if ((fp.mask & kViscous) && delta > 0) return fp.viscous.b;
  if ((fp.mask & kViscousExtended) && fp.viscous_extended.active(delta)) return fp.viscous_extended.coefficient(delta);
  return 0;
}

}  // namespace foamjam
