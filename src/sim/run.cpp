#include "foamjam/sim/run.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/sim/driver.hpp"

namespace foamjam {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Which observables a scene's terms give (nothing for a term it lacks).
// The drive's columns: the driven count, the applied total and its F_d
// equivalent; the walls': the total force on the fixed bubbles; each
// one-body term's power F . v summed over mobile bubbles (<key>_power);
// the obstacle's: the force on it along x (drag) and y (lift).
struct ObservableSet {
  std::vector<std::string> names, units;
  std::vector<std::size_t> body;  // the one-body terms that are on (BodyTerms order)
  bool att = false, visc = false, drive = false, walls = false, obstacle = false, shear = false;
  double Lx = 1;
  double unit = 1;  // F0 Ly
  explicit ObservableSet(const System& sys) {
    const ForceParams& fp = sys.ff.params();
    att = fp.mask & kAttraction;
    visc = fp.mask & kViscousTerms;
    drive = fp.drive;
    walls = sys.p.size() > sys.p.n_mobile;
    obstacle = sys.domain.has_obstacle;
    shear = sys.domain.wall_speed != 0;
    Lx = sys.domain.Lx;
    unit = sys.drive_unit();
    // Each name with its H5MD unit (reduced units: <R> = F0 = b = tau = 1;
    // "1 (...)": dimensionless, what it counts in brackets).
    auto add = [&](const char* n, const char* u) { names.push_back(n); units.push_back(u); };
    const char* energy = "F0 <R>";
    const char* power = "F0 <R>/tau";
    add("kinetic_energy", energy);
    add("elastic_energy", energy);
    add("contacts", "1 (pairs with delta > 0)");
    if (att) {
      add("attractive_energy", energy);
      add("attraction_well", energy);
      add("band_pairs", "1 (pairs with -eps <= delta <= 0)");
    }
    if (visc) add("dissipation_rate", power);
    if (drive) {
      add("drive_power", power);
      add("driven_bubbles", "1 (bubbles)");
      add("drive_force", "F0");
      add("drive_F_d", "1 (F_d: drive_force / (F0 Ly/<R>))");
    }
    if (walls) { add("wall_force_x", "F0"); add("wall_force_y", "F0"); }
    if (obstacle) { add("obstacle_drag", "F0"); add("obstacle_lift", "F0"); }
    if (shear) { add("shear_stress_top", "F0/<R>"); add("shear_stress_bottom", "F0/<R>"); }
    std::size_t k = 0;
    std::apply([&](const auto&... t) {
      ((t.on ? (body.push_back(k), names.push_back(std::string(t.key) + "_power"), units.push_back(power)) : void(), ++k), ...);
    }, fp.body);
  }
  std::vector<double> row(const Energies& e) const {
    std::vector<double> r = {e.kinetic, e.pair.elastic, double(e.pair.contacts)};
    if (att) { r.push_back(e.pair.attractive); r.push_back(e.pair.well); r.push_back(double(e.pair.band_pairs)); }
    if (visc) r.push_back(e.pair.dissipation);
    if (drive) for (double v : {e.drive_power, double(e.drive.driven), e.drive.force, e.drive.force / unit}) r.push_back(v);
    if (walls) { r.push_back(e.drive.wall_fx); r.push_back(e.drive.wall_fy); }
    if (obstacle) { r.push_back(e.drive.obstacle_fx); r.push_back(e.drive.obstacle_fy); }
    if (shear) { r.push_back(-e.drive.top_fx / Lx); r.push_back(e.drive.bottom_fx / Lx); }
    for (std::size_t k : body) r.push_back(e.body_power[k]);
    return r;
  }
};

}  // namespace

