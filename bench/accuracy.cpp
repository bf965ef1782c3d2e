// What accuracy costs in time (issue 5). For one scene (default: the
// reduced channel sweeps/scenes/accuracy_reduced.json; --scene for another,
// e.g. sweeps/scenes/paper.json) and each integrator x dt of a ladder, and
// for the mass, the attraction cutoff and the neighbour skin:
//   - wall time per simulated tau (stepping only, preparation excluded);
//   - trajectory error over a short horizon: RMS position difference (by
//     bubble id, minimum image in x) at t = 0.5, 1, 2 tau against the
//     reference run (crank_nicolson_pc at the smallest dt / 2, same seed and
//     packing), before chaos separates runs;
//   - observables over the scene's window (transient, then measure),
//     sampled every 0.2 tau: mean v_x of the mobile bubbles, the standard
//     deviation of that mean in time (velocity fluctuation), mean elastic
//     energy, contact changes per tau (pairs with overlap > 0 formed or
//     broken between samples), and relative errors against the reference;
//   - optionally F_d^u by bisection (--unjam) for a subset of dt.
// The observed order of convergence is the least-squares slope of
// log(error at t = 1) against log(dt) over the stable dt.
// Writes bench/results/accuracy.csv and accuracy.json (or --out DIR).
//
// Usage: accuracy [--scene FILE] [--out DIR] [--quick] [--unjam]
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"

using namespace foamjam;
using Clock = std::chrono::steady_clock;

namespace {

struct Result {
  std::string study, integrator, variant;
  double dt = 0, mass = 0;
  std::string status = "ok";  // ok, refused (stability pre-check), unstable (stopped), failed
  double wall_per_tau = 0;
  double traj[3] = {NAN, NAN, NAN};  // RMS position error at t = 0.5, 1, 2
  double mean_vx = NAN, vx_std = NAN, elastic = NAN, contact_rate = NAN, F_u = NAN;
  long steps = 0;
};

const double kTimes[3] = {0.5, 1.0, 2.0};
const double kSample = 0.2;

// Positions by id at the trajectory times, and the observables.
struct Run {
  Result r;
  std::vector<std::vector<double>> pos;  // [time][2 id]
};

std::uint64_t key(std::uint32_t a, std::uint32_t b) { return a < b ? (std::uint64_t(a) << 32) | b : (std::uint64_t(b) << 32) | a; }

Run simulate(const Scene& s, const std::string& study, const std::string& variant, bool observables) {
  Run out;
  Result& r = out.r;
  r.study = study; r.integrator = s.dynamics.integrator.str(); r.variant = variant;
  r.dt = s.dynamics.dt; r.mass = s.dynamics.mass;
  Prepared pr;
  try {
    pr = prepare_scene(s);
  } catch (const InputError&) {
    r.status = "refused";
    return out;
  }
  System& sys = pr.sys;
  const double dt = s.dynamics.dt;
  const long total = observables ? std::lround((s.run.transient + s.run.measure) / dt) : std::lround(kTimes[2] / dt);
  const long first = std::lround(s.run.transient / dt);
  const long every = std::max(1L, std::lround(kSample / dt));
  std::set<std::uint64_t> contacts, now;
  double sum_vx = 0, sum_vx2 = 0, sum_el = 0;
  long samples = 0, changes = 0;
  bool have_contacts = false;
  int next_t = 0;
  double seconds = 0;
  auto t0 = Clock::now();
  for (long k = 1; k <= total; ++k) {
    const bool sample = observables && k > first && k % every == 0;
    StepResult st = pr.integrator->step(sys, sample);
    if (st.bad) { r.status = "unstable"; r.steps = k; return out; }
    if (next_t < 3 && k == std::lround(kTimes[next_t] / dt)) {
      seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      std::vector<double> v(2 * sys.p.size());
      for (std::size_t q = 0; q < sys.p.size(); ++q) { v[2 * sys.p.id[q]] = sys.p.x[q]; v[2 * sys.p.id[q] + 1] = sys.p.y[q]; }
      out.pos.push_back(std::move(v));
      ++next_t;
      t0 = Clock::now();
    }
    if (sample) {
      seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      double m = 0;
      for (std::size_t q = 0; q < sys.p.n_mobile; ++q) m += sys.p.vx[q];
      m /= double(sys.p.n_mobile);
      sum_vx += m; sum_vx2 += m * m; sum_el += st.pair.elastic;
      now.clear();
      sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
        if (delta > 0) now.insert(key(sys.p.id[i], sys.p.id[j]));
      });
      if (have_contacts) {
        for (auto c : now) changes += !contacts.count(c);
        for (auto c : contacts) changes += !now.count(c);
      }
      contacts.swap(now);
      have_contacts = true;
      ++samples;
      t0 = Clock::now();
    }
  }
  seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  r.steps = total;
  r.wall_per_tau = seconds / (double(total) * dt);
  if (observables && samples > 1) {
    r.mean_vx = sum_vx / double(samples);
    r.vx_std = std::sqrt(std::max(0.0, sum_vx2 / double(samples) - r.mean_vx * r.mean_vx));
    r.elastic = sum_el / double(samples);
    r.contact_rate = double(changes) / (double(samples - 1) * kSample);
  }
  return out;
}

