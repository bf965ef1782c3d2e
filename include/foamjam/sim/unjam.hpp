#pragma once
// Unjamming force by bisection. A probe runs the scene's freshly prepared
// packing (prepared once, copied for every probe) at a drive F_d for
// run.transient + run.measure with the jam detector (the scene's
// analysis.jam, or its defaults): it "flows" when it has not jammed by the
// end. The threshold is bracketed (halving or doubling from the scene's
// F_d, F_d = 0 counting as jammed), then bisected until
// (hi - lo) <= rel_tol * hi. F_u is reported as the bracket's midpoint.
#include <functional>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {

struct Probe {
  double F_d = 0;
  bool flowed = false;
  double mean_vx = 0;   // mean v_x over the last jam window [<R>/tau]
  double flux = 0;      // area flux sum pi R^2 v_x / Lx over the last jam window [<R>^2/tau]
  double t_jam = -1;    // [tau], -1 if it flowed
  double t_first_stuck = -1;  // [tau] the first stuck window (-1: none)
  long slips = 0;       // stuck stretches that flowed again
  double max_mean_vx = 0;  // largest window mean after the first stuck window
  double realised = kNaNd;  // mean applied drive over the measured window, as F_d (NaN: not known)
  bool refused = false;  // not run: the drive pre-check refuses this F_d
  std::string refusal;   // why
  long steps = 0;
};

struct UnjamResult {
  double F_u = 0;       // (lo + hi) / 2
  double lo = 0, hi = 0;  // largest F_d that jammed, smallest that flowed
  bool bracketed = false;
  // No flow found going up: why the search stopped.
  bool saturated = false;     // the realised drive stopped growing with the nominal one
  double realised_max = kNaNd;  // the largest realised drive probed
  double F_top = 0;           // the largest nominal drive probed (or refused)
  std::string stopped;        // one line: why the upward search stopped
  std::vector<Probe> probes;  // in the order they ran (refused ones included)
};

// A job kind's options are declared once, here, with their registry:
// `foamjam unjam` / `foamjam ramp` make their flags from it (--rel-tol for
// rel_tol), a sweep's "unjam" / "ramp" object is read through it, and the
// job checks it (check_fields), so each option has one default and one
// range everywhere.
struct UnjamOptions {
  double rel_tol = 0.01;               // final bracket (hi - lo) <= rel_tol hi
  // The probes' jam criterion (JamSpec::criterion's choices).
  Choice criterion{kJamCriteria, unsigned(JamCriterion::persistent)};
  double F_max = 10;                   // no probe above this nominal drive
  // Going up, doubling the nominal drive must raise the realised drive by
  // at least this fraction, else the search stops: the drive saturated.
  double min_growth = 0.1;
  int max_probes = 64;
  FOAMJAM_FIELDS(UnjamOptions,
      {"rel_tol", &S::rel_tol, "", Range::of(0, 0.5, "()"), {}, "relative width of the final bracket, (hi - lo) <= rel_tol hi"},
      {"criterion", &S::criterion, "", {}, {}, "jam criterion of the probes: \"persistent\" (jammed only if it stays stuck to the end) or \"first\""},
      {"max_drive", &S::F_max, "", Range::of(0, 1e6, "()"), {}, "no probe above this F_d"})
};

// The ramp's options (run_ramp).
struct RampOptions {
  double step = 0.01;      // drive increment per stage
  double duration = 60;    // of a stage [tau]
  double max_drive = 10;   // largest drive tried
  FOAMJAM_FIELDS(RampOptions,
      {"step", &S::step, "", Range::of(0, 1e6, "()"), {}, "drive increment per stage"},
      {"duration", &S::duration, "tau", Range::of(0, 1e9, "()"), {}, "stage duration (60: three jam windows; a stage flows when its last window does)"},
      {"max_drive", &S::max_drive, "", Range::of(0, 1e6, "()"), {}, "largest drive to try (more than the scene's F_d)"})
};

// Bracketing and bisection on any probe (monotone in F_d). Going up it
// stops without a bracket at F_max, at a refused probe, or when the
// realised drive (Probe::realised, when known) stops growing.
UnjamResult bisect_threshold(const std::function<Probe(double)>& probe, double F_start, const UnjamOptions& o);
inline UnjamResult bisect_threshold(const std::function<Probe(double)>& probe, double F_start, double rel_tol,
                                    double F_max = 1e3, int max_probes = 64) {
  UnjamOptions o;
  o.rel_tol = rel_tol;
  o.F_max = F_max;
  o.max_probes = max_probes;
  return bisect_threshold(probe, F_start, o);
}

// The real model: probes of scene s.
UnjamResult find_unjamming_force(const Scene& s, const UnjamOptions& o);
inline UnjamResult find_unjamming_force(const Scene& s, double rel_tol) {
  UnjamOptions o;
  o.rel_tol = rel_tol;
  return find_unjamming_force(s, o);
}

// Runs find_unjamming_force and writes the probes and the bracket to an
// H5MD file (/analysis/unjamming), with the prepared packing as frame 0.
UnjamResult run_unjam(const Scene& s, const UnjamOptions& o, const std::string& output, bool overwrite);

// Ramp protocol: drive the prepared packing at the scene's F_d (below F_u)
// until the jam detector says it jammed (within transient + measure), then
// raise F_d by `dF` every `duration` tau, continuing from the jammed state,
// until a stage flows: its last jam window has mean v_x above the jam
// threshold. F_ramp is that stage's drive.
struct RampStage {
  double F_d = 0;
  double mean_vx = 0;   // over the stage's last jam window [<R>/tau]
  bool flowed = false;
};
struct RampResult {
  bool jammed_first = false;  // the initial drive jammed
  double t_jam = -1;          // [tau] when it did
  double F_ramp = -1;         // first stage that flowed (-1: none up to F_max)
  std::vector<RampStage> stages;
};
RampResult run_ramp(const Scene& s, const RampOptions& o, const std::string& output, bool overwrite);

}  // namespace foamjam
