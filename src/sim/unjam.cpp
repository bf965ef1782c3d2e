#include "foamjam/sim/unjam.hpp"

#include <cmath>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/sim/run.hpp"

namespace foamjam {

UnjamResult bisect_threshold(const std::function<Probe(double)>& probe, double F_start, double rel_tol,
                             double F_max, int max_probes) {
  UnjamResult r;
  auto run = [&](double F) {
    r.probes.push_back(probe(F));
    return r.probes.back().flowed;
  };
  double lo = 0, hi = -1;
  double F = F_start > 0 ? F_start : 0.1;
  if (run(F)) {
    hi = F;
    // Halve until a drive jams (F_d = 0 always does).
    while (int(r.probes.size()) < max_probes) {
      F = 0.5 * hi;
      if (F < rel_tol * 1e-3) { lo = 0; break; }
      if (run(F)) hi = F;
      else { lo = F; break; }
    }
  } else {
    lo = F;
    while (int(r.probes.size()) < max_probes && 2 * lo <= F_max) {
      F = 2 * lo;
      if (run(F)) { hi = F; break; }
      lo = F;
    }
  }
  if (hi < 0) { r.lo = lo; r.hi = -1; r.F_u = -1; return r; }
  while (hi - lo > rel_tol * hi && int(r.probes.size()) < max_probes) {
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

// One probe: a copy of the prepared packing driven at F_d.
Probe probe_at(const Scene& s, const Prepared& base, double F_d) {
  Probe pr;
  pr.F_d = F_d;
  System sys = base.sys;
  auto integ = make_integrator(s);
  const double total = F_d * s.repulsion.F0 * s.Ly();
  sys.drive_total = total;
  sys.ff.params().F_p = total / double(sys.driven_initial);
  sys.compute_forces(false);
  AnalysisSpec spec;
  spec.jam = s.analysis.jam ? *s.analysis.jam : JamSpec{};
  spec.jam->stop = true;
  const double dt = s.dynamics.dt;
  auto an = build_analyses(spec, AnalysisContext{sys.box.Lx, sys.box.Ly, sys.ff.params().H, dt,
                                                 s.output.observables_every, s.run.transient});
  const long total_steps = s.total_steps();
  const long first = std::lround(s.run.transient / dt) + 1;
  long step = 1;
  for (; step <= total_steps; ++step) {
    if (integ->step(sys, false).bad) {
      std::string what;
      const long id = sys.find_bad_bubble(s.stability.v_max, what);
      throw RunError("unjamming probe at F_d = " + std::to_string(F_d) + ", step " + std::to_string(step) +
                     ": bubble " + std::to_string(id) + " " + what);
    }
    if (step >= first) {
      an[0]->sample(step, double(step) * dt, sys, nullptr);
      if (an[0]->stop_requested()) break;
    }
  }
  const JamVerdict v = jam_verdict(an);
  pr.flowed = !v.jammed;
  pr.mean_vx = v.last_mean_vx;
  pr.t_jam = v.t_jam;
  pr.steps = std::min(step, total_steps);
  return pr;
}

}  // namespace

UnjamResult find_unjamming_force(const Scene& s, double rel_tol) {
  if (!s.drive.on) throw InputError("forces.drive", "absent", "the unjamming force needs a drive");
  const Prepared base = prepare_scene(s);
  return bisect_threshold([&](double F) { return probe_at(s, base, F); }, s.drive.F_d, rel_tol);
}

UnjamResult run_unjam(const Scene& s, double rel_tol, const std::string& output, bool overwrite) {
  if (!s.drive.on) throw InputError("forces.drive", "absent", "the unjamming force needs a drive");
  if (!(rel_tol > 0 && rel_tol < 1)) throw InputError("--rel-tol", std::to_string(rel_tol), "expected 0 < rel-tol < 1");
  const Prepared base = prepare_scene(s);
  H5mdWriter w(output, overwrite, base.sys.box.Lx, base.sys.box.Ly, base.sys.p, scene_to_json(s));
  w.write_frame(0, 0.0, base.sys.p);
  w.set_parameter("prepare_iterations", double(base.prepare.iterations));
  w.set_parameter("driven_initial", double(base.sys.driven_initial));
  w.flush();
  UnjamResult r;
  try {
    r = bisect_threshold([&](double F) { return probe_at(s, base, F); }, s.drive.F_d, rel_tol);
  } catch (const RunError& e) {
    w.finish("failed", e.what());
    throw;
  }
  std::vector<double> F, flowed, vx, tj, steps;
  for (const auto& p : r.probes) {
    F.push_back(p.F_d); flowed.push_back(p.flowed ? 1 : 0); vx.push_back(p.mean_vx); tj.push_back(p.t_jam);
    steps.push_back(double(p.steps));
  }
  const std::size_t n = F.size();
  w.write_analysis("unjamming", "F_d", F, {n}, "1 (dimensionless drive)");
  w.write_analysis("unjamming", "flowed", flowed, {n}, "1 = flowed to the end, 0 = jammed");
  w.write_analysis("unjamming", "mean_vx", vx, {n}, "<R>/tau (last jam window)");
  w.write_analysis("unjamming", "t_jam", tj, {n}, "tau (-1: flowed)");
  w.write_analysis("unjamming", "steps", steps, {n}, "steps run");
  w.set_analysis_attr("unjamming", "F_u", r.F_u);
  w.set_analysis_attr("unjamming", "bracket_lo", r.lo);
  w.set_analysis_attr("unjamming", "bracket_hi", r.hi);
  w.set_analysis_attr("unjamming", "bracketed", r.bracketed ? 1.0 : 0.0);
  std::ostringstream p;
  p << "{\"rel_tol\": " << rel_tol << ", \"F_start\": " << s.drive.F_d << ", \"estimate\": \"(lo + hi)/2\"}";
  w.set_analysis_attr("unjamming", "parameters", p.str());
  w.finish("complete");
  return r;
}

}  // namespace foamjam