double rms_diff(const std::vector<double>& a, const std::vector<double>& b, double Lx) {
  double s = 0;
  for (std::size_t k = 0; k < a.size(); k += 2) {
    double dx = a[k] - b[k];
    dx -= Lx * std::nearbyint(dx / Lx);
    const double dy = a[k + 1] - b[k + 1];
    s += dx * dx + dy * dy;
  }
  return std::sqrt(s / double(a.size() / 2));
}

double rel(double a, double ref) { return std::isfinite(a) && std::isfinite(ref) && ref != 0 ? std::abs(a - ref) / std::abs(ref) : NAN; }

// Least-squares slope of log e against log dt over finite, positive errors.
double order(const std::vector<std::pair<double, double>>& pts) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (auto [dt, e] : pts) {
    if (!(e > 0) || !std::isfinite(e)) continue;
    const double x = std::log(dt), y = std::log(e);
    n += 1; sx += x; sy += y; sxx += x * x; sxy += x * y;
  }
  if (n < 2) return NAN;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

void print_row(std::FILE* f, const Result& r, const Run& ref, bool csv) {
  const double ev = rel(r.mean_vx, ref.r.mean_vx), es = rel(r.vx_std, ref.r.vx_std), ee = rel(r.elastic, ref.r.elastic),
               ec = rel(r.contact_rate, ref.r.contact_rate), eu = rel(r.F_u, ref.r.F_u);
  if (csv) {
    std::fprintf(f, "%s,%s,%s,%.6g,%.6g,%s,%ld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
                 r.study.c_str(), r.integrator.c_str(), r.variant.c_str(), r.dt, r.mass, r.status.c_str(), r.steps,
                 r.wall_per_tau, r.traj[0], r.traj[1], r.traj[2], r.mean_vx, r.vx_std, r.elastic, r.contact_rate, r.F_u,
                 ev, es, ee, ec, eu);
  } else {
    std::fprintf(f, "%-10s %-18s %-10s %8.5g %6.3g %-8s %9.3g %9.2e %9.2e %9.2e %8.2e %8.2e %8.2e %8.2e %8.2e\n",
                 r.study.c_str(), r.integrator.c_str(), r.variant.c_str(), r.dt, r.mass, r.status.c_str(),
                 r.wall_per_tau, r.traj[0], r.traj[1], r.traj[2], ev, es, ee, ec, eu);
    std::fflush(f);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = "sweeps/scenes/accuracy_reduced.json", out = "bench/results";
  bool quick = false, unjam = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene_path = argv[++i];
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--unjam")) unjam = true;
    else { std::fprintf(stderr, "usage: accuracy [--scene FILE] [--out DIR] [--quick] [--unjam]\n"); return 2; }
  }
  Scene base;
  try {
    base = load_scene_file(scene_path);
  } catch (const InputError& e) {
    std::fprintf(stderr, "accuracy: %s\n", e.what());
    return 2;
  }
  const std::string csv_path = out + "/accuracy.csv", json_path = out + "/accuracy.json";
  std::FILE* csv = std::fopen((csv_path + ".tmp").c_str(), "w");
  if (!csv) { std::fprintf(stderr, "accuracy: cannot write %s (does the directory exist?)\n", csv_path.c_str()); return 2; }
  std::fprintf(csv, "study,integrator,variant,dt,mass,status,steps,wall_s_per_tau,traj_rms_t0.5,traj_rms_t1,traj_rms_t2,"
                    "mean_vx,vx_std,elastic,contact_rate,F_u,err_mean_vx,err_vx_std,err_elastic,err_contact_rate,err_F_u\n");
  omp_set_num_threads(1);  // one realisation per core is how sweeps run; timings per core
  std::vector<double> ladder = {0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125};
  if (quick) ladder = {0.02, 0.01, 0.005};
  const double dt_ref = ladder.back() / 2;
  const double Lx = base.Lx();
  const double F_start = base.drive.F_d;
  auto with = [&](const std::string& integ, double dt, double m) {
    Scene s = base;
    s.dynamics.integrator = integ; s.dynamics.dt = dt; s.dynamics.mass = m;
    return s;
  };
  auto unjam_force = [&](Scene s) {
    s.drive.F_d = F_start;
    return find_unjamming_force(s, 0.02).F_u;
  };
  std::printf("scene %s: N = %ld, transient %g, measure %g tau, mass %g; reference crank_nicolson_pc dt = %g\n",
              scene_path.c_str(), base.geometry.N, base.run.transient, base.run.measure, base.dynamics.mass, dt_ref);
  std::printf("%-10s %-18s %-10s %8s %6s %-8s %9s %9s %9s %9s %8s %8s %8s %8s %8s\n", "study", "integrator", "variant", "dt",
              "mass", "status", "s/tau", "rms t0.5", "rms t1", "rms t2", "e<vx>", "e(std)", "e(E_el)", "e(chg)", "e(F_u)");
  // The reference.
  Run ref = simulate(with("crank_nicolson_pc", dt_ref, base.dynamics.mass), "reference", "", true);
  if (ref.r.status != "ok") { std::fprintf(stderr, "accuracy: the reference run is %s\n", ref.r.status.c_str()); return 3; }
  if (unjam) ref.r.F_u = unjam_force(with("crank_nicolson_pc", dt_ref, base.dynamics.mass));
  ref.r.traj[0] = ref.r.traj[1] = ref.r.traj[2] = 0;
  print_row(stdout, ref.r, ref, false);
  print_row(csv, ref.r, ref, true);
  std::map<std::string, std::vector<std::pair<double, double>>> errs;  // integrator -> (dt, rms at t = 1)
  auto fill_traj = [&](Run& run, const Run& against) {
    for (std::size_t t = 0; t < run.pos.size() && t < against.pos.size(); ++t) run.r.traj[t] = rms_diff(run.pos[t], against.pos[t], Lx);
  };
  // (1) integrator x dt at the scene's mass, for the scene's attraction
  // cutoff (the paper's hard one) and again for the smooth cutoff against
  // its own reference: a force that jumps at the cutoff limits the order of
  // any scheme, the smooth one shows the schemes' own orders.
  for (const char* cut : {"scene", "smooth"}) {
    const bool smooth = std::string(cut) == "smooth";
    auto cut_scene = [&](Scene sc) {
      if (smooth) sc.forces.attraction.cutoff.set("smooth");
      return sc;
    };
    Run sref;
    if (smooth) {
      sref = simulate(cut_scene(with("crank_nicolson_pc", dt_ref, base.dynamics.mass)), "reference", "smooth", true);
      sref.r.traj[0] = sref.r.traj[1] = sref.r.traj[2] = 0;
      print_row(stdout, sref.r, sref, false);
      print_row(csv, sref.r, sref, true);
    }
    const Run& against = smooth ? sref : ref;
    for (const char* integ : {"crank_nicolson_pc", "euler", "implicit_euler"}) {
      for (double dt : ladder) {
        Run run = simulate(cut_scene(with(integ, dt, base.dynamics.mass)), "dt", smooth ? "smooth" : "", true);
        fill_traj(run, against);
        if (unjam && !smooth && run.r.status == "ok" && dt >= 0.0025) run.r.F_u = unjam_force(with(integ, dt, base.dynamics.mass));
        if (run.r.status == "ok") errs[std::string(integ) + (smooth ? " (smooth cutoff)" : "")].push_back({dt, run.r.traj[1]});
        print_row(stdout, run.r, against, false);
        print_row(csv, run.r, against, true);
      }
    }
  }
  // (2) the mass, with the implicit scheme (stable at any m/dt) at dt =
  // 0.0025; each mass against its own reference (same scheme, dt / 4) for
  // the trajectories, and against the scene-mass reference for observables.
  std::vector<double> masses = {0.4, 0.2, 0.1, 0.05, 0.02, 0.01, 0.0};
  if (quick) masses = {0.1, 0.02, 0.0};
  for (double m : masses) {
    Run fine = simulate(with("implicit_euler", 0.0025 / 4, m), "mass_ref", "", false);
    Run run = simulate(with("implicit_euler", 0.0025, m), "mass", "", true);
    if (fine.r.status == "ok") fill_traj(run, fine);
    print_row(stdout, run.r, ref, false);
    print_row(csv, run.r, ref, true);
  }
  // Yardstick: the same observables for two other seeds (other packings)
  // at dt = 0.01. Their difference from the reference is the
  // realisation-to-realisation spread: an observable "error" below it is
  // not resolved by one run of this window.
  for (long ds : {1L, 2L}) {
    Scene c = with("crank_nicolson_pc", 0.01, base.dynamics.mass);
    c.seed = base.seed + std::uint64_t(ds);
    char v[32];
    std::snprintf(v, sizeof v, "seed+%ld", ds);
    Run run = simulate(c, "seed", v, true);
    print_row(stdout, run.r, ref, false);
    print_row(csv, run.r, ref, true);
  }
  // (3) hard vs smooth cutoff (the smooth one is a different model: its
  // "error" is the change of the observables), and (4) the skin (speed
  // only; trajectories differ by summation order, which chaos amplifies).
  {
    Scene s = with("crank_nicolson_pc", 0.01, base.dynamics.mass);
    for (const char* cut : {"hard", "smooth"}) {
      Scene c = s;
      c.forces.attraction.cutoff.set(cut);
      Run run = simulate(c, "cutoff", cut, true);
      fill_traj(run, ref);
      print_row(stdout, run.r, ref, false);
      print_row(csv, run.r, ref, true);
    }
    for (double skin : {0.1, 0.3, 0.5, 0.8, 1.2}) {
      Scene c = s;
      c.neighbours.skin = skin;
      char v[32];
      std::snprintf(v, sizeof v, "skin=%g", skin);
      Run run = simulate(c, "skin", v, false);
      fill_traj(run, ref);
      print_row(stdout, run.r, ref, false);
      print_row(csv, run.r, ref, true);
    }
  }
  std::fclose(csv);
  std::FILE* js = std::fopen((json_path + ".tmp").c_str(), "w");
  std::fprintf(js, "{\n  \"scene\": \"%s\",\n  \"reference_dt\": %g,\n  \"observed_order_traj_t1\": {", scene_path.c_str(), dt_ref);
  bool first = true;
  std::printf("\nobserved order (slope of log RMS error at t = 1 vs log dt):");
  for (auto& [integ, pts] : errs) {
    const double o = order(pts);
    std::printf("  %s %.2f", integ.c_str(), o);
    std::fprintf(js, "%s\"%s\": %.4g", first ? "" : ", ", integ.c_str(), o);
    first = false;
  }
  std::printf("\n");
  std::fprintf(js, "},\n  \"csv\": \"accuracy.csv\"\n}\n");
  std::fclose(js);
  std::rename((csv_path + ".tmp").c_str(), csv_path.c_str());
  std::rename((json_path + ".tmp").c_str(), json_path.c_str());
  std::printf("wrote %s and %s\n", csv_path.c_str(), json_path.c_str());
  return 0;
}
