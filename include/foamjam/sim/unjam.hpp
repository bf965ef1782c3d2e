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

#include "foamjam/scene/scene.hpp"

namespace foamjam {

struct Probe {
  double F_d = 0;
  bool flowed = false;
  double mean_vx = 0;   // mean v_x over the last jam window [<R>/tau]
  double flux = 0;      // area flux sum pi R^2 v_x / Lx over the last jam window [<R>^2/tau]
  double t_jam = -1;    // [tau], -1 if it flowed
  long steps = 0;
};

struct UnjamResult {
  double F_u = 0;       // (lo + hi) / 2
  double lo = 0, hi = 0;  // largest F_d that jammed, smallest that flowed
  bool bracketed = false;
  std::vector<Probe> probes;  // in the order they ran
};

// Bracketing and bisection on any probe (monotone in F_d). Stops without a
// bracket if no drive up to F_max flows, or after max_probes probes.
UnjamResult bisect_threshold(const std::function<Probe(double)>& probe, double F_start, double rel_tol,
                             double F_max = 1e3, int max_probes = 64);

// The real model: probes of scene s.
UnjamResult find_unjamming_force(const Scene& s, double rel_tol);

// Runs find_unjamming_force and writes the probes and the bracket to an
// H5MD file (/analysis/unjamming), with the prepared packing as frame 0.
UnjamResult run_unjam(const Scene& s, double rel_tol, const std::string& output, bool overwrite);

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
RampResult run_ramp(const Scene& s, double dF, double duration, double F_max, const std::string& output,
                    bool overwrite);

// Least-squares line y = slope x + intercept with R^2 (Eigen).
struct LineFit { double slope = 0, intercept = 0, r2 = 0; };
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace foamjam
