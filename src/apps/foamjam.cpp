// foamjam command line. Exit status: 0 success, 2 bad input (nothing
// written), 3 the run failed (what was written is kept and marked failed),
// 130 stopped by SIGINT/SIGTERM (what was written is kept and marked
// interrupted).
#include <omp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

#include "foamjam/core/error.hpp"
#include "foamjam/sim/compress.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"
#include "foamjam/report/analyze.hpp"
#include "foamjam/sweep/sweep.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/export.hpp"

#ifdef FOAMJAM_MPI
#include <mpi.h>
#endif

namespace fs = std::filesystem;
using namespace foamjam;

namespace {

void check_output_path(const std::string& out, bool force) {
  if (out.empty()) throw InputError("-o/--output", "nothing", "an output file is required");
  const fs::path p(out);
  if (fs::is_directory(p)) throw InputError("-o/--output", "\"" + out + "\"", "is a directory; expected a file path");
  if (fs::exists(p) && !force)
    throw InputError("-o/--output", "\"" + out + "\"", "exists already; pass --force to overwrite it");
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir))
    throw InputError("-o/--output", "\"" + out + "\"", "its directory " + dir.string() + " does not exist");
  if (access(dir.c_str(), W_OK) != 0)
    throw InputError("-o/--output", "\"" + out + "\"", "its directory " + dir.string() + " is not writable");
}

#ifdef FOAMJAM_MPI
// MPI is initialised only when mpirun or srun (PMI/PMIx) launched us, and
// finalised on exit.
struct MpiSession {
  bool on = false;
  MpiSession(int* argc, char*** argv) {
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK")) {
      MPI_Init(argc, argv);
      on = true;
    }
  }
  ~MpiSession() { if (on) MPI_Finalize(); }
};
#endif

// Every option of every subcommand (CLI11 binds them to these members).
struct Options {
  int threads = 0;
  long steps = -1;
  std::string scene_path, output;
  bool force = false, quiet = false, deep = false, resume = false;
  std::string from;  // run --from FILE[:FRAME]
  // Scene overrides, as a sweep's axes: one scene file serves a study.
  std::vector<std::string> sets;
  std::optional<std::uint64_t> seed_override;
  UnjamOptions unj;
  std::vector<std::string> analyze_paths;
  std::string spectrum_of, spectrum_window = "hann";
  bool spectrum_csv = false, per_seed = false;
  std::string export_path, export_format = "extxyz", export_job;
  RampOptions ramp;
  CompressOptions compress;
  std::string sweep_path;
  bool dry_run = false;
  SweepOptions sweep;  // its flags bind here

  // The scene with the overrides; a warning on stderr for each term or
  // section an override switched on that the file did not have (e.g.
  // --set forces.drive.F_d=0.3 on a scene without a drive adds the inlet
  // drive with its defaults).
  Scene scene() const {
    Scene s = load_scene_file(scene_path, sets, seed_override);
    if (!sets.empty())
      for (const auto& p : sections_added(load_scene_file(scene_path), s))
        std::fprintf(stderr, "foamjam: warning: --set switched on %s, which %s does not have (its other fields take their defaults)\n",
                     p.c_str(), scene_path.c_str());
    return s;
  }
  void add_threads(CLI::App* c) {
    c->add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")
        ->check(CLI::Range(1, 4096));
  }
  void add_output(CLI::App* c, const char* help, bool required = true) {
    CLI::Option* opt = c->add_option("-o,--output", output, help);
    if (required) opt->required();
  }
  void add_force(CLI::App* c, const char* help = "overwrite an existing output file") { c->add_flag("--force", force, help); }
  void add_quiet(CLI::App* c, const char* help) { c->add_flag("-q,--quiet", quiet, help); }
  // A command that runs a scene into an output file (run, unjam, ramp):
  // the scene, the output, --force, --quiet, --threads and the overrides.
  void add_scene_job(CLI::App* c, const char* scene_help, const char* output_help, const char* quiet_help) {
    c->add_option("scene", scene_path, scene_help)->required();
    add_output(c, output_help);
    add_force(c);
    add_quiet(c, quiet_help);
    add_threads(c);
    add_overrides(c);
  }
  // Its scene, after checking that the output may be written.
  Scene scene_for_output(bool existing_ok) const {
    Scene s = scene();
    check_output_path(output, existing_ok);
    return s;
  }
  void add_overrides(CLI::App* c) {
    c->add_option("--set", sets, "KEY=VALUE: set a dotted scene field (repeatable), e.g. --set forces.drive.F_d=0.3");
    c->add_option("--seed", seed_override, "replace the scene's seed");
  }
};

