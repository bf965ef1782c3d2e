#pragma once
#include <type_traits>
// The force field of one scene: the enabled terms (a bit mask), their
// parameters, and one evaluation entry point. The pair loop is compiled
// once per term set (a template over the mask, src/forces/pair_loop.hpp), so
// a term the scene does not name is not in the loop at all.
#include <cstddef>
#include <vector>

#include "foamjam/core/particles.hpp"
#include "foamjam/forces/terms.hpp"
#include "foamjam/geometry/neighbours.hpp"

namespace foamjam {

// Pair-term totals of one evaluation (each pair counted once).
struct PairSums {
  double elastic = 0;      // sum 0.5 k_r delta^2 over overlapping pairs
  double attractive = 0;   // sum of the attraction energy E over band pairs
  double well = 0;         // sum of the well depth W over band pairs (U = E - W)
  double dissipation = 0;  // sum g |v_i - v_j|^2: viscous power dissipated
  long band_pairs = 0;     // pairs in the attraction band
  long contacts = 0;       // overlapping pairs (delta > 0)
  void add(const PairSums& o) {
    elastic += o.elastic; attractive += o.attractive; well += o.well;
    dissipation += o.dissipation; band_pairs += o.band_pairs; contacts += o.contacts;
  }
};

// The value each mobile bubble's force starts from before its pair
// contributions: the drive F_p in the driven region (wrapped x < edge),
// else 0 (Fp is 0 without the drive); fy from the walls' backstop. Then the
// one-body terms (BodyTerms, with the drive) and the other boundaries'
// pushes (BoundaryForces), as the extras of set<E>. Fixed bubbles start
// from 0.
struct ForceStart {
  double Fp = 0, edge = 0;
  Domain box;
  BoundaryForces bnd;
  BodyTerms body;
  bool terms_on = false;   // the one-body terms act (with the drive: runs, not the minimiser)
  // Which extras a loop compiles in: set<extras()>, the one-body terms'
  // bit and each acting boundary's (BoundaryForces::bits).
  static constexpr unsigned kTerms = 1;
  unsigned extras() const { return (terms_on ? kTerms : 0u) | bnd.bits(); }
  double fx0(double x) const { return box.wrap_x(x) < edge ? Fp : 0.0; }
  // The start of one mobile bubble's force, with the extras E compiled in:
  // each loop is compiled per mask and picks at run time, once per loop,
  // so a scene without them computes exactly as before and the SIMD loops
  // have no branch. Inlined always: it runs inside the integrators' SIMD
  // update loops, which a call would keep scalar.
  template <unsigned E>
  __attribute__((always_inline)) void set(double x, double y, double r, double vx, double vy, double& fx, double& fy) const {
    fx = fx0(x);
    fy = bnd.walls.fy(box, y, r);
    if constexpr ((E & kTerms) != 0) body_force(body, y - box.mid_y(), vx, vy, fx, fy);
    bnd.push<E>(box, x, y, r, fx, fy);
  }
  // The per-chunk boundaries' pushes over n bubbles from i0, after set<E>
  // over them: only a chunk with a bubble near the boundary computes them,
  // in a SIMD loop of their own.
  template <unsigned E, int n>
  __attribute__((always_inline)) void set_chunk(std::size_t i0, const double* x, const double* y, const double* r,
                                                double* fx, double* fy) const {
    chunk_each<E, n>(i0, x, y, r, fx, fy, std::make_index_sequence<BoundaryForces::kCount>{});
  }

