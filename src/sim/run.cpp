#include "foamjam/sim/run.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <omp.h>
#include <sstream>
#include <tuple>
#include <utility>

#include "foamjam/analysis/frame_fields.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/observables.hpp"
#include "foamjam/sim/time_loop.hpp"

namespace foamjam {
namespace {

using Clock = std::chrono::steady_clock;

// Which observables a scene's terms give (nothing for a term it lacks).
// The drive's columns: the driven count, the applied total and its F_d
// equivalent; the boundaries' (model/observables.hpp) where they apply;
// each one-body term's power F . v summed over mobile bubbles
// (<key>_power).
struct ObservableSet {
  std::vector<std::string> names, units;
  std::vector<std::size_t> body;  // the one-body terms that are on (BodyTerms order)
  bool att = false, visc = false, drive = false;
  std::array<bool, std::tuple_size_v<BoundaryObservables>> boundary{};  // which apply
  double Lx = 1;
  double unit = 1;  // F0 Ly
  explicit ObservableSet(const System& sys) {
    const ForceParams& fp = sys.ff.params();
    att = fp.mask & kAttraction;
    visc = fp.mask & kViscousTerms;
    drive = fp.drive;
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
    for_each_boundary([&](auto b, std::size_t k) {
      boundary[k] = decltype(b)::on(sys);
      if (boundary[k])
        for (const ObservableColumn& c : decltype(b)::columns) add(c.name, c.unit);
    });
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
    for_each_boundary([&](auto b, std::size_t k) {
      if (boundary[k]) decltype(b)::values(e.boundary, Lx, r);
    });
    for (std::size_t k : body) r.push_back(e.body_power[k]);
    return r;
  }
  // f(B{}, k) for each boundary's observables B, k its place in the list.
  template <class F>
  static void for_each_boundary(F&& f) {
    [&]<std::size_t... K>(std::index_sequence<K...>) {
      (f(std::tuple_element_t<K, BoundaryObservables>{}, K), ...);
    }(std::make_index_sequence<std::tuple_size_v<BoundaryObservables>>{});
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
  set_drive_from_count(sys, s);
  finish_preparation(pr, s);
  return pr;
}

void finish_preparation(Prepared& pr, const Scene& s) {
  System& sys = pr.sys;
  set_initial_velocities(sys, s);
  std::string what;
  const long bad = sys.find_bad_bubble(s.stability.v_max, what);
  if (bad >= 0) throw RunError("prepare: bubble " + std::to_string(bad) + " is unusable after preparation: " + what);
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
  // The frames' canonical state (output.frames_exact) from the first one on:
  // a run started from frame 0 continues with this run's bits.
  if (s.output.frames_exact) sys.canonicalise();
  // A signal after FIRE's last poll stops the caller before it writes.
  if (interrupted()) throw Interrupted("preparation: interrupted (SIGINT or SIGTERM)");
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

namespace {

namespace fs = std::filesystem;

// Whether the run continues from the output's checkpoint. Refuses, before
// anything is written, to replace a file that holds results without
// --force: --resume without a checkpoint would start over and replace the
// output, and a fresh run would replace the checkpoint of an unfinished
// one; a checkpoint must come from this very scene.
bool check_outputs(const RunOptions& opt, const std::string& ckpt, const std::string& scene_json) {
  const bool resuming = opt.resume && fs::exists(ckpt);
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
  return resuming;
}

// One `run` job, in the order it happens: open (prepare, or reopen the
// checkpoint), the loop with its observers, close. Its members are the
// state the steps share; the restart state (state()) is step, system and
// analyses.
class RunJob {
 public:
  RunJob(const Scene& s, const RunOptions& opt)
      : s_(s), opt_(opt), part_(part_path(opt.output)), ckpt_(checkpoint_path(opt.output)),
        scene_json_(scene_to_json(s)) {}

  RunSummary run() {
    const auto t0 = Clock::now();
    if (opt_.resume && fs::exists(opt_.output) && h5_status(opt_.output) == "complete") {
      sum_.already_complete = true;
      return sum_;
    }
    resuming_ = check_outputs(opt_, ckpt_, scene_json_);
    open();
    const LoopEnd end = loop();
    System& sys = pr_.sys;
    last_step_ = end.step;
    sum_.steps = end.step;
    sum_.steps_run = end.step - start_step_;
    sum_.stopped_early = end.stopped;
    if (opt_.progress && total_ > 0) std::fprintf(stderr, "\r%70s\r", "");
    sum_.jam = jam_verdict(analyses_);
    writer_->set_parameter("steps_done", double(sum_.steps));
    sum_.step_seconds = seconds_since(ts_);
    sum_.rebuilds = sys.nl.builds() - builds0_;
    sum_.final_energies = sys.energies();
    sum_.wall_seconds = seconds_since(t0);
    write_analyses();
    sum_.drive = drive_balance(analyses_);
    sum_.shear = shear_balance(analyses_);
    writer_->set_run_info(kWallSecondsAttr, sum_.wall_seconds);
    writer_->set_run_info("step_seconds", sum_.step_seconds);
    close_out("complete", "");
    return sum_;
  }

 private:
  // The system (prepared, or built and then loaded from the checkpoint),
  // the analyses, and the open output under its .part name.
  void open() {
    if (resuming_) {
      pr_.sys = build_system(s_);
      pr_.integrator = make_integrator(s_);
      std::error_code ec;
      fs::copy_file(ckpt_, part_, fs::copy_options::overwrite_existing, ec);
      if (ec) throw RunError("--resume: cannot copy " + ckpt_ + " to " + part_ + ": " + ec.message());
      writer_ = std::make_unique<H5mdWriter>(part_, H5mdWriter::Reopen{});
    } else if (!opt_.from.empty()) {
      pr_ = prepare_from_frame(s_, opt_.from, opt_.from_frame);
    } else {
      pr_ = prepare_for_output(s_, opt_.output);
    }
    System& sys = pr_.sys;
    total_ = opt_.steps ? *opt_.steps : s_.total_steps();
    dt_ = s_.dynamics.dt;
    obs_ = std::make_unique<ObservableSet>(sys);
    const AnalysisContext actx{sys.domain.Lx, sys.domain.Ly, sys.ff.params().H, dt_, s_.output.observables_every,
                               s_.run.transient, double(total_) * dt_, sys.domain.outlet.every};
    analyses_ = build_analyses(s_.analysis, actx);
    if (s_.drive.on)
      analyses_.push_back(make_drive_balance(actx, s_.drive.F_d, sys.drive_unit(), sys.domain.has_obstacle));
    if (sys.domain.wall_speed != 0) analyses_.push_back(make_shear_balance(actx, sys.domain.wall_speed));
    if (sys.domain.lees_edwards) analyses_.push_back(make_bulk_shear(actx, sys.domain.le_rate));
    if (resuming_) writer_->load_checkpoint([this](StateIO& a) { state(a); });
    else create_file();
    start_step_ = step0_;
    ckpt_step_ = resuming_ ? step0_ : -1;
    builds0_ = resuming_ ? sys.nl.builds() : 0;  // the checkpoint's list builds are not this process's
    sum_.prepare = pr_.prepare;
    sum_.checks = pr_.checks;
    sum_.n_mobile = long(sys.p.n_mobile);
    sum_.n_fixed = long(sys.p.size() - sys.p.n_mobile);
    sum_.driven_initial = sys.driven_initial;
    sum_.F_p = sys.ff.params().F_p;
    sum_.resumed_from = resuming_ ? start_step_ : -1;
    sum_.started_over = opt_.resume && !resuming_;
    writer_->set_run_info("threads", double(omp_get_max_threads()));
    last_step_ = step0_;
    if (!resuming_) {
      const Energies e = sys.energies();  // forces on every bubble, energies at step 0
      write_frame_of(*writer_, s_.output, 0, 0.0, sys);
      writer_->append_observables(0, 0.0, obs_->row(e));
      writer_->flush();
    }
  }

  // A new output: a checkpoint left by an earlier run of this output
  // (--force) is not this run's, so it is dropped and --resume never mixes
  // the two; then the file with its parameters and observable columns.
  void create_file() {
    std::error_code ec;
    fs::remove(ckpt_, ec);
    fs::remove(ckpt_ + ".tmp", ec);
    const System& sys = pr_.sys;
    writer_ = std::make_unique<H5mdWriter>(part_, true, sys.domain.label(), sys.p, scene_json_);
    H5mdWriter& w = *writer_;
    w.set_parameter("prepare_iterations", double(pr_.prepare.iterations));
    w.set_parameter("prepare_last_displacement", pr_.prepare.last_displacement);
    w.set_parameter("driven_initial", double(sys.driven_initial));
    w.set_parameter("F_p", sys.ff.params().F_p);
    w.set_parameter("steps", double(total_));
    w.set_parameter("integrator", pr_.integrator->name());
    for (std::size_t k = 0; k < pr_.checks.size(); ++k)
      w.set_parameter("stability_" + std::to_string(k), pr_.checks[k].value);
    w.declare_observables(obs_->names, obs_->units, std::size_t(total_ / s_.output.observables_every + 1));
    w.declare_frame_fields(s_.output.frame_contacts, s_.output.frame_stress);
    if (sys.domain.lees_edwards) w.declare_frame_offset();
  }

  // The whole restart state: step, system, analyses (in build order).
  void state(StateIO& a) {
    a.io("step", step0_);
    long planned = total_;
    a.io("total_steps", planned);
    if (a.loading() && planned != total_)
      throw InputError("--resume", std::to_string(total_) + " steps",
                       "the checkpoint was written by a run of " + std::to_string(planned) +
                           " steps (give the same --steps)");
    pr_.sys.state(a);
    for (std::size_t k = 0; k < analyses_.size(); ++k) {
      Prefixed pa(a, "analysis." + std::to_string(k) + "." + analyses_[k]->name() + ".");
      analyses_[k]->state(pa);
    }
  }

  // The loop and the run's observers, in the order they act after a step:
  // the observables, the analyses (the measured window), frames (also at
  // the step the analyses stop the run), checkpoints, the progress line. A
  // failure or an interrupt closes the file with what it holds.
  LoopEnd loop() {
    System& sys = pr_.sys;
    H5mdWriter& w = *writer_;
    const long fe = s_.output.frames_every, oe = s_.output.observables_every, ce = s_.output.checkpoint_every;
    ts_ = Clock::now();
    auto last_report = ts_;
    EveryObserver observables(0, oe, [&](long step, double t, const System&, const Energies* e) {
      w.append_observables(step, t, obs_->row(*e));
    }, true);
    AnalysesObserver measured(analyses_, std::lround(s_.run.transient / dt_) + 1);
    FramesObserver frames(fe, total_, w, s_.output, measured);
    EveryObserver checkpoints(ce, std::max(ce, 1L), [&](long step, double, const System&, const Energies*) {
      if (step < total_) {
        step0_ = step;
        w.snapshot(ckpt_, [this](StateIO& a) { state(a); });
        ckpt_step_ = step;
      }
    });
    EveryObserver progress(0, 256, [&](long step, double, const System&, const Energies*) {
      if (!opt_.progress || seconds_since(last_report) <= 0.5) return;
      last_report = Clock::now();
      const double rate = double(step - start_step_) / seconds_since(ts_);  // this process's steps
      std::fprintf(stderr, "\r  %5.1f%%  step %ld/%ld  %.3g bubble-steps/s  ETA %.0f s   ",
                   100.0 * double(step) / double(total_), step, total_, rate * double(sys.p.n_mobile),
                   double(total_ - step) / rate);
      std::fflush(stderr);
    });
    std::vector<StepObserver*> observers = {&observables, &measured, &frames};
    if (ce > 0) observers.push_back(&checkpoints);
    if (opt_.progress) observers.push_back(&progress);
    LoopSpec ls;
    ls.from = step0_;
    ls.to = total_;
    ls.dt = dt_;
    ls.v_max = s_.stability.v_max;
    ls.group_steps = opt_.group_steps;
    ls.canonical_every = s_.output.frames_exact ? fe : 0;
    ls.kept = "; the run stopped and the file keeps everything written before it";
    try {
      return run_loop(sys, *pr_.integrator, observers, ls, &last_step_);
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
  }

  // Frames every frames_every steps, at the last step, and at the step the
  // analyses stop the run.
  struct FramesObserver final : StepObserver {
    long fe, total;
    H5mdWriter& w;
    const OutputSpec& o;
    const StepObserver& stopper;
    FramesObserver(long f, long t, H5mdWriter& wr, const OutputSpec& out, const StepObserver& st)
        : fe(f), total(t), w(wr), o(out), stopper(st) {}
    long next_event(long step) const override { return fe > 0 ? std::min(next_multiple(step, fe), total) : total; }
    void observe(long step, double t, const System& sys, const Energies*) override {
      if ((fe > 0 && step % fe == 0) || step == total || stopper.stop_requested()) {
        write_frame_of(w, o, step, t, sys);
        w.flush();
      }
    }
  };

  // What the file keeps after an interrupt and what --resume would do.
  std::string after_interrupt() const {
    const long ce = s_.output.checkpoint_every;
    std::string m = "; " + opt_.output + " keeps everything written up to it (status interrupted); ";
    if (ckpt_step_ >= 0)
      return m + "run again with --resume to continue from step " + std::to_string(ckpt_step_) + " (the checkpoint " +
             ckpt_ + ")";
    m += ce > 0 ? "there is no checkpoint yet (the first is due at step " + std::to_string(ce) + ")"
                : std::string("there is no checkpoint (output.checkpoint_every is 0)");
    return m + ", so --resume would start over from step 0, and it replaces " + opt_.output + " only with --force";
  }

  void write_analyses() {
    for (const auto& a : analyses_) a->finish(last_step_, double(last_step_) * dt_, pr_.sys);
    for (const auto& a : analyses_) a->write(*writer_);
  }

  // Ends the run: the status, the file closed and renamed to its name (a
  // reader never sees a half-written file under the output's name), the
  // checkpoint removed unless the run can still be resumed from it.
  void close_out(const std::string& status, const std::string& error) {
    writer_->finish(status, error);
    writer_.reset();
    std::error_code ec;
    fs::rename(part_, opt_.output, ec);
    if (ec) throw RunError("cannot rename " + part_ + " to " + opt_.output + ": " + ec.message());
    if (status != "interrupted") fs::remove(ckpt_, ec);
    fs::remove(ckpt_ + ".tmp", ec);  // a checkpoint a kill interrupted
  }

  const Scene& s_;
  const RunOptions& opt_;
  const std::string part_, ckpt_, scene_json_;
  bool resuming_ = false;
  RunSummary sum_;
  Prepared pr_;
  std::unique_ptr<H5mdWriter> writer_;
  std::unique_ptr<ObservableSet> obs_;
  std::vector<std::unique_ptr<Analysis>> analyses_;
  long total_ = 0;
  double dt_ = 0;
  // The step of the restart state (the checkpoint's when resuming; set to
  // the step of each checkpoint written), the step this process started
  // from, the step of the checkpoint on disk (-1: none; --resume would
  // continue from it) and the last step done.
  long step0_ = 0, start_step_ = 0, ckpt_step_ = -1, last_step_ = 0;
  long builds0_ = 0;
  Clock::time_point ts_;  // the loop's start
};

}  // namespace

RunSummary run_scene(const Scene& s, const RunOptions& opt) { return RunJob(s, opt).run(); }

// The run's cost, as the sweep summary reads it (unjam and ramp write it too).
void write_frame_of(H5mdWriter& w, const OutputSpec& o, long step, double t, const System& sys) {
  w.write_frame(step, t, sys.p);
  if (sys.domain.lees_edwards) w.write_frame_offset(step, t, sys.domain.le_offset);
  if (o.frame_contacts || o.frame_stress) w.write_frame_fields(step, t, sys.p, frame_fields(sys, o.frame_contacts, o.frame_stress));
}

extern const StoredForm kRunInfoForm{"/run_info", nullptr, {{"runtime_s", kWallSecondsAttr}}};

}  // namespace foamjam
