#pragma once
// One realisation's state and the machinery that evaluates it: bubbles, domain,
// force field, neighbour list. Built from a scene once (build_system); the
// step context (ForceParams) is derived here and never sees JSON.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "foamjam/core/particles.hpp"
#include "foamjam/forces/force_field.hpp"
#include "foamjam/geometry/neighbours.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {

// The drive as applied at one state.
struct DriveSample {
  long driven = 0;                  // mobile bubbles the drive acts on
  double force = 0;                 // total applied drive, F_p * driven [F0]
};

// The force the boundaries take at one state (forces evaluated there):
// their bubbles' pair forces less their backstops' push. In a steady state
// wall_fx equals the drive's force on average: the boundaries take what
// the drive puts in.
struct BoundarySample {
  double wall_fx = 0, wall_fy = 0;  // total force on the fixed bubbles [F0]
  // The obstacle's part of it (0 without one): drag (x) and lift (y).
  double obstacle_fx = 0, obstacle_fy = 0;
  // Sheared walls only (0 otherwise): the x-force on the top and on the
  // bottom row.
  double top_fx = 0, bottom_fx = 0;
};

struct Energies {
  double kinetic = 0;
  PairSums pair;
  double drive_power = 0;
  DriveSample drive;
  BoundarySample boundary;
  std::array<double, kBodyTerms> body_power{};  // F_k . v summed over mobile bubbles, per one-body term
};

// How the drive picks its bubbles and sets F_p (forces.drive.mode, N_d):
//  inlet: the paper's; bubbles with x mod Lx < H, F_p = F_d F0 Ly / N_d,
//    N_d counted once after preparation (the total falls when the inlet thins);
//  inlet_instantaneous: the same region, F_p = F_d F0 Ly / N_d(t) at each
//    evaluation (the total holds while the inlet holds a bubble);
//  body: every mobile bubble, F_p = F_d F0 Ly / N_mobile (a pressure gradient);
//  plug: the N_d mobile bubbles with the smallest x mod Lx (N_d as for
//    inlet), F_p = F_d F0 Ly / N_d: the driven region stretches downstream
//    when the inlet thins, so the total holds at every drive.
enum class DriveMode { inlet, inlet_instantaneous, body, plug };
DriveMode drive_mode_of(const Scene& s);

// What a hopper's outlet (Domain::outlet) has done: every exit (the step's
// time, id, radius, in id order within a check) and the bookkeeping of its
// checks. System::apply_outlet writes it; the outflow analysis reads it.
struct OutletLog {
  std::vector<double> time, id, radius;  // every recorded exit
  long discarded = 0;    // bubbles removed or moved without an exit: downstream of the exit's end at the start
  long reinserted = 0;   // reinsertions so far
  long draws = 0;        // searches for a free spot so far (each one's candidates are drawn from the scene's seed and this count)
  // A reinsert outlet's bubbles waiting for a free spot at the top (in the
  // order they left): id, radius, the image counts they will have.
  std::vector<double> queue_id, queue_radius, queue_image, queue_image_y;
  bool started = false;  // the first check has set last and armed
  std::vector<double> last;  // by id: the unwrapped x at the last check (NaN: left the simulation)
  std::vector<char> armed;   // by id: its next crossing of the line is an exit
  std::size_t bytes() const {
    return 8 * (time.capacity() + id.capacity() + radius.capacity() + last.capacity() + queue_id.capacity() +
                queue_radius.capacity() + queue_image.capacity() + queue_image_y.capacity()) +
           armed.capacity();
  }
};

// Per-bubble sums over the listed pairs (System::local_rates): K_i, the
// Gershgorin row bound of the conservative stiffness, and B_ii, the diagonal
// of the viscous coupling.
struct LocalRates { std::vector<double> K, B; };

