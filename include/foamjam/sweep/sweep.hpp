#pragma once
// Sweeps: many realisations from one JSON file (docs/sweeps.md).
//
// A sweep is a base scene plus either axes (their Cartesian product, in
// the order written, seeds last) or an explicit list of jobs (scene-field
// overrides), and a job kind: "run", "unjam" or "ramp". Each job is a
// self-contained scene (base + overrides, validated before anything runs)
// and an id; its result depends only on the sweep file.
//
// Running: jobs run concurrently, one OpenMP thread each (or threads inside
// a job, see SweepOptions). Each job writes OUT.jobs/job_NNNNN.h5 through a
// temporary name renamed when the job has finished, so a file under the
// final name is always a finished job; --resume skips those. At the end the
// job files are merged in id order into OUT.h5 (/jobs/job_NNNNN/... with a
// single run's layout) and a summary table is written to OUT.csv.
#include <cstdint>
#include <string>
#include <vector>

#include "foamjam/scene/scene.hpp"
#include "foamjam/sim/unjam.hpp"

namespace foamjam {

struct SweepJob {
  long id = 0;
  std::string name;                                   // job_NNNNN
  std::vector<std::pair<std::string, std::string>> axes;  // field -> value (JSON text), in order
  Scene scene;
};

struct Sweep {
  std::string kind = "run";   // run | unjam | ramp
  std::string text;           // the sweep file as given (written into the output)
  std::vector<SweepJob> jobs;
  UnjamOptions unjam;         // sweep.unjam: rel_tol, criterion, max_drive
  double ramp_step = 0.01, ramp_duration = 60, ramp_max = 10;
  double job_time_limit = 0;  // [s] wall time per job, 0: none; a job past it fails with "timeout"
  bool keep_job_files = true;  // false: remove OUT.h5.jobs/ once a complete merge is verified
};

// Parses and expands a sweep file; every job's scene is validated. Throws
// InputError naming the field (as sweep.<path> or job N: <scene field>).
Sweep load_sweep_file(const std::string& path);
Sweep parse_sweep_text(const std::string& text, const std::string& origin, const std::string& base_dir);

struct SweepOptions {
  std::string output;          // OUT.h5
  bool resume = false;         // skip finished jobs
  bool retry_failed = false;   // with resume: run failed jobs (a timeout, say) again
  bool force = false;          // discard an existing output and job files
  int threads = 0;             // total thread budget (0: OMP default)
  int threads_per_job = 0;     // 0: automatic (1 below 2e4 bubbles, else the whole budget)
  bool progress = false;        // a progress line on a terminal
  bool log = true;              // otherwise: a plain line every 10 s
};

struct SweepReport {
  long total = 0, skipped = 0, ran = 0, failed = 0;
  double seconds = 0;
};

// Estimated cost of a job in bubble-steps (for --dry-run and scheduling).
double job_cost(const SweepJob& j);

// Under MPI (built with FOAMJAM_MPI, launched by mpirun with more than one
// rank) rank 0 hands out jobs to the other ranks as they ask and merges at
// the end; only rank 0's report counts.
SweepReport run_sweep(const Sweep& sw, const SweepOptions& opt);

// MPI rank of this process (0 without MPI).
int sweep_rank();

}  // namespace foamjam