// One subcommand: its options (add) and what it does (exec, the exit status).
struct Command {
  const char* name;
  const char* help;
  void (*add)(CLI::App*, Options&);
  int (*exec)(Options&);
};

// validate ------------------------------------------------------------------
void add_validate(CLI::App* c, Options& o) {
  c->add_option("scene", o.scene_path, "scene JSON file")->required();
  c->add_flag("--prepare", o.deep, "also prepare the packing (minimise) and run the stability checks");
  o.add_threads(c);
  o.add_overrides(c);
}
int exec_validate(Options& o) {
  Scene s = o.scene();
  System sys = build_system(s);
  std::printf("%s: valid scene\n", o.scene_path.c_str());
  std::printf("  bubbles: %zu mobile, %zu fixed; box %.6g x %.6g\n", sys.p.n_mobile, sys.p.size() - sys.p.n_mobile,
              sys.domain.Lx, sys.domain.Ly);
  std::printf("  terms: %s\n", terms_of(s).c_str());
  std::printf("  %s, dt = %g, mass = %g, %ld steps\n", s.dynamics.integrator.name(), s.dynamics.dt, s.dynamics.mass,
              s.total_steps());
  for (const auto& w : scene_warnings(s)) std::printf("  warning: %s\n", w.c_str());
  if (o.deep) {
    Prepared pr = prepare_scene(s);
    std::printf("  prepared: %ld minimisation iterations, last displacement %.3g\n", pr.prepare.iterations,
                pr.prepare.last_displacement);
    for (const auto& c : pr.checks) std::printf("  stability: %s = %.4g < %.4g ok\n", c.name.c_str(), c.value, c.limit);
  }
  return 0;
}

// fields --------------------------------------------------------------------
void add_fields(CLI::App*, Options&) {}
int exec_fields(Options&) {
  std::fputs(scene_fields_markdown().c_str(), stdout);
  return 0;
}

