#include "foamjam/sim/run.hpp"

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/h5md.hpp"

namespace foamjam {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Which observables a scene's terms give (nothing for a term it lacks).
struct ObservableSet {
  std::vector<std::string> names;
  bool att = false, visc = false, drive = false;
  explicit ObservableSet(const ForceParams& fp) {
    att = fp.mask & kAttraction;
    visc = fp.mask & (kViscous | kViscousExtended);
    drive = fp.drive;
    names = {"kinetic_energy", "elastic_energy", "contacts"};
    if (att) for (const char* n : {"attractive_energy", "attraction_well", "band_pairs"}) names.push_back(n);
    if (visc) names.push_back("dissipation_rate");
    if (drive) names.push_back("drive_power");
  }
  std::vector<double> row(const Energies& e) const {
    std::vector<double> r = {e.kinetic, e.pair.elastic, double(e.pair.contacts)};
    if (att) { r.push_back(e.pair.attractive); r.push_back(e.pair.well); r.push_back(double(e.pair.band_pairs)); }
    if (visc) r.push_back(e.pair.dissipation);
    if (drive) r.push_back(e.drive_power);
    return r;
  }
};

}  // namespace

Prepared prepare_scene(const Scene& s) {
  Prepared pr{build_system(s), make_integrator(s), {}, {}};
  System& sys = pr.sys;
  if (s.prepare.minimize.value_or(false)) {
    pr.prepare = minimize_fire(sys, s.prepare.tolerance, s.prepare.max_iterations);
    if (!pr.prepare.converged) {
      std::ostringstream m;
      m << "prepare: the minimisation did not converge in " << pr.prepare.iterations
        << " iterations (last max displacement " << pr.prepare.last_displacement << ", max force "
        << pr.prepare.max_force << "; tolerance " << s.prepare.tolerance
        << "); raise prepare.max_iterations or prepare.tolerance";
      throw RunError(m.str());
    }
  }
  std::string what;
  const long bad = sys.find_bad_bubble(s.stability.v_max, what);
  if (bad >= 0) throw RunError("prepare: bubble " + std::to_string(bad) + " is unusable after preparation: " + what);
  set_drive_from_count(sys, s);
  sys.refresh_neighbours(true, true);
  sys.compute_forces(false);  // the integrator's precondition: forces at the state
  pr.checks = pr.integrator->stability(sys, s);
  for (const auto& c : pr.checks) {
    if (c.ok()) continue;
    std::ostringstream v;
    v << c.value;
    throw InputError("dynamics (mass, dt)", v.str(),
                     c.name + " must stay below " + std::to_string(int(c.limit)) + " for " +
                         pr.integrator->name() + ": " + c.advice);
  }
  return pr;
}

