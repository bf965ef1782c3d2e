#pragma once
// Private: the one neighbour loop. For each bubble i of a block it walks i's
// neighbour list in order, evaluates the enabled terms (template mask M) and
// writes only fx[i], fy[i]. Each pair is evaluated from both sides; the
// geometry is built from differences with an odd-symmetric wrap, so the two
// evaluations are exact negations and Newton's third law holds to the bit.
#include <cmath>
#include <cstdint>

#include "foamjam/forces/force_field.hpp"

namespace foamjam::detail {

struct LoopCtx {
  const double *x, *y, *vx, *vy, *R;
  const std::uint32_t* id;
  const std::uint32_t *off, *nb;
  double *fx, *fy;
  std::size_t n_mobile;
  Box box;
  const ForceParams* p;
};

template <unsigned M, bool E>
void pair_block(const LoopCtx& c, std::size_t i0, std::size_t i1, PairSums* acc) {
  constexpr bool kRep = M & kRepulsion, kAtt = M & kAttraction, kSmooth = M & kAttractionSmooth;
  constexpr bool kVis = M & kViscous, kExt = M & kViscousExtended;
  constexpr bool kVel = kVis || kExt;
  const ForceParams& p = *c.p;
  const double range = p.range;
  const double F0 = p.repulsion.F0;
  const double ka0 = p.attraction.alpha * p.attraction.F0;  // k_a = ka0 / Rs
  const double eps = p.attraction.eps, inv_eps2 = 1.0 / (eps * eps);
  const double w_smooth = kSmooth ? 0.25 : 0.5;
  const double bc = p.viscous.b;
  const double be = p.viscous_extended.b, eta = p.viscous_extended.eta, eps_v = p.viscous_extended.eps_v;
  const double Lx = c.box.Lx, inv_Lx = c.box.inv_Lx;
  PairSums s;
  for (std::size_t i = i0; i < i1; ++i) {
    const double xi = c.x[i], yi = c.y[i], Ri = c.R[i];
    double vxi = 0, vyi = 0;
    if constexpr (kVel) { vxi = c.vx[i]; vyi = c.vy[i]; }
    double fxi = 0, fyi = 0;
    for (std::uint32_t k = c.off[i], ke = c.off[i + 1]; k < ke; ++k) {
      const std::uint32_t j = c.nb[k];
      double dx = xi - c.x[j];
      dx -= Lx * std::nearbyint(dx * inv_Lx);
      const double dy = yi - c.y[j];
      const double r2 = dx * dx + dy * dy;
      const double Rs = Ri + c.R[j];
      const double reach = Rs + range;
      if (r2 > reach * reach) continue;
      const double d = std::sqrt(r2);
      const double delta = Rs - d;
      double nx, ny;
      if (d > 0) {
        const double inv_d = 1.0 / d;
        nx = dx * inv_d; ny = dy * inv_d;
      } else {
        // Coincident centres: a defined, antisymmetric direction.
        nx = c.id[i] < c.id[j] ? 1.0 : -1.0; ny = 0.0;
      }
      const double inv_Rs = 1.0 / Rs;
      // Each pair is met twice when both are mobile: count half each time.
      const double half = E ? (j >= c.n_mobile ? 1.0 : 0.5) : 0.0;
      double fn = 0;
      if constexpr (kRep) {
        if (delta > 0) {
          fn += F0 * inv_Rs * delta;
          if constexpr (E) { s.elastic += half * 0.5 * F0 * inv_Rs * delta * delta; s.contacts += j >= c.n_mobile ? 2 : 1; }
        }
      }
      if constexpr (kAtt) {
        if (delta <= 0 && delta >= -eps) {
          const double ka = ka0 * inv_Rs;
          const double d2 = delta * delta;
          if constexpr (kSmooth) fn += ka * delta * (1.0 - d2 * inv_eps2);
          else fn += ka * delta;
          if constexpr (E) {
            if constexpr (kSmooth) s.attractive += half * ka * (0.5 * d2 - 0.25 * d2 * d2 * inv_eps2);
            else s.attractive += half * 0.5 * ka * d2;
            s.well += half * w_smooth * ka * eps * eps;
            s.band_pairs += j >= c.n_mobile ? 2 : 1;
          }
        }
      }
      fxi += fn * nx;
      fyi += fn * ny;
      if constexpr (kVel) {
        double g = 0;
        if constexpr (kVis) { if (delta > 0) g = bc; }
        if constexpr (kExt) { if (delta <= 0 && delta >= -eps_v) g = be * eta / (eta - delta); }
        const double dvx = vxi - c.vx[j], dvy = vyi - c.vy[j];
        fxi -= g * dvx;
        fyi -= g * dvy;
        if constexpr (E) s.dissipation += half * g * (dvx * dvx + dvy * dvy);
      }
    }
    c.fx[i] = fxi;
    c.fy[i] = fyi;
  }
  // contacts and band_pairs are counted in half-pairs here; evaluate()
  // halves the totals.
  if constexpr (E) acc->add(s);
}

}  // namespace foamjam::detail