// run -----------------------------------------------------------------------
void add_run(CLI::App* c, Options& o) {
  o.add_scene_job(c, "scene JSON file", "output H5MD file", "no progress line and no summary");
  c->add_option("--steps", o.steps, "number of steps, overriding the scene (0: prepare and evaluate forces only)")
      ->check(CLI::Range(0L, 1000000000000L));
  c->add_flag("--resume", o.resume,
              "continue an interrupted or killed run from OUTPUT.ckpt (scene output.checkpoint_every); "
              "without a checkpoint start over (replacing an existing OUTPUT needs --force); a complete OUTPUT "
              "is left alone");
  c->add_option("--from", o.from,
                "FILE[:FRAME]: start from frame FRAME (from 0; negative from the last; default -1, the last) of another "
                "run's output instead of preparing the scene's packing: its bubbles, box and images' offset; the scene "
                "gives the rest. With output.frames_exact in both scenes, the run continues with the bits of the run "
                "that wrote the frame");
}
// FILE[:FRAME] of --from: FRAME when the text after the last ':' is an
// integer, else the whole text is the file (the last frame).
void split_from(const std::string& a, std::string& file, long& frame) {
  file = a;
  frame = -1;
  const std::size_t c = a.rfind(':');
  if (c == std::string::npos || c + 1 == a.size()) return;
  const std::string t = a.substr(c + 1);
  std::size_t used = 0;
  try {
    const long v = std::stol(t, &used);
    if (used != t.size()) return;
    file = a.substr(0, c);
    frame = v;
  } catch (const std::exception&) {
  }
}
void print_run_summary(const Options& o, const Scene& s, const RunSummary& r) {
  std::printf("%s -> %s\n", o.scene_path.c_str(), o.output.c_str());
  std::printf("  %ld mobile + %ld fixed bubbles, %ld steps, %d threads\n", r.n_mobile, r.n_fixed, r.steps,
              omp_get_max_threads());
  // What this process did: a resumed run neither prepares nor runs the
  // checkpoint's steps.
  if (r.resumed_from >= 0)
    std::printf("  resumed from step %ld, no preparation: this process ran steps %ld to %ld\n", r.resumed_from,
                r.resumed_from + 1, r.steps);
  else if (!o.from.empty())
    std::printf("  started from %s (no minimisation)%s\n", o.from.c_str(),
                s.prepare.initial_velocities() == InitialVelocities::as_prepared
                    ? ""
                    : (std::string("; prepare.velocities \"") + s.prepare.velocities.name() + "\" replaced the frame's velocities").c_str());
  else if (s.prepare.minimize.value_or(false))
    std::printf("  prepared in %ld FIRE iterations\n", r.prepare.iterations);
  for (const auto& w : scene_warnings(s)) std::printf("  warning: %s\n", w.c_str());
  if (s.drive.on) std::printf("  drive (%s): N_d = %ld, F_p = %.6g\n", s.drive.mode.name(), r.driven_initial, r.F_p);
  if (s.drive.on && r.drive.samples > 0)
    std::printf("  realised drive over the measured window: F_d = %.6g of %.6g nominal (%.1f %%), %s take %.6g\n",
                r.drive.realised, r.drive.nominal, 100 * r.drive.ratio(), s.domain.fixed_bubbles(), r.drive.wall);
  const double rate = r.step_seconds > 0 ? double(r.steps_run) * double(r.n_mobile) / r.step_seconds : 0;
  std::printf("  %.2f s (%.3g bubble-steps/s), %ld neighbour-list builds\n", r.wall_seconds, rate, r.rebuilds);
  std::printf("  final: kinetic %.6g, elastic %.6g", r.final_energies.kinetic, r.final_energies.pair.elastic);
  if (s.forces.attraction.on) std::printf(", attractive %.6g", r.final_energies.pair.attractive);
  std::printf("\n");
}
int exec_run(Options& o) {
  const Scene s = o.scene_for_output(o.force || o.resume);
  RunOptions ro;
  ro.output = o.output;
  ro.overwrite = o.force;
  ro.resume = o.resume;
  if (o.steps >= 0) ro.steps = o.steps;
  if (!o.from.empty()) split_from(o.from, ro.from, ro.from_frame);
  ro.progress = !o.quiet && isatty(STDERR_FILENO);
  install_interrupt_handlers();  // SIGINT/SIGTERM: a clean stop, status "interrupted", exit 130
  RunSummary r;
  try {
    r = run_scene(s, ro);
  } catch (const Interrupted& e) {
    std::cerr << "foamjam: run stopped: " << e.what() << "\n";
    return 130;
  }
  // Only the inlet's total can thin (a hopper's sink lowering the body
  // drive's total is bubbles leaving, not a drive artefact).
  if (r.drive.depleted() && s.drive.mode == "inlet")
    std::fprintf(stderr,
                 "foamjam: warning: the realised drive fell to %.1f %% of the nominal F_d = %g over the measured window "
                 "(mean F_d %.4g, %.1f bubbles driven): the inlet thinned; forces.drive.mode \"plug\" or \"body\" "
                 "hold the total (docs/model-choices.md)\n",
                 100 * r.drive.ratio(), r.drive.nominal, r.drive.realised, r.drive.driven);
  if (r.already_complete) {
    if (!o.quiet) std::printf("%s is complete already: nothing to resume\n", o.output.c_str());
    return 0;
  }
  if (interrupted())
    std::fprintf(stderr, "foamjam: note: the interrupt came as the run ended (after its last check); %s is complete\n",
                 o.output.c_str());
  if (!o.quiet && r.started_over)
    std::printf("no checkpoint %s: started over from step 0\n", checkpoint_path(o.output).c_str());
  if (!o.quiet) print_run_summary(o, s, r);
  return 0;
}