 private:
  // Plain folds over an index sequence, inlined always (a lambda through
  // std::apply is not, and its call left these loops scalar).
  template <unsigned E, int n, std::size_t... K>
  __attribute__((always_inline)) void chunk_each(std::size_t i0, const double* x, const double* y, const double* r,
                                                 double* fx, double* fy, std::index_sequence<K...>) const {
    (chunk_one<E, n>(std::get<K>(bnd.all()), i0, x, y, r, fx, fy), ...);
  }
  template <unsigned E, int n, class B>
  __attribute__((always_inline)) void chunk_one(const B& b, std::size_t i0, const double* x, const double* y,
                                                const double* r, double* fx, double* fy) const {
    if constexpr (B::kPerChunk && (E & B::kBit) != 0) {
      const Domain& d = box;
      int near = 0;
#pragma omp simd reduction(| : near)
      for (int l = 0; l < n; ++l) near |= int(b.near(d, x[i0 + l], y[i0 + l], r[i0 + l]));
      if (near == 0) return;
      const B lb = b;  // a local copy, kept in registers
#pragma omp simd
      for (int l = 0; l < n; ++l) lb.push(d, x[i0 + l], y[i0 + l], r[i0 + l], fx[i0 + l], fy[i0 + l]);
    }
  }
};

// Calls f(std::integral_constant<unsigned, E>{}) with E = st.extras(): one
// instantiation per mask that can occur (an obstacle and a constriction
// never come together).
template <class F>
decltype(auto) with_extras(const ForceStart& st, F&& f) {
  constexpr unsigned T = ForceStart::kTerms, O = ObstacleBackstop::kBit, C = ConstrictionBackstop::kBit;
  switch (st.extras()) {
    case 0: return f(std::integral_constant<unsigned, 0>{});
    case T: return f(std::integral_constant<unsigned, T>{});
    case O: return f(std::integral_constant<unsigned, O>{});
    case T | O: return f(std::integral_constant<unsigned, T | O>{});
    case C: return f(std::integral_constant<unsigned, C>{});
    default: return f(std::integral_constant<unsigned, T | C>{});
  }
}

struct EvalRequest {
  unsigned mask;          // which pair terms (normally params.mask)
  bool drive = true;      // add the drive on inlet bubbles, and the one-body terms
  bool energy = false;    // also fill PairSums
  // evaluate_team only: the team has already set its share of the start
  // values (start_team, or an integrator's own loop with start(), and
  // start_fixed_team) before its last tm.sync().
  bool started = false;
};

class ForceField {
 public:
  ForceField() = default;
  explicit ForceField(const ForceParams& p) : p_(p) {}
  const ForceParams& params() const { return p_; }
  ForceParams& params() { return p_; }

  // Overwrites fx, fy of every bubble (fixed ones feel only mobile
  // neighbours and no drive). Deterministic: the result does not depend on
  // the number of threads.
  PairSums evaluate(Particles& p, const Domain& box, const NeighbourList& nl, const EvalRequest& rq) const;

  // The same evaluation as a phase of a step that runs in one parallel
  // region: every thread of the team calls it, and the forces are complete
  // after the caller's next tm.sync() (or the region's end). Before the
  // region, prepare(nl, energy) once; after it, energy_total() gives the
  // sums of an evaluation with energy. Same bits as evaluate().
  void prepare(const NeighbourList& nl, bool energy) const;
  void evaluate_team(Particles& p, const Domain& box, const NeighbourList& nl, const EvalRequest& rq,
                     const Team& tm) const;
  // The start values of the forces (the drive on inlet bubbles, else 0).
  // evaluate_team sets them itself, then meets the team at a barrier,
  // unless EvalRequest::started says the team has: the integrators set
  // their mobile bubbles' with start() in their update loops and call
  // start_fixed_team, before the barrier those loops end with anyway.
  // With drive false (the minimiser) neither the drive nor the one-body terms act.
  ForceStart start(const Domain& box, bool drive) const {
    const bool terms = drive && any_on(p_.body);
    return ForceStart{drive && p_.drive ? p_.F_p : 0.0, p_.edge, box, p_.boundary, p_.body, terms};
  }
  // This thread's share of the fixed bubbles' start values (0).
  void start_fixed_team(Particles& p, const NeighbourList& nl, const Team& tm) const;
  PairSums energy_total() const;

  // Sum over mobile bubbles of F_p v_x for driven ones: the drive's power.
  double drive_power(const Particles& p, const Domain& box) const;
  // Mobile bubbles in the driven region (wrapped x < edge).
  long driven_count(const Particles& p, const Domain& box) const;
  // Mobile bubbles with wrapped x < H (the inlet, whatever the drive mode).
  long inlet_count(const Particles& p, const Domain& box) const;
  // Total push of the backstops on the mobile bubbles (each boundary's
  // react(); the boundaries take its negative).
  BackstopForce backstop_force(const Particles& p, const Domain& box) const;
  // Power sum F_k . v_i of each one-body term k over the mobile bubbles
  // (0 for a term that is off).
  std::array<double, kBodyTerms> body_power(const Particles& p, const Domain& box) const;


 private:
  void start_range(Particles& p, const Domain& box, bool drive, std::size_t m0, std::size_t m1) const;
  void start_team(Particles& p, const Domain& box, const NeighbourList& nl, bool drive, const Team& tm) const;
  ForceParams p_;
  mutable std::vector<PairSums> partial_;
};

}  // namespace foamjam
