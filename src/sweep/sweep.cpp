// The sweep runner. Jobs are independent, self-contained scenes; a job's
// file is written under a temporary name and renamed when the job ends, so
// a file under the final name is a finished job (complete or failed), and
// --resume redoes only jobs without one. The merged file and the summary
// are written last, from the job files in id order: they do not depend on
// which thread ran which job, nor on interruptions.
#include "foamjam/sweep/sweep.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/io/sweep_merge.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"

#ifdef FOAMJAM_MPI
#include <mpi.h>
#endif

namespace fs = std::filesystem;

namespace foamjam {
namespace {

std::string jobs_dir(const std::string& out) { return out + ".jobs"; }
std::string csv_path(const std::string& out) {
  const fs::path p(out);
  return (p.parent_path() / (p.stem().string() + ".csv")).string();
}
std::string job_file(const std::string& out, const std::string& name) { return jobs_dir(out) + "/" + name + ".h5"; }

// What --resume skips: finished jobs, failed ones too unless retry_failed.
bool skip_on_resume(const std::string& file, const SweepOptions& opt) {
  if (!opt.resume) return false;
  const std::string st = h5_status(file);
  return st == "complete" || (st == "failed" && !opt.retry_failed);
}

// --resume rewrites the merged file: refuse one that is not a sweep file.
void check_resumable(const std::string& out, const SweepOptions& opt) {
  if (!opt.resume || opt.force || !fs::exists(out)) return;
  bool sweep_file = false;
  try {
    sweep_file = h5_exists(out, "/sweep");
  } catch (const std::exception&) {
  }
  if (!sweep_file)
    throw InputError("-o/--output", "\"" + out + "\"",
                     "is not a foamjam sweep file (not HDF5, or no /sweep group); --resume would overwrite it: move it away or pass --force");
}

// Runs one job into its temporary file, then renames it.
void run_job(const Sweep& sw, long k, const std::string& out) {
  const std::string final_name = job_file(out, sw.name(k)), tmp = final_name + ".tmp";
  SweepJob j;
  try {
    j = sw.job(k);  // validated when the sweep was read: this does not fail ...
  } catch (const std::exception& e) {  // ... but if it did, the job fails, not the sweep
    h5_write_failed(tmp, sw.base, e.what());
    fs::rename(tmp, final_name);
    return;
  }
  set_job_deadline(sw.job_time_limit);  // this thread's job; 0: none
  struct Clear { ~Clear() { set_job_deadline(0); } } clear;
  fs::remove(tmp);
  fs::remove(checkpoint_path(tmp));  // a sweep restarts unfinished jobs from their start
  try {
    switch (sw.job_kind()) {
      case JobKind::run: {
        RunOptions o;
        o.output = tmp;
        o.overwrite = true;
        run_scene(j.scene, o);
        break;
      }
      case JobKind::unjam: run_unjam(j.scene, sw.unjam, tmp, true); break;
      case JobKind::ramp: run_ramp(j.scene, sw.ramp, tmp, true); break;
      case JobKind::compress: run_compress(j.scene, sw.compress, tmp, true); break;
    }
  } catch (const Interrupted&) {
    fs::remove(tmp);  // unfinished: --resume runs it again
    fs::remove(part_path(tmp));
    fs::remove(checkpoint_path(tmp));
    throw;
  } catch (const std::exception& e) {
    // A failed job is a finished job with its error (a run keeps its file,
    // marked failed; one that failed before writing gets a small file).
    if (!fs::exists(tmp) || h5_read_root_attr(tmp, "foamjam_status") != "failed")
      h5_write_failed(tmp, scene_to_json(j.scene), e.what());
  }
  fs::rename(tmp, final_name);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The summary table: a header, then one row per job from its digest (read
// during the merge). Columns: every field any job sets, in first-seen order
// (explicit job lists may set different fields).
// Appends ",field" (strings built by appending: GCC 12 warns falsely,
// -Wrestrict, on "," + temporary).
void cell(std::string& row, const std::string& v) {
  row += ',';
  row += v;
}

std::string summary_header(const std::vector<std::string>& fields) {
  std::string o = "job";
  for (const auto& f : fields) cell(o, csv_field(f));
  o += ",status,F_d";
  for (const DigestColumn& c : digest_columns()) cell(o, c.name);
  o += ",error\n";
  return o;
}

std::string summary_row(const Sweep& sw, const std::vector<std::string>& fields, long k, const JobDigest& d) {
  const Sweep::Overrides axes = sw.overrides(k);
  std::string o = sw.name(k);
  for (const auto& f : fields) {
    std::string v;
    for (const auto& [g, val] : axes) if (g == f) v = val;
    // JSON text; a string value goes into the CSV without its quotes.
    if (v.size() >= 2 && v.front() == '"' && v.back() == '"' && v.find('\\') == std::string::npos) v = v.substr(1, v.size() - 2);
    cell(o, csv_field(v));
  }
  char fd[64] = "";
  if (sw.drive_on(k)) std::snprintf(fd, sizeof fd, "%.8g", sw.F_d(k));
  cell(o, d.status);
  cell(o, fd);
  for (std::size_t c = 0; c < digest_columns().size(); ++c) cell(o, c < d.values.size() ? d.values[c] : std::string());
  cell(o, csv_field(d.error));
  o += '\n';
  return o;
}

// Rank and size when running under MPI with more than one rank.
bool mpi_active(int& rank, int& size) {
  rank = 0;
  size = 1;
#ifdef FOAMJAM_MPI
  int init = 0;
  MPI_Initialized(&init);
  if (!init) return false;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
#endif
  return size > 1;
}

}  // namespace

int sweep_rank() {
  int rank = 0, size = 1;
  mpi_active(rank, size);
  return rank;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The output may be written: resumable when resuming, otherwise new
// unless --force (which clears it); the job directory exists after.
void prepare_output(const std::string& out, const SweepOptions& opt) {
  const std::string dir = jobs_dir(out), csv = csv_path(out);
  check_resumable(out, opt);
  if (fs::exists(out) && !opt.resume && !opt.force)
    throw InputError("-o/--output", "\"" + out + "\"", "exists already; pass --resume to finish it or --force to start over");
  if (!opt.resume && fs::exists(dir) && !opt.force)
    throw InputError("-o/--output", "\"" + out + "\"", "has job files in " + dir + "; pass --resume to finish them or --force to start over");
  if (opt.force && !opt.resume) {
    fs::remove(out);
    fs::remove_all(dir);
    fs::remove(csv);
  }
  fs::create_directories(dir);
}

// The jobs this run does, in id order (a resume skips the finished ones).
std::vector<long> jobs_to_run(const Sweep& sw, const std::string& out, const SweepOptions& opt) {
  std::vector<long> todo;
  for (long k = 0; k < sw.size(); ++k)
    if (!skip_on_resume(job_file(out, sw.name(k)), opt)) todo.push_back(k);
  return todo;
}

// The jobs on this process's threads: one thread per job for small scenes
// (all cores busy), the whole budget one job at a time for large ones.
// Returns the jobs finished.
long run_local(const Sweep& sw, const SweepOptions& opt, const std::vector<long>& todo, Clock::time_point t0) {
  const int budget = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  double largest = 0;
  for (const long k : todo) largest = std::max(largest, sw.bubbles(k));
  const int per_job = opt.threads_per_job > 0 ? opt.threads_per_job : (largest >= 2e4 ? budget : 1);
  const int concurrent = std::max(1, budget / per_job);
  std::atomic<long> done{0};
  std::atomic<int> running{0};  // jobs started and not yet reported
  std::mutex print;
  auto last = Clock::now();
  auto report = [&](long k) {
    const long d = ++done;
    const int now_running = --running;
    std::lock_guard<std::mutex> g(print);
    const bool term = opt.progress;
    if (!term && !opt.log) return;
    if (!term && since(last) < 10 && d != long(todo.size())) return;
    last = Clock::now();
    const double rate = double(d) / since(t0);
    std::fprintf(stderr, "%s[%ld/%zu] %s done, %d running, %.3g jobs/s, ETA %.0f s%s", term ? "\r" : "", d,
                 todo.size(), sw.name(k).c_str(), now_running, rate, double(long(todo.size()) - d) / rate,
                 term ? "   " : "\n");
  };
  // One job; false when it was interrupted (the others stop too).
  auto one = [&](long k) {
    ++running;
    try {
      run_job(sw, k, opt.output);
      report(k);
      return true;
    } catch (const Interrupted&) {
      --running;
      return false;
    }
  };
  if (concurrent > 1) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(concurrent)
    for (std::size_t k = 0; k < todo.size(); ++k) {
      if (interrupted()) continue;
      omp_set_num_threads(per_job);
      one(todo[k]);
    }
  } else {
    omp_set_num_threads(per_job);
    for (const long k : todo)
      if (interrupted() || !one(k)) break;
  }
  if (opt.progress) std::fprintf(stderr, "\n");
  return done.load();
}

#ifdef FOAMJAM_MPI
// Rank 0 prepares the output (every rank learns the verdict), then hands
// out job indices to whichever worker rank asks (dynamic load balancing;
// a job, a bisection with all its probes, stays on one rank). Returns the
// jobs finished (counted on rank 0).
long run_mpi(const Sweep& sw, const SweepOptions& opt, int rank, int size, SweepReport& rep) {
  std::string err;
  if (rank == 0) {
    try {
      prepare_output(opt.output, opt);
    } catch (const InputError& e) {
      err = e.what();
    }
  }
  int n = int(err.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
  err.resize(std::size_t(n));
  MPI_Bcast(err.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD);
  if (!err.empty()) throw InputError(err);
  const int budget = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  omp_set_num_threads(opt.threads_per_job > 0 ? opt.threads_per_job : budget);
  long ran = 0;
  if (rank == 0) {
    const std::vector<long> todo = jobs_to_run(sw, opt.output, opt);
    rep.skipped = rep.total - long(todo.size());
    std::size_t next = 0;
    int stopped = 0;
    while (stopped < size - 1) {
      int msg = 0;
      MPI_Status st;
      MPI_Recv(&msg, 1, MPI_INT, MPI_ANY_SOURCE, 1, MPI_COMM_WORLD, &st);
      if (msg > 0) ran += msg;
      long give = -1;
      if (!interrupted() && next < todo.size()) give = todo[next++];
      MPI_Send(&give, 1, MPI_LONG, st.MPI_SOURCE, 2, MPI_COMM_WORLD);
      if (give < 0) ++stopped;
      if (opt.log && msg > 0) std::fprintf(stderr, "[%ld/%zu] jobs done on %d worker ranks\n", ran, todo.size(), size - 1);
    }
  } else {
    int last = 0;
    while (true) {
      MPI_Send(&last, 1, MPI_INT, 0, 1, MPI_COMM_WORLD);
      long id = -1;
      MPI_Recv(&id, 1, MPI_LONG, 0, 2, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (id < 0) break;
      last = 0;
      try {
        run_job(sw, id, opt.output);
        last = 1;
      } catch (const Interrupted&) {
      }
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);
  return ran;
}
#endif

// Merges what is finished, in id order, each job file opened once; the
// summary grows one row per job as it goes. Returns the finished count.
// A merge that follows an interrupt (the finished jobs of a stopped sweep)
// stops at the next signal, any other at the first: polled before each
// job's copy, it throws Interrupted and leaves the output as it was (the
// job files keep every finished job for --resume).
long merge(const Sweep& sw, const std::string& out, SweepReport& rep) {
  const std::string dir = jobs_dir(out), csv = csv_path(out);
  const std::vector<std::string> fields = sw.fields();
  std::string table = summary_header(fields);
  const int signals = interrupt_count();
  auto job_of = [&](long k) {
    if (interrupt_count() > signals)
      throw Interrupted("interrupted while merging the job files (at job " + std::to_string(k + 1) + " of " +
                        std::to_string(sw.size()) + ", SIGINT or SIGTERM); " +
                        (fs::exists(out) ? out + " is as it was" : "no " + out + " was written") + " and " + dir +
                        "/ keeps every finished job: run again with --resume to merge them (it also runs any "
                        "unfinished job)");
    const Sweep::Overrides ov = sw.overrides(k);
    std::string axes = "{";
    for (std::size_t q = 0; q < ov.size(); ++q) axes += (q ? ", \"" : "\"") + ov[q].first + "\": " + ov[q].second;
    const std::string name = sw.name(k);
    return MergeJob{name, job_file(out, name), axes + "}"};
  };
  const std::string tmp = out + ".tmp";
  long complete = 0;
  try {
    h5_merge_jobs(tmp, sw.text, sw.size(), job_of, [&](long k, const JobDigest& d) {
      complete += d.finished;
      rep.failed += d.status == "failed";
      table += summary_row(sw, fields, k, d);
    }, table);
  } catch (const Interrupted&) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, out);
  if (std::FILE* f = std::fopen((csv + ".tmp").c_str(), "w")) {
    std::fputs(table.c_str(), f);
    std::fclose(f);
    fs::rename(csv + ".tmp", csv);
  }
  // The job files duplicate the merged file: drop them when asked, once
  // the merged file is complete and holds every job with its status
  // (failed jobs keep theirs for --retry-failed).
  if (complete == rep.total && rep.failed == 0 && !sw.keep_job_files) {
    const bool verified = h5_status(out) == "complete" && long(h5_list(out, "/jobs").size()) == sw.size();
    if (verified) fs::remove_all(dir);
  }
  return complete;
}

}  // namespace

void check_job_scenes(const Sweep& sw) {
  if (sw.job_kind() != JobKind::compress) return;
  const long S = std::max<long>(1, long(sw.seeds.size()));
  for (long k = 0; k < sw.size(); k += S) {  // a seed changes no field the check reads
    try {
      check_compress(sw.job(k).scene, sw.compress);
    } catch (const InputError& e) {
      throw InputError("sweep job " + std::to_string(k) + ": " + e.what());
    }
  }
}

SweepReport run_sweep(const Sweep& sw, const SweepOptions& opt) {
  check_job_scenes(sw);
  const auto t0 = Clock::now();
  SweepReport rep;
  rep.total = sw.size();
  const std::string& out = opt.output;
  int rank = 0, size = 1;
  const bool mpi = mpi_active(rank, size);
  // Merged with every job complete, job files dropped (keep_job_files
  // false): a --resume of the same sweep has nothing left to run. Every
  // rank reads the same files, so all return together.
  if (opt.resume && !fs::exists(jobs_dir(out)) && fs::exists(out) && h5_status(out) == "complete" &&
      h5_exists(out, "/sweep/sweep") && h5_read_string(out, "/sweep/sweep") == sw.text) {
    rep.skipped = rep.total;
    return rep;
  }
  if (mpi) {
#ifdef FOAMJAM_MPI
    rep.ran = run_mpi(sw, opt, rank, size, rep);
    if (rank != 0) {
      rep.seconds = since(t0);
      return rep;
    }
#endif
  } else {
    prepare_output(out, opt);
    const std::vector<long> todo = jobs_to_run(sw, out, opt);
    rep.skipped = rep.total - long(todo.size());
    rep.ran = run_local(sw, opt, todo, t0);
  }
  if (interrupted() && opt.log)
    std::fprintf(stderr, "foamjam: interrupted: merging the finished jobs into %s (interrupt again to stop the merge; "
                 "the job files keep them)\n", out.c_str());
  const long complete = merge(sw, out, rep);
  rep.seconds = since(t0);
  if (complete != rep.total)
    throw Interrupted("stopped with " + std::to_string(complete) + " of " + std::to_string(rep.total) +
                      " jobs finished; " + out + " holds them; run again with --resume to finish");
  return rep;
}

}  // namespace foamjam
