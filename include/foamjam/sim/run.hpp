#pragma once
// One realisation from a scene to an H5MD file: build, prepare (minimise),
// check stability, then integrate, writing frames and observables. All
// input checks happen before the output file is created; a run that fails
// midway marks its file "failed" and keeps what it wrote.
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/integrators/integrator.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {

struct RunOptions {
  std::string output;             // H5MD path
  bool overwrite = false;         // replace an existing file
  std::optional<long> steps;      // override the scene's length (0: prepare and evaluate only)
  bool progress = false;          // progress line on stderr
  // Continue from output + ".ckpt" if there is one; without one start over,
  // which replaces an existing output only with overwrite (docs/faults.md).
  // Without resume, a checkpoint of the output is replaced only with overwrite.
  bool resume = false;
  std::function<void(const std::string&)> log;  // one-line messages (may be empty)
  // Steps that write, sample and check nothing run together through
  // Integrator::advance (the same bits); false: one step() call per step
  // (tests compare the two).
  bool group_steps = true;
  // Start from frame from_frame of this file instead of preparing the
  // scene's packing (prepare_from_frame; "": prepare as usual).
  std::string from;
  long from_frame = -1;
};

struct RunSummary {
  long steps = 0;      // the last step of the run (a resumed run counts the checkpoint's steps too)
  long steps_run = 0;  // the steps this process ran
  long n_mobile = 0, n_fixed = 0;
  MinimizeResult prepare;  // this process's preparation (none when resumed: 0 iterations)
  std::vector<StabilityCheck> checks;
  long driven_initial = 0;
  double F_p = 0;
  long rebuilds = 0;
  double wall_seconds = 0, step_seconds = 0;  // this process: all of it, and its steps
  Energies final_energies;
  bool stopped_early = false;  // the jam detector ended the run
  bool already_complete = false;  // --resume found a complete output: nothing ran
  long resumed_from = -1;         // the checkpoint's step, -1 when it started from step 0
  bool started_over = false;      // --resume found no checkpoint and started from step 0
  JamVerdict jam;
  DriveBalance drive;  // the realised drive over the measured window
  ShearBalance shear;  // sheared walls only: the stresses and rates over the measured window
};

// Prepared state, checks passed: what `run` does before opening output.
struct Prepared {
  System sys;
  std::unique_ptr<Integrator> integrator;
  MinimizeResult prepare;
  std::vector<StabilityCheck> checks;
};
Prepared prepare_scene(const Scene& s);
// What every preparation ends with, once the bubbles are placed and the
// drive counted: the initial velocities (prepare.velocities), the
// bad-bubble check, the list and the forces at the state, the stability
// checks (InputError naming the field), the canonical order when the
// frames are exact.
void finish_preparation(Prepared& pr, const Scene& s);
// A run started from frame `frame` of another run's file (foamjam run
// --from FILE[:FRAME]; FRAME counts from 0, negative from the last, -1 the
// last): its bubbles (positions, velocities, radii, fixed flags, ids,
// image counts), its box, the images' offset of a Lees-Edwards run, and
// the drive's N_d when the file's run had a drive of the same mode; the
// scene gives everything else. No minimisation. InputError (field
// "--from") for a missing file, one without frames, a frame out of range,
// or a box a domain's shape cannot take (docs/faults.md).
Prepared prepare_from_frame(const Scene& s, const std::string& path, long frame);
// prepare_scene for a command that writes `output` once prepared: an
// interrupt's message says that nothing was written.
Prepared prepare_for_output(const Scene& s, const std::string& output);

class H5mdWriter;
// A frame of sys at (step, t) with the per-bubble fields the scene's output
// asks for (output.frame_contacts, frame_stress; H5mdWriter::declare_frame_fields
// declares them): the one way every job kind writes a frame.
void write_frame_of(H5mdWriter& w, const OutputSpec& o, long step, double t, const System& sys);
// The pre-check on the largest per-bubble drive a mode can apply at F_d.
StabilityCheck drive_check(const System& sys, const Scene& s, double F_d);

// Runs a scene into opt.output. While it runs, the file is output +
// ".part"; it is renamed to output when the run ends (status complete,
// failed or interrupted), so a file under the output's name is always a
// closed, consistent file. With output.checkpoint_every, output + ".ckpt"
// holds a consistent copy of the file at the last checkpoint plus the
// restart state; resume continues from it, bit-identically. SIGINT/SIGTERM
// (interrupted()) throw Interrupted: during the preparation before any
// file is written, later with the file closed as "interrupted"; the
// message says what the file keeps and what --resume would do.
RunSummary run_scene(const Scene& s, const RunOptions& opt);
std::string part_path(const std::string& output);
// Wall seconds since t0 (every job kind's /run_info wall time).
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
std::string checkpoint_path(const std::string& output);

}  // namespace foamjam
