#pragma once
// In-process analyses. A scene's "analysis" object names the analyses to
// run, each with its parameters; one that is not named is not built, holds
// no memory and costs nothing. Analyses sample the state during the
// measured window (t > run.transient) and write their results under
// /analysis/<name>/ when the run ends (or fails: what was gathered is kept).
//
// Positions along the channel are x' = (x - H)/(Lx - H) for x mod Lx in
// [H, Lx): 0 at the end of the inlet, 1 at the outlet.
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include "foamjam/core/state_io.hpp"
#include "foamjam/scene/analysis_specs.hpp"

namespace foamjam {

inline constexpr double kNaNd = __builtin_nan("");

class System;
class H5mdWriter;
struct Energies;

// The first multiple of every at or after step (steps are >= 0): the
// cadence arithmetic of sample() and of the run's output schedule.
inline long next_multiple(long step, long every) { return (step + every - 1) / every * every; }

// One analysis at run time.
class Analysis {
 public:
  virtual ~Analysis() = default;
  virtual std::string name() const = 0;
  // Called at every step of the measured window; `e` is non-null at steps
  // where the run sampled energies.
  virtual void sample(long step, double t, const System& sys, const Energies* e) = 0;
  // The first step >= step at which sample() may record anything: the run
  // steps up to it without calling sample() (Integrator::advance). The
  // default, step, means every step.
  virtual long next_sample(long step) const { return step; }
  virtual void write(H5mdWriter& w) const = 0;
  // True once the analysis asks the run to end (jam detection).
  virtual bool stop_requested() const { return false; }
  // Called once when the run ends (at its last state), before write().
  virtual void finish(long /*step*/, double /*t*/, const System& /*sys*/) {}
  // Everything sampled so far, for checkpoints (core/state_io.hpp): names
  // each accumulated member once; the same list saves and loads.
  virtual void state(StateIO& a) = 0;
};

struct AnalysisContext {
  double Lx, Ly, H, dt;
  long observables_every;
  double transient = 0;  // [tau] start of the measured window
  double t_end = 0;      // [tau] planned end of the run
  long outlet_every = 0;  // a hopper's outlet checks (Domain::outlet.every); 0 without one
};

// What the jam detector concluded (for the bisection and the summary).
struct JamVerdict {
  bool jammed = false;
  double t_jam = -1;        // [tau] end of the first stuck window of the jam (-1: flowing)
  double t_first_stuck = -1;  // [tau] end of the first stuck window of the run (-1: none)
  long slips = 0;           // stuck stretches that flowed again (stick-slip)
  double last_mean_vx = 0;  // mean v_x over the last full window sampled
  double last_mean_flux = 0;  // area flux sum pi R^2 v_x / Lx over the last full window [<R>^2/tau]
  double max_mean_vx = 0;   // largest window mean after the first stuck window
};
// The jam detector's window (src/analysis/jam.cpp), the one owner of its
// verdict: the mean v_x of the mobile bubbles (and their area flux
// sum pi R^2 v_x / Lx), sampled every `every` steps, averaged over the last
// `window` samples (window_tau / (dt every), at least 1); stuck when that
// mean is below the threshold. The jam analysis and the ramp's stages both
// judge with it.
class JamWindow {
 public:
  JamWindow(double window_tau, double threshold, double dt, long every);
  void sample(const System& sys, double Lx);
  bool full() const { return mean_vx_.size() >= w_; }
  // Means over the last min(samples, window) samples (0 with none).
  double mean_vx() const { return trailing(mean_vx_); }
  double mean_flux() const { return trailing(flux_); }
  bool stuck() const { return mean_vx() < threshold_; }
  // The samples, for the output and for checkpoints.
  std::vector<double>& mean_vx_series() { return mean_vx_; }
  std::vector<double>& flux_series() { return flux_; }
  const std::vector<double>& mean_vx_series() const { return mean_vx_; }
  const std::vector<double>& flux_series() const { return flux_; }

