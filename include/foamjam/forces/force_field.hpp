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
// else 0 (Fp is 0 without the drive). Fixed bubbles start from 0.
// The wall backstop (WallsSpec::backstop) starts fy: a mobile bubble whose
// disc crosses a wall row's centre line (y < R, or y > Ly - R) is pushed
// back by kb (R - y) / R (mirror of the bubble-bubble law, kb times
// stiffer); 0 (exactly) for every other bubble, and when kb = 0.
// The one-body terms (BodyTerms, with the drive) and the obstacle's
// backstop (Domain::obstacle_push) follow, as the extras of set<E>.
struct ForceStart {
  double Fp = 0, edge = 0;
  Domain box;
  double kb = 0;
  BodyTerms body;
  bool terms_on = false;   // the one-body terms act (with the drive: runs, not the minimiser)
  double kb_obstacle = 0;  // the obstacle's backstop (always, as the walls')
  double kb_constriction = 0;  // the constriction's walls' backstop (in place of kb)
  // Which extras a loop compiles in: set<extras()>. An obstacle and a
  // constriction never come together (the scene refuses it).
  static constexpr unsigned kTerms = 1, kObstacle = 2, kConstriction = 4;
  unsigned extras() const {
    return (terms_on ? kTerms : 0u) | (kb_obstacle > 0 ? kObstacle : 0u) | (kb_constriction > 0 ? kConstriction : 0u);
  }
  double fx0(double x) const { return box.wrap_x(x) < edge ? Fp : 0.0; }
  double wall_backstop_fy(double y, double r) const {
    if (kb == 0) return 0.0;
    const double lo = r - (y - box.wall_lo()), hi = y - (box.wall_hi() - r);
    return lo > 0 ? kb * lo / r : (hi > 0 ? -kb * hi / r : 0.0);
  }
  // The start of one mobile bubble's force, with the extras E (a mask of
  // kTerms, kObstacle) compiled in: each loop is compiled per mask and
  // picks at run time, once per loop, so a scene without them computes
  // exactly as before and the SIMD loops have no branch. Inlined always:
  // it runs inside the integrators' SIMD update loops, which a call would
  // keep scalar.
  template <unsigned E>
  __attribute__((always_inline)) void set(double x, double y, double r, double vx, double vy, double& fx, double& fy) const {
    fx = fx0(x);
    fy = wall_backstop_fy(y, r);
    if constexpr ((E & kTerms) != 0) body_force(body, y - box.mid_y(), vx, vy, fx, fy);
    if constexpr ((E & kObstacle) != 0) box.obstacle_push(x, y, r, kb_obstacle, fx, fy);
    if constexpr ((E & kConstriction) != 0) box.constriction_push(x, y, r, kb_constriction, fx, fy);
  }
};

// Calls f(std::integral_constant<unsigned, E>{}) with E = st.extras(): one
// instantiation per mask.
template <class F>
decltype(auto) with_extras(const ForceStart& st, F&& f) {
  switch (st.extras()) {
    case 0: return f(std::integral_constant<unsigned, 0>{});
    case ForceStart::kTerms: return f(std::integral_constant<unsigned, ForceStart::kTerms>{});
    case ForceStart::kObstacle: return f(std::integral_constant<unsigned, ForceStart::kObstacle>{});
    case ForceStart::kTerms | ForceStart::kObstacle:
      return f(std::integral_constant<unsigned, ForceStart::kTerms | ForceStart::kObstacle>{});
    case ForceStart::kConstriction: return f(std::integral_constant<unsigned, ForceStart::kConstriction>{});
    default: return f(std::integral_constant<unsigned, ForceStart::kTerms | ForceStart::kConstriction>{});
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
    const double kbo = box.has_obstacle ? p_.obstacle_backstop : 0.0;
    const double kbc = box.has_constriction ? p_.constriction_backstop : 0.0;
    return ForceStart{drive && p_.drive ? p_.F_p : 0.0, p_.edge, box, p_.backstop, p_.body, terms, kbo, kbc};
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
  // Total force of the backstops on the mobile bubbles, the walls' (along
  // y) and the obstacle's (the fixed bubbles take their negative).
  struct BackstopForce { double wall_fx = 0, wall_fy = 0, obstacle_fx = 0, obstacle_fy = 0; };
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