// A job kind's options as flags, from their registry (sim/unjam.hpp): key
// rel_tol is --rel-tol, with the field's doc, default, range or choices.
template <class S>
void add_job_options(CLI::App* c, S& spec) {
  static const S defaults{};
  for (const auto& f : S::fields()) {
    std::string flag = "--" + f.key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    const std::string doc = f.doc + " (default " + shown_default(f, defaults) + (f.unit.empty() ? "" : " " + f.unit) + ")";
    std::visit(
        [&](auto m) {
          using T = std::decay_t<decltype(spec.*m)>;
          if constexpr (std::is_same_v<T, double>) {
            const Range range = f.range;
            const std::string expected = allowed(f);
            c->add_option(flag, spec.*m, doc)->check(CLI::Validator(
                [range, expected](std::string& v) { return range.contains(std::strtod(v.c_str(), nullptr)) ? std::string() : expected; },
                ""));
          } else if constexpr (std::is_same_v<T, long>) {
            const Range range = f.range;
            const std::string expected = allowed(f);
            c->add_option(flag, spec.*m, doc)->check(CLI::Validator(
                [range, expected](std::string& v) { return range.contains(std::strtod(v.c_str(), nullptr)) ? std::string() : expected; },
                ""));
          } else if constexpr (std::is_same_v<T, std::string>) {
            c->add_option(flag, spec.*m, doc)->check(CLI::IsMember(f.choices));
          } else if constexpr (std::is_same_v<T, Choice>) {
            Choice* ch = &(spec.*m);
            c->add_option_function<std::string>(flag, [ch](const std::string& v) { ch->set(v); }, doc)
                ->check(CLI::IsMember(f.choices));
          }
        },
        f.member);
  }
}

// unjam ---------------------------------------------------------------------
void add_unjam(CLI::App* c, Options& o) {
  o.add_scene_job(c, "scene JSON file (its F_d is the first probe)", "output H5MD file (probes under /analysis/unjamming)",
                  "no summary");
  add_job_options(c, o.unj);
}
// Runs a search job (unjam, ramp) of the scene into r: SIGINT/SIGTERM keep
// what it finished (status "interrupted") and exit 130. The exit code to
// return at once (130, or 0 with -q: nothing to print), none to go on and
// print r.
template <class R, class F>
std::optional<int> run_search_job(const Options& o, const Scene& s, const char* what, F&& run, R& r) {
  install_interrupt_handlers();
  try {
    r = run(s);
  } catch (const Interrupted& e) {
    std::cerr << "foamjam: " << what << " stopped: " << e.what() << "\n";
    return 130;
  }
  if (o.quiet) return 0;
  return std::nullopt;
}

int exec_unjam(Options& o) {
  const Scene s = o.scene_for_output(o.force);
  UnjamResult r;
  if (const auto rc = run_search_job(o, s, "unjam", [&](const Scene& sc) { return run_unjam(sc, o.unj, o.output, o.force); }, r))
    return *rc;
  std::printf("%s -> %s (jam criterion %s)\n", o.scene_path.c_str(), o.output.c_str(), o.unj.criterion.name());
  for (const auto& p : r.probes) {
    if (p.refused) { std::printf("  F_d = %-10.6g not run: %s\n", p.F_d, p.refusal.c_str()); continue; }
    std::printf("  F_d = %-10.6g realised %-9.4g ", p.F_d, p.realised);
    if (p.flowed)
      std::printf("flows  (last-window mean v_x %.3g, flux %.3g%s)\n", p.mean_vx, p.flux,
                  p.slips > 0 ? (", stuck and slipped " + std::to_string(p.slips) + " times").c_str() : "");
    else
      std::printf("jams   at t = %.5g (first stuck at %.5g, %ld slips; largest window mean v_x after it %.3g, %ld steps)\n",
                  p.t_jam, p.t_first_stuck, p.slips, p.max_mean_vx, p.steps);
  }
  if (r.F_u > 0)
    std::printf("  F_d^u = %.6g, bracket [%.6g, %.6g]%s\n", r.F_u, r.lo, r.hi, r.bracketed ? "" : " (not converged)");
  else if (r.saturated)
    std::printf("  not unjammed up to F_d = %.6g (realised drive saturated at %.4g; %s)\n", r.F_top, r.realised_max,
                r.stopped.c_str());
  else
    std::printf("  not unjammed up to F_d = %.6g: %s\n", r.lo, r.stopped.c_str());
  return 0;
}

