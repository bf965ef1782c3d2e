#pragma once
// Sweeps: many realisations from one JSON file (docs/sweeps.md).
//
// A sweep is a base scene plus either axes (their Cartesian product, in
// the order written, seeds last) or an explicit list of jobs (scene-field
// overrides), and a job kind: "run", "unjam", "ramp" or "compress". Each job is a
// self-contained scene (base + overrides, validated before anything runs)
// and an id; its result depends only on the sweep file.
//
// Running: jobs run concurrently, one OpenMP thread each (or threads inside
// a job, see SweepOptions). Each job writes OUT.jobs/job_NNNNN.h5 through a
// temporary name renamed when the job has finished, so a file under the
// final name is always a finished job; --resume skips those. At the end the
// job files are merged in id order into OUT.h5 (/jobs/job_NNNNN/... with a
// single run's layout) and a summary table is written to OUT.csv.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "foamjam/scene/scene.hpp"
#include "foamjam/sim/compress.hpp"
#include "foamjam/sim/unjam.hpp"

namespace foamjam {

struct SweepJob {
  long id = 0;
  std::string name;                                   // job_NNNNN
  std::vector<std::pair<std::string, std::string>> axes;  // field -> value (JSON text), in order
  Scene scene;
};

// A job list is held compactly: the base scene's text, the axes (or the
// explicit list) and the seeds; job k is expanded into its scene only
// when it runs (Sweep::job). Jobs are numbered with the last axis varying
// fastest and seeds fastest of all, so job k is the combination k / S of
// the other axes (S seeds) with seed k % S.
// The job kinds, in the order of their names (sweep.kind).
enum class JobKind : unsigned { run, unjam, ramp, compress };
inline constexpr const char* kJobKinds[] = {"run", "unjam", "ramp", "compress"};

struct Sweep {
  using Overrides = std::vector<std::pair<std::string, std::string>>;  // field -> JSON text
  Choice kind{kJobKinds};     // run | unjam | ramp | compress
  JobKind job_kind() const { return JobKind(kind.index); }
  std::string text;           // the sweep file as given (written into the output)
  UnjamOptions unjam;         // sweep.unjam: rel_tol, criterion, max_drive
  RampOptions ramp;           // sweep.ramp: step, duration, max_drive
  CompressOptions compress;   // sweep.compress: the protocol (sim/compress.hpp)
  double job_time_limit = 0;  // [s] wall time per job, 0: none; a job past it fails with "timeout"
  bool keep_job_files = true;  // false: remove OUT.h5.jobs/ once a complete merge is verified

  long size() const { return combos() * std::max<long>(1, long(seeds.size())); }
  std::string name(long k) const;        // job_NNNNN
  Overrides overrides(long k) const;     // the fields job k sets, in order
  SweepJob job(long k) const;            // expanded and parsed (validated at load)
  double bubbles(long k) const { return info[std::size_t(combo_of(k))].bubbles; }
  double cost(long k) const { return info[std::size_t(combo_of(k))].cost; }  // bubble-steps
  bool drive_on(long k) const { return info[std::size_t(combo_of(k))].drive; }
  // Whether job k starts with a FIRE minimisation (not in cost(): it takes
  // as many iterations as the packing needs), and its iteration cap.
  bool minimizes(long k) const { return info[std::size_t(combo_of(k))].minimize; }
  long max_iterations(long k) const { return info[std::size_t(combo_of(k))].max_iterations; }
  double F_d(long k) const { return info[std::size_t(combo_of(k))].F_d; }
  std::vector<std::string> fields() const;  // every field any job sets, first-seen order

  // The compact list (filled by parse_sweep_text).
  struct Axis { std::string field; std::vector<std::string> values; };
  struct Info { double bubbles = 0, cost = 0, F_d = 0; bool drive = false, minimize = false; long max_iterations = 0; };  // per combination
  std::string base;                 // base scene, JSON text
  std::vector<Axis> axes;           // a Cartesian product, first axis slowest ...
  std::vector<Overrides> listed;    // ... or an explicit list ("jobs")
  std::vector<std::string> seeds;   // JSON text; empty: no seed axis
  std::vector<Info> info;           // one per combination, from its validated scene

 private:
  long combos() const;
  long combo_of(long k) const { return k / std::max<long>(1, long(seeds.size())); }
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

// The checks of a job kind that need the engine, not only the parser
// (compress: check_compress on each job's scene, which builds its
// System), with "sweep job K: " before the message; run_sweep calls it
// before it writes anything, `foamjam sweep --dry-run` too. Throws
// InputError.
void check_job_scenes(const Sweep& sw);

// Under MPI (built with FOAMJAM_MPI, launched by mpirun with more than one
// rank) rank 0 hands out jobs to the other ranks as they ask and merges at
// the end; only rank 0's report counts.
SweepReport run_sweep(const Sweep& sw, const SweepOptions& opt);

// MPI rank of this process (0 without MPI).
int sweep_rank();

}  // namespace foamjam