class System {
 public:
  Particles p;
  Domain domain;
  ForceField ff;
  NeighbourList nl;
  double mass = 1;
  double skin = 0.3;
  long sort_every = 8;       // re-sort by cell at every k-th list build
  DriveMode drive_mode = DriveMode::inlet;
  long driven_initial = 0;   // N_d: the drive's bubble count after preparation
  double drive_total = 0;    // nominal total drive F_d F0 Ly [F0]
  // The modes whose F_p or region follow the state: update_drive() runs
  // before every force evaluation.
  bool drive_follows_state() const {
    return drive_mode == DriveMode::inlet_instantaneous || drive_mode == DriveMode::plug;
  }
  // Sets F_p (inlet_instantaneous) or the region's edge (plug) from the
  // current positions; serial, deterministic.
  void update_drive();
  // F0 Ly: the drive's unit, so that F_d = total / drive_unit().
  double drive_unit() const { return ff.params().repulsion.F0 * domain.Ly; }
  // The drive and the wall forces at the current state; the forces must be
  // evaluated there.
  DriveSample drive_sample() const;
  BoundarySample boundary_sample() const;

  // Rebuild the neighbour list when the two largest displacements since
  // the last build add up to more than the skin (ListRebuild::if_moved),
  // or at once (now). With ListOrder::sort_when_due every sort_every-th
  // build also re-sorts the bubbles by cell (a sort costs about one list
  // build and keeps neighbours close in memory; bubbles move less than a
  // skin between builds, so memory order decays slowly); keep: the memory
  // order stays (a rebuild mid-step). Returns whether it rebuilt.
  enum class ListOrder { keep, sort_when_due };
  enum class ListRebuild { if_moved, now };
  bool refresh_neighbours(ListOrder order, ListRebuild when = ListRebuild::if_moved);
  // A sort was due but every build since was an in-place one (a rebuild
  // mid-step, which must not reorder): sort_every builds without a sort.
  // The step then ends with a sorted rebuild, else the memory order drifts
  // from the cell order without bound as the foam flows, and with it each
  // thread's index range from its strips (the step slows as it drifts).
  bool sort_overdue() const { return nl.builds_since_sort() >= sort_every; }
  // Whether a step may end with the current list, given the two largest
  // squared displacements since its build: still valid, no sort overdue.
  bool keeps_list(const Top2& disp2) const { return nl.valid_for_squared(disp2) && !sort_overdue(); }
  // At the end of a step: unless keeps_list(disp2), rebuild (sorted when
  // due, as refresh_neighbours(ListOrder::sort_when_due, ListRebuild::now)).
  bool refresh_neighbours_known(const Top2& disp2);
  // Forces on every bubble at the current state with the scene's terms;
  // pair energy sums if asked.
  PairSums compute_forces(bool energy);
  // compute_forces as a phase of a step running in one parallel region
  // (Team): prepare_forces(energy) before the region, compute_forces_team
  // on every thread (forces complete after the next tm.sync() or the
  // region's end), force_sums() after it for the energy sums.
  void prepare_forces(bool energy) const { ff.prepare(nl, energy); }
  // started: the team has set the start values of the forces at the
  // current positions before its last tm.sync(): each thread those of its
  // owned mobile bubbles (force_start()) and start_fixed_team. Ignored with
  // a drive that follows the state (drive_follows_state()).
  void compute_forces_team(const Team& tm, bool energy, bool started = false);
  ForceStart force_start() const { return ff.start(domain, true); }
  void start_fixed_team(const Team& tm) { ff.start_fixed_team(p, nl, tm); }
  // A sorted build in the canonical order (output.frames_exact) and the
  // forces at the state: afterwards the system is what a run started from
  // a frame of it builds (prepare_from_frame).
  void canonicalise();
  // Lees-Edwards: the images' offset at the next evaluations' time (one
  // thread, before the barrier that precedes them), and the list told.
  void advance_shear(double dt) {
    domain.advance_shear(dt);
    nl.note_shear(domain);
  }
  PairSums force_sums() const { return ff.energy_total(); }
  // Forces with a chosen term set and no drive (used by the minimiser).
  PairSums compute_forces_masked(unsigned mask, bool drive, bool energy);
  double kinetic_energy() const;
  // The state a restart needs (bubbles, list, drive bookkeeping).
  void state(StateIO& a);
  Energies energies();  // evaluates forces with energy sums
  // The energies at the current state given its pair sums (from the
  // evaluation that ended a step with energies): everything else of
  // Energies, computed here.
  Energies sampled_energies(const PairSums& pair) const;