// export --------------------------------------------------------------------
void add_export(CLI::App* c, Options& o) {
  c->add_option("file", o.export_path, "foamjam run file (H5MD)")->required();
  c->add_option("--format", o.export_format, "output format: extxyz (default)");
  c->add_option("--job", o.export_job, "a sweep file's job: its index (0, 1, ...) or name (job_00000)");
  o.add_output(c, "output file (default: the run file with .xyz)", false);
  o.add_force(c);
}
int exec_export(Options& o) {
  if (!fs::exists(o.export_path)) throw InputError("file", "\"" + o.export_path + "\"", "does not exist");
  if (o.output.empty()) o.output = (fs::path(o.export_path).replace_extension(".xyz")).string();
  check_output_path(o.output, o.force);
  const ExportResult r = export_run(o.export_path, o.export_format, o.output, o.export_job);
  if (!o.quiet)
    std::printf("%s -> %s: %ld frames of %ld bubbles (extended XYZ)\n", o.export_path.c_str(), o.output.c_str(), r.frames,
                r.bubbles);
  return 0;
}

// analyze -------------------------------------------------------------------
void add_analyze(CLI::App* c, Options& o) {
  c->add_option("files", o.analyze_paths, "foamjam H5MD files")->required();
  c->add_option("--spectrum", o.spectrum_of, "recompute the power spectrum of a stored observable (e.g. elastic_energy)");
  c->add_option("--window", o.spectrum_window, "window for --spectrum: hann (default) or none");
  c->add_flag("--csv", o.spectrum_csv, "with --spectrum: print the whole spectrum as CSV");
  c->add_flag("--collapse-per-seed", o.per_seed,
              "the collapse divides F_d by each seed's own F_d^u (default: the mean over the seeds)");
}
int exec_analyze(Options& o) {
  if (!o.spectrum_of.empty()) {
    if (o.analyze_paths.size() != 1)
      throw InputError("--spectrum", o.spectrum_of,
                       "recomputes from one file at a time; got " + std::to_string(o.analyze_paths.size()) + " files");
    return recompute_spectrum(o.analyze_paths[0], o.spectrum_of, o.spectrum_window, o.spectrum_csv);
  }
  return analyze_files(o.analyze_paths, o.per_seed);
}

// ramp ----------------------------------------------------------------------
void add_ramp(CLI::App* c, Options& o) {
  o.add_scene_job(c, "scene JSON file (its F_d should be below F_d^u)", "output H5MD file (stages under /analysis/ramp)",
                  "no summary");
  add_job_options(c, o.ramp);
}
int exec_ramp(Options& o) {
  const Scene s = o.scene_for_output(o.force);
  RampResult r;
  if (const auto rc = run_search_job(o, s, "ramp", [&](const Scene& sc) { return run_ramp(sc, o.ramp, o.output, o.force); }, r))
    return *rc;
  std::printf("%s -> %s\n", o.scene_path.c_str(), o.output.c_str());
  if (!r.jammed_first) {
    std::printf("  did not jam at F_d = %g within the run; nothing to ramp (lower F_d)\n", s.drive.F_d);
    return 0;
  }
  std::printf("  jammed at F_d = %g, t = %g\n", s.drive.F_d, r.t_jam);
  for (const auto& st : r.stages)
    std::printf("  F_d = %-10.6g %s (mean v_x %.3g)\n", st.F_d, st.flowed ? "flows" : "jammed", st.mean_vx);
  if (r.F_ramp > 0) std::printf("  ramped unjamming force %.6g\n", r.F_ramp);
  else std::printf("  no stage flowed up to %g\n", o.ramp.max_drive);
  return 0;
}