StabilityCheck drive_check(const System& sys, const Scene& s, double F_d) {
  StabilityCheck c;
  const double F = max_drive_per_bubble(sys, F_d), F0 = s.forces.repulsion.F0, margin = s.stability.margin;
  // A bubble's cage: at most six equal neighbours touch it, and each pushes
  // back with at most F0 (harmonic repulsion at full overlap, k_r Rs = F0).
  // A larger per-bubble push can carry the bubble through its cage.
  constexpr double kCage = 6.0;
  c.name = "drive per bubble: F_max/F0 (F_max = " + fmt_num(F, 4) +
           ", the largest force the drive mode can put on one bubble; its cage of at most 6 neighbours pushes "
           "back with at most 6 F0), times stability.margin = " + fmt_num(margin, 4);
  c.value = F / F0 * margin;
  c.limit = kCage;
  c.field = "forces.drive (F_d, mode)";
  c.advice = sys.drive_mode == DriveMode::inlet_instantaneous
                 ? "use forces.drive.mode \"plug\" or \"body\" (they hold the total without concentrating it), or lower "
                   "forces.drive.F_d to at most " + fmt_num(kCage * F_d * F0 / (F * margin), 4)
                 : "lower forces.drive.F_d to at most " + fmt_num(kCage * F_d * F0 / (F * margin), 4) +
                       ", lengthen the inlet (forces.drive.H) or use forces.drive.mode \"body\"";
  return c;
}

Prepared prepare_scene(const Scene& s) {
  Prepared pr{build_system(s), make_integrator(s), {}, {}};
  System& sys = pr.sys;
  if (s.prepare.minimize.value_or(false) && !(sys.ff.params().mask & kConservativeTerms))
    throw InputError("prepare.minimize", "true",
                     "nothing to minimise: the scene has no repulsion or attraction (forces.repulsion absent); add "
                     "forces.repulsion or set prepare.minimize to false");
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
  // The run's images count from its start, not from the lattice FIRE relaxed.
  std::fill(sys.p.image_x.begin(), sys.p.image_x.end(), 0);
  std::fill(sys.p.image_y.begin(), sys.p.image_y.end(), 0);
  std::string what;
  const long bad = sys.find_bad_bubble(s.stability.v_max, what);
  if (bad >= 0) throw RunError("prepare: bubble " + std::to_string(bad) + " is unusable after preparation: " + what);
  set_drive_from_count(sys, s);
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
  sys.compute_forces(false);  // the integrator's precondition: forces at the state
  pr.checks = pr.integrator->stability(sys, s);
  if (s.drive.on) pr.checks.push_back(drive_check(sys, s, s.drive.F_d));
  for (const auto& c : pr.checks) {
    if (c.ok()) continue;
    std::ostringstream v;
    v << c.value;
    throw InputError(c.field, v.str(),
                     c.name + " must stay below " + std::to_string(int(c.limit)) +
                         (c.field == StabilityCheck{}.field ? " for " + pr.integrator->name() : std::string()) + ": " +
                         c.advice);
  }
  // A signal after FIRE's last poll stops the caller before it writes.
  if (interrupted()) throw Interrupted("preparation: interrupted (SIGINT or SIGTERM)");
  return pr;
}

namespace {

// Every analysis's state under "analysis.<k>.<name>." (k: its position).
class Prefixed final : public StateIO {
 public:
  Prefixed(StateIO& base, std::string prefix) : b_(base), p_(std::move(prefix)) {}
  bool loading() const override { return b_.loading(); }
  void io(const std::string& n, std::vector<double>& v) override { b_.io(p_ + n, v); }
  void io(const std::string& n, std::vector<std::uint64_t>& v) override { b_.io(p_ + n, v); }

 private:
  StateIO& b_;
  std::string p_;
};

}  // namespace

Prepared prepare_for_output(const Scene& s, const std::string& output) {
  try {
    return prepare_scene(s);
  } catch (const Interrupted& e) {
    throw Interrupted(std::string(e.what()) + "; nothing was written (the output is created after the preparation)" +
                      (std::filesystem::exists(output) ? "; " + output + " is as it was" : std::string()) +
                      "; run the same command again to start over");
  }
}