RunSummary run_scene(const Scene& s, const RunOptions& opt) {
  const auto t0 = Clock::now();
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  Integrator& integ = *pr.integrator;
  RunSummary sum;
  sum.prepare = pr.prepare;
  sum.checks = pr.checks;
  sum.n_mobile = long(sys.p.n_mobile);
  sum.n_fixed = long(sys.p.size() - sys.p.n_mobile);
  sum.driven_initial = sys.driven_initial;
  sum.F_p = sys.ff.params().F_p;
  const long total = opt.steps ? *opt.steps : s.total_steps();
  const double dt = s.dynamics.dt;

  H5mdWriter w(opt.output, opt.overwrite, sys.box.Lx, sys.box.Ly, sys.p, scene_to_json(s));
  w.set_parameter("prepare_iterations", double(pr.prepare.iterations));
  w.set_parameter("prepare_last_displacement", pr.prepare.last_displacement);
  w.set_parameter("driven_initial", double(sys.driven_initial));
  w.set_parameter("F_p", sys.ff.params().F_p);
  w.set_parameter("steps", double(total));
  w.set_parameter("integrator", integ.name());
  for (std::size_t k = 0; k < pr.checks.size(); ++k)
    w.set_parameter("stability_" + std::to_string(k), pr.checks[k].value);
  w.set_run_info("threads", double(omp_get_max_threads()));
  ObservableSet obs(sys.ff.params());
  w.declare_observables(obs.names);
  // Analyses the scene names (none: an empty list, nothing sampled).
  auto analyses = build_analyses(s.analysis, AnalysisContext{sys.box.Lx, sys.box.Ly, sys.ff.params().H, dt,
                                                             s.output.observables_every, s.run.transient,
                                                             double(total) * dt});
  const long first_measured = std::lround(s.run.transient / dt) + 1;
  long last_step = 0;
  auto write_analyses = [&] {
    for (const auto& a : analyses) a->finish(last_step, double(last_step) * dt, sys);
    for (const auto& a : analyses) a->write(w);
  };

  Energies e = sys.energies();  // forces on every bubble, energies at step 0
  w.write_frame(0, 0.0, sys.p);
  w.append_observables(0, 0.0, obs.row(e));
  w.flush();

  const long fe = s.output.frames_every, oe = s.output.observables_every;
  const auto ts = Clock::now();
  auto last_report = ts;
  for (long step = 1; step <= total; ++step) {
    const bool sample = step % oe == 0;
    const bool frame = (fe > 0 && step % fe == 0) || step == total;
    StepResult r = integ.step(sys, sample);
    last_step = step;
    if (r.bad) {
      std::string what;
      const long id = sys.find_bad_bubble(s.stability.v_max, what);
      std::ostringstream m;
      if (!r.error.empty()) m << "step " << step << " (t = " << step * dt << "): " << r.error
                              << "; the run stopped and the file keeps everything written before it";
      else m << "step " << step << " (t = " << step * dt << "): bubble " << id << " " << what
        << "; the run stopped and the file keeps everything written before it (a numerical instability: try a smaller dynamics.dt or a larger dynamics.mass; a scene without viscous terms has nothing that stops the drive)";
      write_analyses();
      w.finish("failed", m.str());
      throw RunError(m.str());
    }
    if (sample) {
      e.pair = r.pair;
      e.kinetic = sys.kinetic_energy();
      e.drive_power = sys.ff.drive_power(sys.p, sys.box);
      w.append_observables(step, step * dt, obs.row(e));
    }
    bool stop = false;
    if (step >= first_measured)
      for (const auto& a : analyses) {
        a->sample(step, step * dt, sys, sample ? &e : nullptr);
        stop |= a->stop_requested();
      }
    if (frame || stop) {
      w.write_frame(step, step * dt, sys.p);
      w.flush();
    }
    if ((step & 255) == 0 && interrupted()) {
      const std::string m = "interrupted at step " + std::to_string(step) + " (SIGINT or SIGTERM)";
      write_analyses();
      w.finish("failed", m);
      throw Interrupted(m);
    }
    if (opt.progress && (step & 255) == 0 && seconds_since(last_report) > 0.5) {
      last_report = Clock::now();
      const double el = seconds_since(ts);
      const double rate = double(step) / el;
      std::fprintf(stderr, "\r  %5.1f%%  step %ld/%ld  %.3g bubble-steps/s  ETA %.0f s   ", 100.0 * step / total,
                   step, total, rate * double(sys.p.n_mobile), double(total - step) / rate);
      std::fflush(stderr);
    }
    if (stop) {  // jammed: the run ends here, with a last frame
      sum.steps = step;
      sum.stopped_early = true;
      break;
    }
  }
  if (opt.progress && total > 0) std::fprintf(stderr, "\r%70s\r", "");
  if (!sum.stopped_early) sum.steps = total;
  sum.jam = jam_verdict(analyses);
  w.set_parameter("steps_done", double(sum.steps));
  sum.step_seconds = seconds_since(ts);
  sum.rebuilds = sys.nl.builds();
  sum.final_energies = sys.energies();
  sum.wall_seconds = seconds_since(t0);
  write_analyses();
  w.set_run_info("wall_seconds", sum.wall_seconds);
  w.set_run_info("step_seconds", sum.step_seconds);
  w.finish("complete");
  return sum;
}

}  // namespace foamjam