// compress ------------------------------------------------------------------
void add_compress(CLI::App* c, Options& o) {
  o.add_scene_job(c, "scene JSON file (a periodic box without a drive)",
                  "output H5MD file (states under /analysis/compression)", "no summary");
  add_job_options(c, o.compress);
}
int exec_compress(Options& o) {
  const Scene s = o.scene_for_output(o.force);
  check_compress(s, o.compress);
  CompressResult r;
  if (const auto rc = run_search_job(o, s, "compress", [&](const Scene& sc) { return run_compress(sc, o.compress, o.output, o.force); }, r))
    return *rc;
  std::printf("%s -> %s (protocol %s)\n", o.scene_path.c_str(), o.output.c_str(), o.compress.protocol.name());
  for (const auto& k : r.steps)
    std::printf("  phi = %-10.8f p = %-11.4g Z_nr = %-7.4g rattlers %-5ld %ld FIRE iterations%s\n", k.phi, k.pressure,
                k.Z_nonrattler, k.rattlers, k.iterations, k.converged ? "" : " (not converged)");
  if (o.compress.bisects()) {
    if (!r.bracketed) std::printf("  no jamming point: %s\n", r.stopped.c_str());
    else
      std::printf("  phi_c = %.8f, bracket [%.8f, %.8f]; at phi_hi: Z_c = %.5g, %ld non-rattlers, %ld contacts (%+ld beyond "
                  "isostatic)\n",
                  r.phi_c, r.phi_lo, r.phi_hi, r.jammed.Z_nonrattler, r.jammed.non_rattlers, r.jammed.nonrattler_contacts,
                  r.excess_contacts);
  }
  if (r.unconverged > 0)
    std::fprintf(stderr, "foamjam: warning: %ld minimisations hit prepare.max_iterations (their states are marked)\n",
                 r.unconverged);
  return 0;
}

// sweep ---------------------------------------------------------------------
void add_sweep(CLI::App* c, Options& o) {
  c->add_option("sweep", o.sweep_path, "sweep JSON file")->required();
  o.add_output(c, "output HDF5 file (job files go to OUTPUT.jobs/, the summary to OUTPUT's .csv)", false);
  c->add_flag("--dry-run", o.dry_run, "list the expanded jobs and their estimated cost; run nothing");
  c->add_flag("--resume", o.sweep.resume, "finish an interrupted sweep: run only jobs without a finished file");
  c->add_flag("--retry-failed", o.sweep.retry_failed, "with --resume: run the failed jobs (a timeout, say) again too");
  c->add_flag("--force", o.sweep.force, "discard an existing output and its job files");
  c->add_option("--threads-per-job", o.sweep.threads_per_job, "threads inside each job (default: 1 below 2e4 bubbles, else all)")
      ->check(CLI::Range(1, 4096));
  o.add_quiet(c, "no progress lines and no summary");
  o.add_threads(c);
}
int print_dry_run(const Options& o, const Sweep& sw) {
  double total = 0;
  long fire = 0, cap = 0;  // jobs that first minimise, and their largest iteration cap
  std::printf("%s: %ld %s jobs\n", o.sweep_path.c_str(), sw.size(), sw.kind.name());
  for (long k = 0; k < sw.size(); ++k) {
    std::printf("  %s", sw.name(k).c_str());
    for (const auto& [f, v] : sw.overrides(k)) std::printf("  %s=%s", f.c_str(), v.c_str());
    if (sw.job_kind() == JobKind::compress) { std::printf("  (%.0f bubbles)\n", sw.bubbles(k)); continue; }
    std::printf("  (%.3g bubble-steps)\n", sw.cost(k));
    total += sw.cost(k);
    if (sw.minimizes(k)) { ++fire; cap = std::max(cap, sw.max_iterations(k)); }
  }
  const int t = o.threads > 0 ? o.threads : omp_get_max_threads();
  if (sw.job_kind() == JobKind::compress) {
    std::printf("no estimate: a compress job runs as many FIRE minimisations as its protocol needs (docs/jamming.md)\n");
    return 0;
  }
  std::printf("estimated cost: %.3g bubble-steps%s; about %.0f s on %d threads at 2e7 bubble-steps/s per thread\n", total,
              sw.job_kind() == JobKind::run ? "" : " per probe or stage (unjam and ramp jobs run several)", total / (2e7 * t), t);
  if (fire > 0)
    std::printf("not in the estimate: %ld of the jobs first minimise their packing (FIRE to prepare.tolerance, as many\n"
                "iterations as the packing needs, at most prepare.max_iterations = %ld; one force evaluation each)\n",
                fire, cap);
  return 0;
}
int exec_sweep(Options& o) {
  Sweep sw = load_sweep_file(o.sweep_path);
  if (o.dry_run) {
    check_job_scenes(sw);
    return print_dry_run(o, sw);
  }
  if (o.output.empty()) throw InputError("-o/--output", "nothing", "a sweep needs an output file");
  const fs::path op(o.output);
  const fs::path dir = op.has_parent_path() ? op.parent_path() : fs::path(".");
  if (!fs::is_directory(dir))
    throw InputError("-o/--output", "\"" + o.output + "\"", "its directory " + dir.string() + " does not exist");
  SweepOptions so = o.sweep;
  if (so.retry_failed && !so.resume)
    throw InputError("--retry-failed", "given", "only with --resume (it re-runs a finished sweep's failed jobs)");
  install_interrupt_handlers();
  so.output = o.output;
  so.threads = o.threads;
  so.progress = !o.quiet && isatty(STDERR_FILENO);
  so.log = !o.quiet;
  try {
    SweepReport r = run_sweep(sw, so);
    if (sweep_rank() != 0) return 0;
    if (!o.quiet) {
      std::printf("%s -> %s (summary %s)\n", o.sweep_path.c_str(), o.output.c_str(),
                  (fs::path(o.output).parent_path() / (fs::path(o.output).stem().string() + ".csv")).string().c_str());
      std::printf("  %ld jobs: %ld run now, %ld finished before, %ld failed; %.1f s\n", r.total, r.ran, r.skipped,
                  r.failed, r.seconds);
      analyze_files({o.output});
    }
    return r.failed > 0 ? 3 : 0;
  } catch (const Interrupted& e) {
    std::cerr << "foamjam: sweep stopped: " << e.what() << "\n";
    return 130;
  }
}

