#pragma once
// One realisation from a scene to an H5MD file: build, prepare (minimise),
// check stability, then integrate, writing frames and observables. All
// input checks happen before the output file is created; a run that fails
// midway marks its file "failed" and keeps what it wrote.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "foamjam/integrators/integrator.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {

struct RunOptions {
  std::string output;             // H5MD path
  bool overwrite = false;         // replace an existing file
  std::optional<long> steps;      // override the scene's length (0: prepare and evaluate only)
  bool progress = false;          // progress line on stderr
  std::function<void(const std::string&)> log;  // one-line messages (may be empty)
};

struct RunSummary {
  long steps = 0;
  long n_mobile = 0, n_fixed = 0;
  MinimizeResult prepare;
  std::vector<StabilityCheck> checks;
  long driven_initial = 0;
  double F_p = 0;
  long rebuilds = 0;
  double wall_seconds = 0, step_seconds = 0;
  Energies final_energies;
  bool stopped_early = false;  // the jam detector ended the run
  JamVerdict jam;
};

// Prepared state, checks passed: what `run` does before opening output.
struct Prepared {
  System sys;
  std::unique_ptr<Integrator> integrator;
  MinimizeResult prepare;
  std::vector<StabilityCheck> checks;
};
Prepared prepare_scene(const Scene& s);

RunSummary run_scene(const Scene& s, const RunOptions& opt);

}  // namespace foamjam
