// foamjam command line. Exit status: 0 success, 2 bad input (nothing
// written), 3 the run failed (what was written is kept and marked failed).
#include <omp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "foamjam/core/error.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"
#include "foamjam/sim/summary.hpp"
#include "foamjam/sweep/sweep.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/export.hpp"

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

}  // namespace

#ifdef FOAMJAM_MPI
#include <mpi.h>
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

int main(int argc, char** argv) {
#ifdef FOAMJAM_MPI
  MpiSession mpi_session(&argc, &argv);
#endif
  CLI::App app{"foamjam: bubble-model simulations of wet foam flowing through a channel"};
  app.require_subcommand(1);
  app.set_version_flag("--version", FOAMJAM_VERSION);

  int threads = 0;
  long steps = -1;
  std::string scene_path, output;
  bool force = false, quiet = false, deep = false, resume = false;
  auto add_threads = [&](CLI::App* c) {
    c->add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")
        ->check(CLI::Range(1, 4096));
  };
  // Scene overrides, as a sweep's axes: one scene file serves a study.
  std::vector<std::string> sets;
  std::optional<std::uint64_t> seed_override;
  auto add_overrides = [&](CLI::App* c) {
    c->add_option("--set", sets, "KEY=VALUE: set a dotted scene field (repeatable), e.g. --set forces.drive.F_d=0.3");
    c->add_option("--seed", seed_override, "replace the scene's seed");
  };
  auto scene_of = [&] { return load_scene_file(scene_path, sets, seed_override); };

  CLI::App* val = app.add_subcommand("validate", "Check a scene file and print what it describes");
  val->add_option("scene", scene_path, "scene JSON file")->required();
  val->add_flag("--prepare", deep, "also prepare the packing (minimise) and run the stability checks");
  add_threads(val);
  add_overrides(val);

  CLI::App* fld = app.add_subcommand("fields", "Print every scene field (key, default, unit, allowed, meaning) as a Markdown table: docs/scene.md's");

  CLI::App* run = app.add_subcommand("run", "Run one realisation of a scene into an H5MD file");
  run->add_option("scene", scene_path, "scene JSON file")->required();
  run->add_option("-o,--output", output, "output H5MD file")->required();
  run->add_flag("--force", force, "overwrite an existing output file");
  run->add_option("--steps", steps, "number of steps, overriding the scene (0: prepare and evaluate forces only)")
      ->check(CLI::Range(0L, 1000000000000L));
  run->add_flag("-q,--quiet", quiet, "no progress line and no summary");
  run->add_flag("--resume", resume,
                "continue an interrupted or killed run from OUTPUT.ckpt (scene output.checkpoint_every); "
                "without a checkpoint start over; a complete OUTPUT is left alone");
  add_threads(run);
  add_overrides(run);

  double rel_tol = 0.01;
  CLI::App* unj = app.add_subcommand("unjam", "Find the unjamming force F_d^u of a scene by bracketing and bisection");
  unj->add_option("scene", scene_path, "scene JSON file (its F_d is the first probe)")->required();
  unj->add_option("-o,--output", output, "output H5MD file (probes under /analysis/unjamming)")->required();
  unj->add_option("--rel-tol", rel_tol, "relative width of the final bracket (default 0.01)")
      ->check(CLI::Range(1e-6, 0.5));
  UnjamOptions unj_opt;
  unj->add_option("--criterion", unj_opt.criterion,
                  "jam criterion of the probes: persistent (default; jammed only if it stays stuck to the end) or first")
      ->check(CLI::IsMember({"persistent", "first"}));
  unj->add_option("--max-drive", unj_opt.F_max, "no probe above this F_d (default 10)")->check(CLI::PositiveNumber);
  unj->add_flag("--force", force, "overwrite an existing output file");
  unj->add_flag("-q,--quiet", quiet, "no summary");
  add_threads(unj);
  add_overrides(unj);

  std::vector<std::string> analyze_paths;
  std::string spectrum_of, spectrum_window = "hann";
  bool spectrum_csv = false;
  std::string export_path, export_format = "extxyz";
  CLI::App* exp = app.add_subcommand("export", "Write a run's frames for particle viewers (OVITO, ASE): extended XYZ");
  exp->add_option("file", export_path, "foamjam run file (H5MD)")->required();
  exp->add_option("--format", export_format, "output format: extxyz (default)");
  std::string export_job;
  exp->add_option("--job", export_job, "a sweep file's job: its index (0, 1, ...) or name (job_00000)");
  exp->add_option("-o,--output", output, "output file (default: the run file with .xyz)");
  exp->add_flag("--force", force, "overwrite an existing output file");

  CLI::App* ana = app.add_subcommand("analyze", "Summarise foamjam output files (several: also the across-run fit and collapse)");
  ana->add_option("files", analyze_paths, "foamjam H5MD files")->required();
  ana->add_option("--spectrum", spectrum_of, "recompute the power spectrum of a stored observable (e.g. elastic_energy)");
  ana->add_option("--window", spectrum_window, "window for --spectrum: hann (default) or none");
  ana->add_flag("--csv", spectrum_csv, "with --spectrum: print the whole spectrum as CSV");
  bool per_seed = false;
  ana->add_flag("--collapse-per-seed", per_seed,
                "the collapse divides F_d by each seed's own F_d^u (default: the mean over the seeds)");

  double ramp_step = 0.01, ramp_duration = 60, ramp_max = 10;
  CLI::App* rmp = app.add_subcommand("ramp", "Jam the scene at its F_d, then raise F_d stage by stage until it flows");
  rmp->add_option("scene", scene_path, "scene JSON file (its F_d should be below F_d^u)")->required();
  rmp->add_option("-o,--output", output, "output H5MD file (stages under /analysis/ramp)")->required();
  rmp->add_option("--step", ramp_step, "drive increment per stage (default 0.01)");
  rmp->add_option("--duration", ramp_duration, "stage duration in tau (default 60: three jam windows; a stage flows when its last window does)");
  rmp->add_option("--max-drive", ramp_max, "largest drive to try (default 10)");
  rmp->add_flag("--force", force, "overwrite an existing output file");
  rmp->add_flag("-q,--quiet", quiet, "no summary");
  add_threads(rmp);
  add_overrides(rmp);

  std::string sweep_path;
  bool dry_run = false;
  int threads_per_job = 0;
  CLI::App* swp = app.add_subcommand("sweep", "Run a sweep (many realisations) into one HDF5 file and a CSV summary");
  swp->add_option("sweep", sweep_path, "sweep JSON file")->required();
  swp->add_option("-o,--output", output, "output HDF5 file (job files go to OUTPUT.jobs/, the summary to OUTPUT's .csv)");
  swp->add_flag("--dry-run", dry_run, "list the expanded jobs and their estimated cost; run nothing");
  swp->add_flag("--resume", resume, "finish an interrupted sweep: run only jobs without a finished file");
  bool retry_failed = false;
  swp->add_flag("--retry-failed", retry_failed, "with --resume: run the failed jobs (a timeout, say) again too");
  swp->add_flag("--force", force, "discard an existing output and its job files");
  swp->add_option("--threads-per-job", threads_per_job, "threads inside each job (default: 1 below 2e4 bubbles, else all)")
      ->check(CLI::Range(1, 4096));
  swp->add_flag("-q,--quiet", quiet, "no progress lines and no summary");
  add_threads(swp);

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
  if (threads > 0) omp_set_num_threads(threads);

  try {
    if (*fld) {
      std::fputs(scene_fields_markdown().c_str(), stdout);
      return 0;
    }
    if (*val) {
      Scene s = scene_of();
      System sys = build_system(s);
      std::printf("%s: valid scene\n", scene_path.c_str());
      std::printf("  bubbles: %zu mobile, %zu fixed; box %.6g x %.6g\n", sys.p.n_mobile,
                  sys.p.size() - sys.p.n_mobile, sys.domain.Lx, sys.domain.Ly);
      std::printf("  terms: %s\n", terms_of(s).c_str());
      std::printf("  %s, dt = %g, mass = %g, %ld steps\n", s.dynamics.integrator.c_str(), s.dynamics.dt,
                  s.dynamics.mass, s.total_steps());
      for (const auto& w : scene_warnings(s)) std::printf("  warning: %s\n", w.c_str());
      if (deep) {
        Prepared pr = prepare_scene(s);
        std::printf("  prepared: %ld minimisation iterations, last displacement %.3g\n", pr.prepare.iterations,
                    pr.prepare.last_displacement);
        for (const auto& c : pr.checks)
          std::printf("  stability: %s = %.4g < %.4g ok\n", c.name.c_str(), c.value, c.limit);
      }
      return 0;
    }
    if (*exp) {
      if (!fs::exists(export_path)) throw InputError("file", "\"" + export_path + "\"", "does not exist");
      if (output.empty()) output = (fs::path(export_path).replace_extension(".xyz")).string();
      check_output_path(output, force);
      const ExportResult r = export_run(export_path, export_format, output, export_job);
      if (!quiet) std::printf("%s -> %s: %ld frames of %ld bubbles (extended XYZ)\n", export_path.c_str(), output.c_str(), r.frames, r.bubbles);
      return 0;
    }
    if (*run) {
      Scene s = scene_of();
      check_output_path(output, force || resume);
      RunOptions o;
      o.output = output;
      o.overwrite = force;
      o.resume = resume;
      if (steps >= 0) o.steps = steps;
      o.progress = !quiet && isatty(STDERR_FILENO);
      install_interrupt_handlers();  // SIGINT/SIGTERM: a clean stop, status "interrupted", exit 130
      RunSummary r;
      try {
        r = run_scene(s, o);
      } catch (const Interrupted& e) {
        std::cerr << "foamjam: run stopped: " << e.what() << "\n";
        return 130;
      }
      if (r.drive.depleted())
        std::fprintf(stderr,
                     "foamjam: warning: the realised drive fell to %.1f %% of the nominal F_d = %g over the measured window "
                     "(mean F_d %.4g, %.1f bubbles driven): the inlet thinned; forces.drive.mode \"plug\" or \"body\" "
                     "hold the total (docs/model-choices.md)\n",
                     100 * r.drive.ratio(), r.drive.nominal, r.drive.realised, r.drive.driven);
      if (r.already_complete) {
        if (!quiet) std::printf("%s is complete already: nothing to resume\n", output.c_str());
        return 0;
      }
      if (!quiet && r.resumed_from >= 0) std::printf("resumed from the checkpoint at step %ld\n", r.resumed_from);
      if (!quiet) {
        std::printf("%s -> %s\n", scene_path.c_str(), output.c_str());
        std::printf("  %ld mobile + %ld fixed bubbles, %ld steps, %d threads\n", r.n_mobile, r.n_fixed, r.steps,
                    omp_get_max_threads());
        if (s.prepare.minimize.value_or(false))
          std::printf("  prepared in %ld FIRE iterations\n", r.prepare.iterations);
        for (const auto& w : scene_warnings(s)) std::printf("  warning: %s\n", w.c_str());
        if (s.drive.on) std::printf("  drive (%s): N_d = %ld, F_p = %.6g\n", s.drive.mode.c_str(), r.driven_initial, r.F_p);
        if (s.drive.on && r.drive.samples > 0)
          std::printf("  realised drive over the measured window: F_d = %.6g of %.6g nominal (%.1f %%), walls take %.6g\n",
                      r.drive.realised, r.drive.nominal, 100 * r.drive.ratio(), r.drive.wall);
        const double rate = r.step_seconds > 0 ? double(r.steps) * double(r.n_mobile) / r.step_seconds : 0;
        std::printf("  %.2f s (%.3g bubble-steps/s), %ld neighbour-list builds\n", r.wall_seconds, rate, r.rebuilds);
        std::printf("  final: kinetic %.6g, elastic %.6g", r.final_energies.kinetic, r.final_energies.pair.elastic);
        if (s.attraction.on) std::printf(", attractive %.6g", r.final_energies.pair.attractive);
        std::printf("\n");
      }
      return 0;
    }
    if (*unj) {
      Scene s = scene_of();
      check_output_path(output, force);
      unj_opt.rel_tol = rel_tol;
      UnjamResult r = run_unjam(s, unj_opt, output, force);
      if (!quiet) {
        std::printf("%s -> %s (jam criterion %s)\n", scene_path.c_str(), output.c_str(), unj_opt.criterion.c_str());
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
      }
      return 0;
    }
    if (*ana) {
      if (!spectrum_of.empty()) {
        if (analyze_paths.size() != 1)
          throw InputError("--spectrum", spectrum_of, "recomputes from one file at a time; got " +
                                                          std::to_string(analyze_paths.size()) + " files");
        return recompute_spectrum(analyze_paths[0], spectrum_of, spectrum_window, spectrum_csv);
      }
      return analyze_files(analyze_paths, per_seed);
    }
    if (*swp) {
      Sweep sw = load_sweep_file(sweep_path);
      if (dry_run) {
        double total = 0;
        std::printf("%s: %ld %s jobs\n", sweep_path.c_str(), sw.size(), sw.kind.c_str());
        for (long k = 0; k < sw.size(); ++k) {
          std::printf("  %s", sw.name(k).c_str());
          for (const auto& [f, v] : sw.overrides(k)) std::printf("  %s=%s", f.c_str(), v.c_str());
          std::printf("  (%.3g bubble-steps)\n", sw.cost(k));
          total += sw.cost(k);
        }
        const int t = threads > 0 ? threads : omp_get_max_threads();
        std::printf("estimated cost: %.3g bubble-steps%s; about %.0f s on %d threads at 2e7 bubble-steps/s per thread\n",
                    total, sw.kind == "run" ? "" : " per probe or stage (unjam and ramp jobs run several)",
                    total / (2e7 * t), t);
        return 0;
      }
      if (output.empty()) throw InputError("-o/--output", "nothing", "a sweep needs an output file");
      const fs::path op(output);
      const fs::path dir = op.has_parent_path() ? op.parent_path() : fs::path(".");
      if (!fs::is_directory(dir))
        throw InputError("-o/--output", "\"" + output + "\"", "its directory " + dir.string() + " does not exist");
      install_interrupt_handlers();
      SweepOptions o;
      o.output = output;
      o.resume = resume;
      o.retry_failed = retry_failed;
      if (retry_failed && !resume) throw InputError("--retry-failed", "given", "only with --resume (it re-runs a finished sweep's failed jobs)");
      o.force = force;
      o.threads = threads;
      o.threads_per_job = threads_per_job;
      o.progress = !quiet && isatty(STDERR_FILENO);
      o.log = !quiet;
      try {
        SweepReport r = run_sweep(sw, o);
        if (sweep_rank() != 0) return 0;
        if (!quiet) {
          std::printf("%s -> %s (summary %s)\n", sweep_path.c_str(), output.c_str(),
                      (fs::path(output).parent_path() / (fs::path(output).stem().string() + ".csv")).string().c_str());
          std::printf("  %ld jobs: %ld run now, %ld finished before, %ld failed; %.1f s\n", r.total, r.ran, r.skipped,
                      r.failed, r.seconds);
        }
        if (!quiet) analyze_files({output});
        return r.failed > 0 ? 3 : 0;
      } catch (const Interrupted& e) {
        std::cerr << "foamjam: sweep stopped: " << e.what() << "\n";
        return 130;
      }
    }
    if (*rmp) {
      Scene s = scene_of();
      check_output_path(output, force);
      RampResult r = run_ramp(s, ramp_step, ramp_duration, ramp_max, output, force);
      if (!quiet) {
        std::printf("%s -> %s\n", scene_path.c_str(), output.c_str());
        if (!r.jammed_first) {
          std::printf("  did not jam at F_d = %g within the run; nothing to ramp (lower F_d)\n", s.drive.F_d);
        } else {
          std::printf("  jammed at F_d = %g, t = %g\n", s.drive.F_d, r.t_jam);
          for (const auto& st : r.stages)
            std::printf("  F_d = %-10.6g %s (mean v_x %.3g)\n", st.F_d, st.flowed ? "flows" : "jammed", st.mean_vx);
          if (r.F_ramp > 0) std::printf("  ramped unjamming force %.6g\n", r.F_ramp);
          else std::printf("  no stage flowed up to %g\n", ramp_max);
        }
      }
      return 0;
    }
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