const Command kCommands[] = {
    {"validate", "Check a scene file and print what it describes", add_validate, exec_validate},
    {"fields", "Print every scene field (key, default, unit, allowed, meaning) as a Markdown table: docs/scene.md's",
     add_fields, exec_fields},
    {"run", "Run one realisation of a scene into an H5MD file", add_run, exec_run},
    {"unjam", "Find the unjamming force F_d^u of a scene by bracketing and bisection", add_unjam, exec_unjam},
    {"export", "Write a run's frames for particle viewers (OVITO, ASE): extended XYZ", add_export, exec_export},
    {"analyze", "Summarise foamjam output files (several: also the across-run fit and collapse)", add_analyze,
     exec_analyze},
    {"ramp", "Jam the scene at its F_d, then raise F_d stage by stage until it flows", add_ramp, exec_ramp},
    {"compress", "Compress, decompress or bisect a static packing to its jamming point (quasi-static, FIRE each step)",
     add_compress, exec_compress},
    {"sweep", "Run a sweep (many realisations) into one HDF5 file and a CSV summary", add_sweep, exec_sweep},
};

}  // namespace

int main(int argc, char** argv) {
#ifdef FOAMJAM_MPI
  MpiSession mpi_session(&argc, &argv);
#endif
  CLI::App app{"foamjam: bubble-model simulations of wet foam flowing through a channel"};
  app.require_subcommand(1);
  app.set_version_flag("--version", FOAMJAM_VERSION);
  Options o;
  std::vector<std::pair<CLI::App*, const Command*>> subs;
  for (const Command& c : kCommands) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    c.add(sub, o);
    subs.emplace_back(sub, &c);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "foamjam: error: " << e.what() << "\n";
    return 2;
  }
  if (o.threads > 0) omp_set_num_threads(o.threads);
  try {
    for (const auto& [sub, c] : subs)
      if (*sub) return c->exec(o);
  } catch (const InputError& e) {
    std::cerr << "foamjam: error: " << e.what() << "\n";
    return 2;
  } catch (const RunError& e) {
    std::cerr << "foamjam: run failed: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "foamjam: internal error: " << e.what() << "\n";
    return 4;
  }
  return 0;
}