std::string part_path(const std::string& output) { return output + ".part"; }
std::string checkpoint_path(const std::string& output) { return output + ".ckpt"; }

RunSummary run_scene(const Scene& s, const RunOptions& opt) {
  namespace fs = std::filesystem;
  const auto t0 = Clock::now();
  RunSummary sum;
  const std::string part = part_path(opt.output), ckpt = checkpoint_path(opt.output);
  const std::string scene_json = scene_to_json(s);
  if (opt.resume && fs::exists(opt.output) && h5_status(opt.output) == "complete") {
    sum.already_complete = true;
    return sum;
  }
  const bool resuming = opt.resume && fs::exists(ckpt);
  // Starting over replaces a file that holds results only with --force:
  // --resume without a checkpoint would start over and replace the output,
  // and a fresh run would replace the checkpoint of an unfinished one.
  if (opt.resume && !resuming && fs::exists(opt.output) && !opt.overwrite) {
    const std::string st = h5_status(opt.output);
    throw InputError("--resume", "\"" + opt.output + "\"" + (st.empty() ? std::string() : " (status " + st + ")"),
                     "there is no checkpoint " + ckpt + " to continue from, so --resume would start over from step 0 "
                     "and replace it: add --force to start over, or move the file away");
  }
  if (!opt.resume && !opt.overwrite && fs::exists(ckpt)) {
    std::string at;
    try {
      const auto v = h5_read_doubles(ckpt, "/checkpoint/step");
      if (v.size() == 1) at = " (step " + std::to_string(long(v[0])) + ")";
    } catch (const std::exception&) {
    }
    throw InputError("-o/--output", "\"" + opt.output + "\"",
                     "has a checkpoint " + ckpt + at + " of an unfinished run; pass --resume to continue from it or "
                     "--force to start over (which deletes it)");
  }
  if (resuming) {
    // The checkpoint must come from this very scene.
    std::string stored;
    try {
      stored = h5_read_string(ckpt, "/parameters/scene");
    } catch (const std::exception&) {
      throw InputError("--resume", "\"" + ckpt + "\"", "is not a readable foamjam checkpoint; delete it to start over");
    }
    if (stored != scene_json)
      throw InputError("--resume", "\"" + ckpt + "\"",
                       "was written for another scene (its /parameters/scene differs); delete it or run that scene");
  }
  Prepared pr;
  long step0 = 0;
  std::unique_ptr<H5mdWriter> writer;
  if (resuming) {
    pr.sys = build_system(s);
    pr.integrator = make_integrator(s);
    std::error_code ec;
    fs::copy_file(ckpt, part, fs::copy_options::overwrite_existing, ec);
    if (ec) throw RunError("--resume: cannot copy " + ckpt + " to " + part + ": " + ec.message());
    writer = std::make_unique<H5mdWriter>(part, H5mdWriter::Reopen{});
  } else {
    pr = prepare_for_output(s, opt.output);
  }
  System& sys = pr.sys;
  Integrator& integ = *pr.integrator;
  const long total = opt.steps ? *opt.steps : s.total_steps();
  const double dt = s.dynamics.dt;
  ObservableSet obs(sys);
  const AnalysisContext actx{sys.domain.Lx, sys.domain.Ly, sys.ff.params().H, dt, s.output.observables_every,
                             s.run.transient, double(total) * dt};
  auto analyses = build_analyses(s.analysis, actx);
  if (s.drive.on) analyses.push_back(make_drive_balance(actx, s.drive.F_d, sys.drive_unit(), sys.domain.has_obstacle));
  if (sys.domain.wall_speed != 0) analyses.push_back(make_shear_balance(actx, sys.domain.wall_speed));
  // The whole restart state: step, system, analyses (in build order).
  auto state = [&](StateIO& a) {
    a.io("step", step0);
    long planned = total;
    a.io("total_steps", planned);
    if (a.loading() && planned != total)
      throw InputError("--resume", std::to_string(total) + " steps",
                       "the checkpoint was written by a run of " + std::to_string(planned) + " steps (give the same --steps)");
    sys.state(a);
    for (std::size_t k = 0; k < analyses.size(); ++k) {
      Prefixed pa(a, "analysis." + std::to_string(k) + "." + analyses[k]->name() + ".");
      analyses[k]->state(pa);
    }
  };
  if (resuming) {
    writer->load_checkpoint(state);
  } else {
    // A checkpoint left by an earlier run of this output (--force) is not
    // this run's: drop it, so that --resume never mixes the two.
    std::error_code ec;
    fs::remove(ckpt, ec);
    fs::remove(ckpt + ".tmp", ec);
    writer = std::make_unique<H5mdWriter>(part, true, sys.domain.label(), sys.p, scene_json);
    writer->set_parameter("prepare_iterations", double(pr.prepare.iterations));
    writer->set_parameter("prepare_last_displacement", pr.prepare.last_displacement);
    writer->set_parameter("driven_initial", double(sys.driven_initial));
    writer->set_parameter("F_p", sys.ff.params().F_p);
    writer->set_parameter("steps", double(total));
    writer->set_parameter("integrator", integ.name());
    for (std::size_t k = 0; k < pr.checks.size(); ++k)
      writer->set_parameter("stability_" + std::to_string(k), pr.checks[k].value);
    writer->declare_observables(obs.names, obs.units, std::size_t(total / s.output.observables_every + 1));
  }
  H5mdWriter& w = *writer;
  // The step this process starts from, and the step of the checkpoint on
  // disk (-1: none), which --resume would continue from.
  const long start_step = step0;
  long ckpt_step = resuming ? step0 : -1;
  const long builds0 = resuming ? sys.nl.builds() : 0;  // the checkpoint's list builds are not this process's
  sum.prepare = pr.prepare;
  sum.checks = pr.checks;
  sum.n_mobile = long(sys.p.n_mobile);
  sum.n_fixed = long(sys.p.size() - sys.p.n_mobile);
  sum.driven_initial = sys.driven_initial;
  sum.F_p = sys.ff.params().F_p;
  sum.resumed_from = resuming ? start_step : -1;
  sum.started_over = opt.resume && !resuming;
  w.set_run_info("threads", double(omp_get_max_threads()));
  const long first_measured = std::lround(s.run.transient / dt) + 1;
  long last_step = step0;
  auto write_analyses = [&] {
    for (const auto& a : analyses) a->finish(last_step, double(last_step) * dt, sys);
    for (const auto& a : analyses) a->write(w);
  };
  // Ends the run: the status, the file closed and renamed to its name (a
  // reader never sees a half-written file under the output's name), the
  // checkpoint removed unless the run can still be resumed from it.
  auto close_out = [&](const std::string& status, const std::string& error) {
    w.finish(status, error);
    writer.reset();
    std::error_code ec;
    fs::rename(part, opt.output, ec);
    if (ec) throw RunError("cannot rename " + part + " to " + opt.output + ": " + ec.message());
    if (status != "interrupted") fs::remove(ckpt, ec);
    fs::remove(ckpt + ".tmp", ec);  // a checkpoint a kill interrupted
  };

  if (!resuming) {
    const Energies e = sys.energies();  // forces on every bubble, energies at step 0
    w.write_frame(0, 0.0, sys.p);
    w.append_observables(0, 0.0, obs.row(e));
    w.flush();
  }

  // The run's observers, in the order they act after a step: the
  // observables, the analyses (the measured window), frames (also at the
  // step the analyses stop the run), checkpoints, the progress line.
  const long fe = s.output.frames_every, oe = s.output.observables_every, ce = s.output.checkpoint_every;
  const auto ts = Clock::now();
  auto last_report = ts;
  EveryObserver observables(0, oe, [&](long step, double t, const System&, const Energies* e) {
    w.append_observables(step, t, obs.row(*e));
  }, true);
  AnalysesObserver measured(analyses, first_measured);
  struct Frames final : StepObserver {
    long fe, total;
    H5mdWriter& w;
    const StepObserver& stopper;
    Frames(long f, long t, H5mdWriter& wr, const StepObserver& st) : fe(f), total(t), w(wr), stopper(st) {}
    long next_event(long step) const override { return fe > 0 ? std::min(next_multiple(step, fe), total) : total; }
    void observe(long step, double t, const System& sys, const Energies*) override {
      if ((fe > 0 && step % fe == 0) || step == total || stopper.stop_requested()) {
        w.write_frame(step, t, sys.p);
        w.flush();
      }
    }
  } frames(fe, total, w, measured);
  EveryObserver checkpoints(ce, std::max(ce, 1L), [&](long step, double, const System&, const Energies*) {
    if (step < total) {
      step0 = step;
      w.snapshot(ckpt, state);
      ckpt_step = step;
    }
  });
  EveryObserver progress(0, 256, [&](long step, double, const System&, const Energies*) {
    if (!opt.progress || seconds_since(last_report) <= 0.5) return;
    last_report = Clock::now();
    const double rate = double(step - start_step) / seconds_since(ts);  // this process's steps
    std::fprintf(stderr, "\r  %5.1f%%  step %ld/%ld  %.3g bubble-steps/s  ETA %.0f s   ", 100.0 * double(step) / double(total),
                 step, total, rate * double(sys.p.n_mobile), double(total - step) / rate);
    std::fflush(stderr);
  });
  std::vector<StepObserver*> observers = {&observables, &measured, &frames};
  if (ce > 0) observers.push_back(&checkpoints);
  if (opt.progress) observers.push_back(&progress);
  LoopSpec ls;
  ls.from = step0;
  ls.to = total;
  ls.dt = dt;
  ls.v_max = s.stability.v_max;
  ls.group_steps = opt.group_steps;
  ls.kept = "; the run stopped and the file keeps everything written before it";
  // What the file keeps and what --resume would do.
  auto after_interrupt = [&] {
    std::string m = "; " + opt.output + " keeps everything written up to it (status interrupted); ";
    if (ckpt_step >= 0)
      return m + "run again with --resume to continue from step " + std::to_string(ckpt_step) + " (the checkpoint " +
             ckpt + ")";
    m += ce > 0 ? "there is no checkpoint yet (the first is due at step " + std::to_string(ce) + ")"
                : std::string("there is no checkpoint (output.checkpoint_every is 0)");
    return m + ", so --resume would start over from step 0, and it replaces " + opt.output + " only with --force";
  };
  LoopEnd end;
  try {
    end = run_loop(sys, integ, observers, ls, &last_step);
  } catch (const Interrupted& e) {
    const std::string m = e.what() + after_interrupt();
    write_analyses();
    close_out("interrupted", m);
    throw Interrupted(m);
  } catch (const StepFailure& e) {
    write_analyses();
    close_out("failed", e.what());
    throw;
  }
  last_step = end.step;
  sum.steps = end.step;
  sum.steps_run = end.step - start_step;
  sum.stopped_early = end.stopped;
  if (opt.progress && total > 0) std::fprintf(stderr, "\r%70s\r", "");
  sum.jam = jam_verdict(analyses);
  w.set_parameter("steps_done", double(sum.steps));
  sum.step_seconds = seconds_since(ts);
  sum.rebuilds = sys.nl.builds() - builds0;
  sum.final_energies = sys.energies();
  sum.wall_seconds = seconds_since(t0);
  write_analyses();
  sum.drive = drive_balance(analyses);
  sum.shear = shear_balance(analyses);
  w.set_run_info("wall_seconds", sum.wall_seconds);
  w.set_run_info("step_seconds", sum.step_seconds);
  close_out("complete", "");
  return sum;
}

}  // namespace foamjam
