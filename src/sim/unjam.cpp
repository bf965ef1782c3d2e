#include "foamjam/sim/unjam.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/sim/time_loop.hpp"
#include "foamjam/sim/run.hpp"

namespace foamjam {

UnjamResult bisect_threshold(const std::function<Probe(double)>& probe, double F_start, const UnjamOptions& o) {
  UnjamResult r;
  const double rel_tol = o.rel_tol;
  auto room = [&] { return int(r.probes.size()) < o.max_probes; };
  auto run = [&](double F) {
    r.probes.push_back(probe(F));
    return r.probes.back().flowed;
  };
  double lo = 0, hi = -1;
  double F = F_start > 0 ? F_start : 0.1;
  if (run(F)) {
    hi = F;
    // Halve until a drive jams (F_d = 0 always does).
    while (room()) {
      F = 0.5 * hi;
      if (F < rel_tol * 1e-3) { lo = 0; break; }
      if (run(F)) hi = F;
      else { lo = F; break; }
    }
  } else {
    lo = F;
    std::ostringstream why;
    while (true) {
      if (!room()) { why << "the probe budget (" << o.max_probes << ") ran out"; break; }
      if (2 * lo > o.F_max) { why << "the next probe, F_d = " << 2 * lo << ", is above the cap F_max = " << o.F_max; break; }
      const double prev = r.probes.back().realised;
      F = 2 * lo;
      if (run(F)) { hi = F; break; }
      const Probe& p = r.probes.back();
      if (p.refused) { why << p.refusal; break; }
      lo = F;
      if (std::isfinite(p.realised) && std::isfinite(prev) && p.realised <= (1 + o.min_growth) * prev) {
        r.saturated = true;
        why << "doubling F_d from " << F / 2 << " to " << F << " took the applied drive from " << prev << " to "
            << p.realised << " (less than " << 100 * o.min_growth << " % more)";
        break;
      }
    }
    if (hi < 0) r.stopped = why.str();
  }
  for (const auto& p : r.probes) {
    r.F_top = std::max(r.F_top, p.F_d);
    if (!p.refused && std::isfinite(p.realised))
      r.realised_max = std::isfinite(r.realised_max) ? std::max(r.realised_max, p.realised) : p.realised;
  }
  if (hi < 0) { r.lo = lo; r.hi = -1; r.F_u = -1; return r; }
  while (hi - lo > rel_tol * hi && room()) {
    const double mid = 0.5 * (lo + hi);
    if (run(mid)) hi = mid;
    else lo = mid;
  }
  r.lo = lo;
  r.hi = hi;
  r.bracketed = hi - lo <= rel_tol * hi;
  r.F_u = 0.5 * (lo + hi);
  return r;
}

namespace {

// The loop of a probe or ramp stage: its steps, the scene's guards, its
// name in messages (the output is written by the caller).
LoopSpec loop_spec(const Scene& s, long to, const std::string& context, long from = 0) {
  LoopSpec ls;
  ls.from = from;
  ls.to = to;
  ls.dt = s.dynamics.dt;
  ls.v_max = s.stability.v_max;
  ls.context = context;
  return ls;
}

// One probe: a copy of the prepared packing driven at F_d, with the jam
// detector under the given criterion; the realised drive is averaged over
// the measured window at the detector's cadence. A drive the pre-check
// refuses is not run.
Probe probe_at(const Scene& s, const Prepared& base, double F_d, const Choice& criterion) {
  Probe pr;
  pr.F_d = F_d;
  const StabilityCheck c = drive_check(base.sys, s, F_d);
  if (!c.ok()) {
    std::ostringstream m;
    m << "the drive pre-check refuses F_d = " << F_d << ": " << c.name << " = " << c.value << ", above " << c.limit;
    pr.refused = true;
    pr.refusal = m.str();
    return pr;
  }
  System sys = base.sys;
  auto integ = make_integrator(s);
  set_drive(sys, F_d);
  sys.compute_forces(false);
  AnalysisSpec spec;
  spec.jam = s.analysis.jam ? *s.analysis.jam : JamSpec{};
  spec.jam->criterion = criterion;
  spec.jam->stop = true;
  const double dt = s.dynamics.dt;
  auto an = build_analyses(spec, AnalysisContext{sys.domain.Lx, sys.domain.Ly, sys.ff.params().H, dt,
                                                 s.output.observables_every, s.run.transient, 0.0,
                                                 sys.domain.outlet.every});
  const long total_steps = s.total_steps();
  const long first = std::lround(s.run.transient / dt) + 1;
  double applied = 0;
  long samples = 0;
  EveryObserver drive(next_multiple(first, spec.jam->every), spec.jam->every,
                      [&](long, double, const System& sy, const Energies*) {
                        applied += sy.drive_sample().force;
                        ++samples;
                      });
  AnalysesObserver jam(an, first);
  const LoopEnd end = run_loop(sys, *integ, {&drive, &jam}, loop_spec(s, total_steps, "unjamming probe at F_d = " + fmt_num(F_d, 6) + ": "));
  const long step = end.step;
  const JamVerdict v = jam_verdict(an);
  pr.flowed = !v.jammed;
  pr.mean_vx = v.last_mean_vx;
  pr.flux = v.last_mean_flux;
  pr.t_jam = v.t_jam;
  pr.t_first_stuck = v.t_first_stuck;
  pr.slips = v.slips;
  pr.max_mean_vx = v.max_mean_vx;
  if (samples > 0) pr.realised = applied / double(samples) / sys.drive_unit();
  pr.steps = step;
  return pr;
}

}  // namespace

UnjamResult find_unjamming_force(const Scene& s, const UnjamOptions& o) {
  if (!s.drive.on) throw InputError("forces.drive", "absent", "the unjamming force needs a drive");
  const Prepared base = prepare_scene(s);
  return bisect_threshold([&](double F) { return probe_at(s, base, F, o.criterion); }, s.drive.F_d, o);
}

namespace {

// The probes' table under /analysis/unjamming (refused probes left out).
void write_probes(H5mdWriter& w, const std::vector<Probe>& probes) {
  std::vector<double> F, flowed, vx, fx, tj, steps, first, slips, vmax, real;
  for (const auto& p : probes) {
    if (p.refused) continue;
    F.push_back(p.F_d); flowed.push_back(p.flowed ? 1 : 0); vx.push_back(p.mean_vx); fx.push_back(p.flux); tj.push_back(p.t_jam);
    steps.push_back(double(p.steps));
    first.push_back(p.t_first_stuck); slips.push_back(double(p.slips)); vmax.push_back(p.max_mean_vx);
    real.push_back(p.realised);
  }
  const std::size_t n = F.size();
  w.write_analysis("unjamming", "F_d", F, {n}, "1 (dimensionless drive)");
  w.write_analysis("unjamming", "flowed", flowed, {n}, "1 = flowed to the end, 0 = jammed");
  w.write_analysis("unjamming", "mean_vx", vx, {n}, "<R>/tau (last jam window)");
  w.write_analysis("unjamming", "flux", fx, {n}, "<R>^2/tau (area flux, last jam window)");
  w.write_analysis("unjamming", "t_jam", tj, {n}, "tau (-1: flowed)");
  w.write_analysis("unjamming", "steps", steps, {n}, "steps run");
  w.write_analysis("unjamming", "t_first_stuck", first, {n}, "tau (first stuck jam window; -1: none)");
  w.write_analysis("unjamming", "slips", slips, {n}, "stuck stretches that flowed again");
  w.write_analysis("unjamming", "max_window_mean_vx", vmax, {n}, "<R>/tau (largest jam-window mean after the first stuck one)");
  w.write_analysis("unjamming", "F_d_realised", real, {n}, "1 (mean applied drive over the measured window, as F_d)");
}

}  // namespace

UnjamResult run_unjam(const Scene& s, const UnjamOptions& o, const std::string& output, bool overwrite) {
  if (!s.drive.on) throw InputError("forces.drive", "absent", "the unjamming force needs a drive");
  check_fields("unjam", o);
  const auto t0 = std::chrono::steady_clock::now();
  const Prepared base = prepare_for_output(s, output);
  H5mdWriter w(output, overwrite, base.sys.domain.label(), base.sys.p, scene_to_json(s));
  w.declare_frame_fields(s.output.frame_contacts, s.output.frame_stress);
  write_frame_of(w, s.output, 0, 0.0, base.sys);
  w.set_parameter("prepare_iterations", double(base.prepare.iterations));
  w.set_parameter("driven_initial", double(base.sys.driven_initial));
  w.flush();
  UnjamResult r;
  std::vector<Probe> finished;  // the probes so far: what an interrupted file keeps
  try {
    r = bisect_threshold([&](double F) {
      finished.push_back(probe_at(s, base, F, o.criterion));
      return finished.back();
    }, s.drive.F_d, o);
  } catch (const Interrupted& e) {
    write_probes(w, finished);
    const std::size_t n = finished.size();
    const std::string m = std::string(e.what()) + "; " + output + " keeps the " + std::to_string(n) +
                          (n == 1 ? " probe" : " probes") +
                          " finished before it (status interrupted); an unjamming search does not resume: run it "
                          "again with --force to start over";
    w.set_run_info(kWallSecondsAttr, seconds_since(t0));
    w.finish("interrupted", m);
    throw Interrupted(m);
  } catch (const RunError& e) {
    w.finish("failed", e.what());
    throw;
  }
  write_probes(w, r.probes);
  w.set_analysis_attr("unjamming", "F_u", r.F_u);
  w.set_analysis_attr("unjamming", "bracket_lo", r.lo);
  w.set_analysis_attr("unjamming", "bracket_hi", r.hi);
  w.set_analysis_attr("unjamming", "bracketed", r.bracketed ? 1.0 : 0.0);
  w.set_analysis_attr("unjamming", "saturated", r.saturated ? 1.0 : 0.0);
  w.set_analysis_attr("unjamming", "realised_max", r.realised_max);
  w.set_analysis_attr("unjamming", "F_top", r.F_top);
  if (!r.stopped.empty()) w.set_analysis_attr("unjamming", "stopped", r.stopped);
  std::ostringstream p;
  p << "{\"rel_tol\": " << o.rel_tol << ", \"criterion\": \"" << o.criterion.name() << "\", \"max_drive\": " << o.F_max
    << ", \"min_growth\": " << o.min_growth << ", \"F_start\": " << s.drive.F_d << ", \"estimate\": \"(lo + hi)/2\"}";
  w.set_analysis_attr("unjamming", "parameters", p.str());
  w.set_run_info(kWallSecondsAttr, seconds_since(t0));
  w.finish("complete");
  return r;
}

namespace {

// One stage of a ramp at drive F: stage_steps steps from `step` (advanced),
// judged by the jam detector's window (JamWindow) over the stage's last
// min(window, duration): it flowed when that window is not stuck.
RampStage run_stage(Prepared& pr, const Scene& s, const JamSpec& js, double F, double duration, long& step) {
  System& sys = pr.sys;
  JamWindow win(std::min(js.window, duration), js.threshold, s.dynamics.dt, js.every);
  EveryObserver sampler(step + js.every, js.every, [&](long, double, const System& sy, const Energies*) {
    win.sample(sy, sy.domain.Lx);
  });
  const long stage_steps = std::max(1L, std::lround(duration / s.dynamics.dt));
  step = run_loop(sys, *pr.integrator, {&sampler},
                  loop_spec(s, step + stage_steps, "ramp stage F_d = " + fmt_num(F, 6) + ": ", step)).step;
  return RampStage{F, win.mean_vx(), !win.stuck()};
}

// The stages' table under /analysis/ramp, and the jam phase's verdict once
// it is known.
void write_ramp_table(H5mdWriter& w, const RampResult& r, bool jam_phase_done, double F_start, const RampOptions& o) {
  std::vector<double> F, vx, fl;
  for (const auto& st : r.stages) { F.push_back(st.F_d); vx.push_back(st.mean_vx); fl.push_back(st.flowed ? 1 : 0); }
  w.write_analysis("ramp", "F_d", F, {F.size()}, "1 (dimensionless drive)");
  w.write_analysis("ramp", "mean_vx", vx, {vx.size()}, "<R>/tau (last jam window of the stage)");
  w.write_analysis("ramp", "flowed", fl, {fl.size()}, "1 = flowed");
  if (jam_phase_done) {
    w.set_analysis_attr("ramp", "jammed_first", r.jammed_first ? 1.0 : 0.0);
    w.set_analysis_attr("ramp", "t_jam", r.t_jam);
  }
  std::ostringstream p;
  p << "{\"F_start\": " << F_start << ", \"step\": " << o.step << ", \"duration\": " << o.duration
    << ", \"max_drive\": " << o.max_drive << "}";
  w.set_analysis_attr("ramp", "parameters", p.str());
}

}  // namespace

RampResult run_ramp(const Scene& s, const RampOptions& o, const std::string& output, bool overwrite) {
  if (!s.drive.on) throw InputError("forces.drive", "absent", "the ramp needs a drive");
  check_fields("ramp", o);
  const double dF = o.step, duration = o.duration, F_max = o.max_drive;
  if (!(F_max > s.drive.F_d))
    throw InputError("ramp.max_drive", fmt_num(F_max), "expected more than the scene's F_d = " + fmt_num(s.drive.F_d));
  const JamSpec js = s.analysis.jam ? *s.analysis.jam : JamSpec{};
  const auto t0 = std::chrono::steady_clock::now();
  Prepared pr = prepare_for_output(s, output);
  System& sys = pr.sys;
  H5mdWriter w(output, overwrite, sys.domain.label(), sys.p, scene_to_json(s));
  w.declare_frame_fields(s.output.frame_contacts, s.output.frame_stress);
  write_frame_of(w, s.output, 0, 0.0, sys);
  w.flush();
  const double dt = s.dynamics.dt;
  auto set_stage_drive = [&](double F) {
    set_drive(sys, F);
    sys.compute_forces(false);
  };
  RampResult r;
  // 1. Jam at the scene's drive.
  set_stage_drive(s.drive.F_d);
  AnalysisSpec spec;
  spec.jam = js;
  spec.jam->stop = true;
  auto an = build_analyses(spec, AnalysisContext{sys.domain.Lx, sys.domain.Ly, sys.ff.params().H, dt,
                                                 s.output.observables_every, s.run.transient, 0.0,
                                                 sys.domain.outlet.every});
  const long first = std::lround(s.run.transient / dt) + 1;
  long step = 0;
  bool jam_phase_done = false;
  // The stages' table, and the jam phase's verdict once it is known.
  auto write_ramp = [&] {
    write_ramp_table(w, r, jam_phase_done, s.drive.F_d, o);
    w.set_run_info(kWallSecondsAttr, seconds_since(t0));
  };
  try {
    AnalysesObserver jam(an, first);
    step = run_loop(sys, *pr.integrator, {&jam}, loop_spec(s, s.total_steps(), "ramp: ")).step;
    const JamVerdict v0 = jam_verdict(an);
    r.jammed_first = v0.jammed;
    r.t_jam = v0.t_jam;
    jam_phase_done = true;
    // 2. Raise the drive stage by stage, from the jammed state.
    for (double F = s.drive.F_d + dF; r.jammed_first && F <= F_max + 1e-12; F += dF) {
      set_stage_drive(F);
      const RampStage st = run_stage(pr, s, js, F, duration, step);
      r.stages.push_back(st);
      if (st.flowed) { r.F_ramp = F; break; }
    }
  } catch (const Interrupted& e) {
    write_ramp();
    const std::string m = std::string(e.what()) + "; " + output + " keeps " +
                          (jam_phase_done ? "the jam phase and the " + std::to_string(r.stages.size()) +
                                                (r.stages.size() == 1 ? " stage" : " stages") + " finished before it"
                                          : std::string("the prepared packing (the jam phase had not ended)")) +
                          " (status interrupted); a ramp does not resume: run it again with --force to start over";
    w.finish("interrupted", m);
    throw Interrupted(m);
  } catch (const RunError& e) {
    w.finish("failed", e.what());
    throw;
  }
  write_frame_of(w, s.output, step, double(step) * dt, sys);
  write_ramp();
  w.set_analysis_attr("ramp", "F_ramp", r.F_ramp);
  w.finish("complete");
  return r;
}

extern const StoredForm kRampForm{"/analysis/ramp", [](const StoredGroup& g, const Scene&) {
  const auto F = g.doubles("F_d");
  const auto fl = g.doubles("flowed");
  std::printf("    jammed first: %s (t = %s)\n", g.attr("jammed_first") == "1" ? "yes" : "no", g.attr("t_jam").c_str());
  for (std::size_t k = 0; k < F.size(); ++k) std::printf("    stage F_d = %-10.6g %s\n", F[k], fl[k] ? "flows" : "jammed");
  std::printf("    ramped unjamming force %s\n", g.attr("F_ramp").c_str());
}, {{"F_u", "F_ramp"}}};

extern const StoredForm kUnjammingForm{"/analysis/unjamming", [](const StoredGroup& g, const Scene&) {
  const auto F = g.doubles("F_d");
  const auto fl = g.doubles("flowed");
  for (std::size_t k = 0; k < F.size(); ++k) std::printf("    probe F_d = %-10.6g %s\n", F[k], fl[k] ? "flows" : "jams");
  std::printf("    F_d^u = %s, bracket [%s, %s]\n", g.attr("F_u").c_str(), g.attr("bracket_lo").c_str(),
              g.attr("bracket_hi").c_str());
}, {{"F_u", "F_u"}}};

}  // namespace foamjam