 private:
  double trailing(const std::vector<double>& v) const;
  std::size_t w_;
  double threshold_;
  std::vector<double> mean_vx_, flux_;
};

// The verdict of the jam analysis among `analyses` (jammed = false if none).
JamVerdict jam_verdict(const std::vector<std::unique_ptr<Analysis>>& analyses);

// The realised drive over the measured window, built for every run with a
// drive (not named in the scene: recording it is free at the observables
// cadence). Means of the applied total and of the wall force, as F_d.
struct DriveBalance {
  double nominal = 0;       // the scene's F_d
  double realised = kNaNd;  // time mean of the applied total / (F0 Ly)
  double wall = kNaNd;      // time mean of the x-force on the fixed bubbles / (F0 Ly)
  double driven = kNaNd;    // time mean of the number of driven bubbles
  bool obstacle = false;    // the domain has one: its drag and lift
  double drag = kNaNd, lift = kNaNd;  // time means of the force on it along x and y [F0]
  double drag_share = kNaNd;          // drag / the drive applied (both time means)
  long samples = 0;
  double ratio() const { return nominal > 0 ? realised / nominal : kNaNd; }
  // Below 90 % of the nominal drive over the measured window: the inlet thinned.
  bool depleted() const { return samples > 0 && nominal > 0 && realised < 0.9 * nominal; }
};
std::unique_ptr<Analysis> make_drive_balance(const AnalysisContext& ctx, double F_d_nominal, double drive_unit,
                                             bool obstacle = false);
// Plane Couette (sheared walls at speed U), built for every run with
// domain.kind "couette", under /analysis/shear (docs/geometries.md): over the
// measured window at the observables cadence, the wall shear stresses
// sigma_top = -F_top,x / Lx and sigma_bottom = F_bottom,x / Lx (equal in a
// steady state), their mean shear_stress, the power the walls put in,
// (U/2)(F_bottom,x - F_top,x), against the viscous dissipation rate, and
// the mean v_x(y) of the mobile bubbles in 20 bins with its least-squares
// slope over the central half of the gap, the bulk shear rate (the
// nominal one is U/Ly).
std::unique_ptr<Analysis> make_shear_balance(const AnalysisContext& ctx, double wall_speed);
// The clogging arch of a hopper (src/analysis/outflow.cpp): the shortest
// chain of contacts (listed pairs with delta > -band; band 0: overlaps)
// among the mobile bubbles whose box x lies in [x0, x1], from one touching
// a fixed bubble below mid-height (the bottom wall's row) to one touching a
// fixed bubble above it (the top's); the ids along it, bottom first, or
// none. Breadth-first from the bottom's bubbles in id order: among chains
// of equal length the first found, the same for any thread count.
std::vector<std::uint32_t> find_arch(const System& sys, double x0, double x1, double band);

// Bulk simple shear under Lees-Edwards boundaries (src/analysis/bulk_shear.cpp):
// the virial shear stress, the box copies' velocity profile, the power balance.
std::unique_ptr<Analysis> make_bulk_shear(const AnalysisContext& ctx, double shear_rate);
struct ShearBalance {
  double U = 0, stress = 0, stress_top = 0, stress_bottom = 0, stress_err = 0, power_in = 0, dissipation = 0,
         shear_rate = 0, shear_rate_nominal = 0;
  long samples = 0;
};
ShearBalance shear_balance(const std::vector<std::unique_ptr<Analysis>>& analyses);

// The drive balance among `analyses` (samples = 0 if none).
DriveBalance drive_balance(const std::vector<std::unique_ptr<Analysis>>& analyses);

// The contact number of a state (analysis.contact_number,
// src/analysis/contact_number.cpp): a contact is a listed pair, not both
// fixed, with delta > min_overlap (R_i + R_j); Z = contacts per mobile
// bubble (a contact with a fixed bubble counts once, for the mobile one);
// rattlers (fewer than 3 contacts) removed until none is left, Z of the
// rest (0 when none is left); nonrattler_contacts, the contacts among the
// non-rattlers and between them and fixed bubbles (isostatic in a
// periodic box: 2 (non_rattlers - 1) + 1).
struct ContactCount {
  double Z = 0, Z_nonrattler = 0;
  long contacts = 0, rattlers = 0, non_rattlers = 0, nonrattler_contacts = 0;
};
ContactCount count_contacts(const System& sys, double min_overlap);

// The virial stress of the conservative forces at a state (the contact
// and attraction parts of the stress analysis: the pair forces and the
// walls' backstop), sigma_ab = (1/A) sum f_a r_b over the box area A,
// compressive positive; at rest (no viscous or kinetic part) the whole of
// it. src/analysis/stress.cpp.
struct StaticStress {
  double xx = 0, xy = 0, yy = 0;
  double pressure() const { return 0.5 * (xx + yy); }
};
StaticStress conservative_stress(const System& sys);

// The analyses a scene names (empty when none).
std::vector<std::unique_ptr<Analysis>> build_analyses(const AnalysisSpec& spec, const AnalysisContext& ctx);

}  // namespace foamjam
