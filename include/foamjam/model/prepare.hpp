#pragma once
// Preparation: triangular lattice with wall rows, then FIRE minimisation of
// the conservative terms (no viscous forces, no drive).
#include "foamjam/model/system.hpp"

namespace foamjam {

// Generated packing: N mobile bubbles on a triangular lattice filling the
// channel, radii from the triangular distribution (seeded by the scene's
// seed only), ids 0..N-1; the domain's wall bubbles (walls.on) get ids N.. .
Particles make_packing(const Scene& s, const Domain& dom);

// Sets the mobile bubbles' velocities as prepare.velocities asks (nothing
// for as_prepared): zero; gaussian, components drawn from the scene's seed
// (a stream of its own, not the radii's), the mean velocity removed so the
// total momentum is zero (equal masses), scaled so that sum m v^2 / 2 =
// N kinetic_energy; or the affine shear v_x = shear_rate (y - Ly/2), v_y = 0,
// y the wrapped centre. Serial, in memory order of ids: the same bits at
// any thread count.
void set_initial_velocities(System& sys, const Scene& s);

struct MinimizeResult {
  long iterations = 0;
  bool converged = false;
  double last_displacement = 0;  // max |dr| in the last iteration [<R>]
  double max_force = 0;          // max |F| at the end [F0]
};

// FIRE (Bitzek et al. 2006) with semi-implicit Euler steps and unit mass.
// Converged when, in an iteration without a FIRE restart, every displacement
// is below `tol` and every force is below tol/dt_max (so a plain steepest-
// descent step would also move less than tol). Velocities are zero after.
// Polls each iteration: throws Interrupted after SIGINT/SIGTERM and
// RunError ("timeout: ...") past the calling thread's job deadline; the
// packing is then partly minimised.
MinimizeResult minimize_fire(System& sys, double tol, long max_iter);

}  // namespace foamjam