  // Stability estimates at the current state:
  //  largest eigenvalue of the viscous coupling matrix (power iteration),
  //  Gershgorin bound of the stiffness matrix of the conservative terms.
  double damping_lambda_max(int iterations = 200) const;
  // Bytes held by the state, force field and neighbour list.
  std::size_t bytes() const;
  double stiffness_bound() const;  // max over mobile bubbles of local_rates().K
  LocalRates local_rates() const;

  // Every listed pair once, serially in list order, with its geometry:
  // f(i, j, dx, dy, d, delta, Rs), (dx, dy) = wrapped r_i - r_j. For
  // measurements and estimates, not for the force loop.
  template <class F>
  void for_each_listed_pair(F&& f) const {
    auto walk = [&](const std::uint32_t* pi, const std::uint32_t* pj, std::size_t n) {
      for (std::size_t q = 0; q < n; ++q) {
        const std::uint32_t i = pi[q], j = pj[q];
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
        domain.pair_delta(dx, dy);
        const double d = std::sqrt(dx * dx + dy * dy);
        const double Rs = p.radius[i] + p.radius[j];
        f(i, j, dx, dy, d, Rs - d, Rs);
      }
    };
    walk(nl.pair_i(), nl.pair_j(), nl.pairs());
    walk(nl.boundary_i(), nl.boundary_j(), nl.boundary_pairs());  // Lees-Edwards only
  }

  // A hopper's outlet (Domain::outlet, mode not none): whether it acts
  // after step `step`, and its check at time t. Exits crossed since the
  // last check are logged; a sink removes its bubbles, a reinsert outlet
  // removes them into a queue and puts the queue back at the hopper's top,
  // at rest, as free spots are found (a bubble waits while the top is
  // full). When the bubbles changed, the list is rebuilt and the forces
  // evaluated at the new state; returns whether they did. Serial and in id
  // order: the same bits at any thread count.
  bool outlet_due(long step) const {
    return domain.outlet.mode != OutletMode::none && step % domain.outlet.every == 0;
  }
  bool apply_outlet(double t);
  const OutletLog& outlet_log() const { return outlet_; }
  std::uint64_t seed = 0;  // the scene's seed (reinsertion spots)

  // Mobile bubble with the lowest id that is non-finite, escaped or too
  // fast; -1 if none. Fills `what`.
  long find_bad_bubble(double v_max, std::string& what) const;

 private:
  std::vector<double> plug_x_;  // plug drive only: scratch of wrapped x
  OutletLog outlet_;            // a hopper's outlet only
};

// The scene's domain (its box, as resolved by validate_scene).
Domain domain_of(const Scene& s);

// Bubbles of the scene (generated lattice and walls, or the explicit list),
// the force field, and a neighbour list; no minimisation. Throws InputError
// when the box is too small for the interaction range.
System build_system(const Scene& s);
// The same with the domain and the bubbles given (a run started from a
// frame: prepare_from_frame); `listed` names the box's fields box.Lx, Ly
// in the messages (else geometry).
System build_system_with(const Scene& s, Domain d, Particles bubbles, bool listed);

// Count the drive's bubbles after preparation (N_d: the inlet's, or every
// mobile bubble for the body force) and set the drive to the scene's F_d.
// Throws InputError when the inlet holds no mobile bubble.
void set_drive_from_count(System& sys, const Scene& s);
// Set the drive to a dimensionless F_d (total F_d F0 Ly) in the scene's
// mode, with N_d as counted by set_drive_from_count: the one place where
// F_p is derived (runs, unjamming probes, ramp stages).
void set_drive(System& sys, double F_d);
// The largest force the drive can put on one bubble at F_d: F_p, or the
// whole total for inlet_instantaneous (a lone inlet bubble takes it all).
double max_drive_per_bubble(const System& sys, double F_d);

}  // namespace foamjam
