// Analyses: spectra of known signals (peak positions, Parseval), the FFT
// autocorrelation against the direct sum and against an AR(1) process of
// known decay time, and the channel measurements on prescribed velocity
// fields.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/fits.hpp"
#include "foamjam/analysis/signal.hpp"
#include "foamjam/core/rng.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "helpers.hpp"

using namespace foamjam;

TEST_CASE("spectrum: two sinusoids land in their bins with their mean squares (Parseval)") {
  // T = n dt = 200, df = 0.005: f1 = 0.5 and f2 = 2 are exact bins 100 and 400.
  const double dt = 0.05, A1 = 2.0, f1 = 0.5, A2 = 0.5, f2 = 2.0;
  const std::size_t n = 4000;
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = double(k) * dt;
    x[k] = 7.0 + A1 * std::sin(2 * M_PI * f1 * t) + A2 * std::cos(2 * M_PI * f2 * t);
  }
  const Spectrum sp = power_spectrum(x, dt, Window::none);
  const double df = sp.frequency[1];
  CHECK(df == doctest::Approx(1.0 / (double(n) * dt)).scale(0));
  CHECK(sp.frequency[100] == doctest::Approx(f1).scale(0));
  CHECK(sp.power[100] * df == doctest::Approx(A1 * A1 / 2).epsilon(1e-9).scale(0));
  CHECK(sp.power[400] * df == doctest::Approx(A2 * A2 / 2).epsilon(1e-9).scale(0));
  CHECK(sp.power[0] < 1e-20);  // the mean (7) was removed
  double total = 0;
  for (double p : sp.power) total += p * df;
  CHECK(total == doctest::Approx(A1 * A1 / 2 + A2 * A2 / 2).epsilon(1e-9).scale(0));  // Parseval
  // Hann window: same peak bins, and the windowed Parseval holds.
  const Spectrum sh = power_spectrum(x, dt, Window::hann);
  std::size_t kmax = 1;
  for (std::size_t k = 1; k < sh.power.size(); ++k) if (sh.power[k] > sh.power[kmax]) kmax = k;
  CHECK(kmax == 100);
  double th = 0;
  for (double p : sh.power) th += p * df;
  CHECK(th == doctest::Approx(A1 * A1 / 2 + A2 * A2 / 2).epsilon(1e-3).scale(0));
}

TEST_CASE("welch: a sine in noise, its frequency, Parseval, errors that shrink with averaging, and a trend removed") {
  // x = 3 + A sin(2 pi f t) + white noise (std sigma), dt = 0.1, 20000
  // samples; segments of 400 samples (df = 0.025), 50 % overlap, Hann:
  // 99 segments. f = 0.5 is bin 20.
  const double dt = 0.1, A = 1.0, f = 0.5, sigma = 0.7;
  const std::size_t n = 20000;
  Rng rng(11);
  auto normal = [&] { return fjt::normal(rng); };
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = 3.0 + A * std::sin(2 * M_PI * f * double(k) * dt) + sigma * normal();
  const WelchSpectrum ws = welch_spectrum(x, dt, 400, 0.5, Window::hann, false);
  CHECK(ws.segments == 99);
  const double df = ws.frequency[1];
  CHECK(df == doctest::Approx(0.025).scale(0));
  // The peak: bin 20, in every segment (its scatter is then 0).
  CHECK(ws.peak == doctest::Approx(f).scale(0));
  CHECK(ws.peak_err < 1e-12);
  // Parseval: sum P df = the signal's variance A^2/2 + sigma^2 (the window's
  // mean square divided out), within the estimate's own error (~1 %).
  double total = 0;
  for (double p : ws.power) total += p * df;
  CHECK(total == doctest::Approx(A * A / 2 + sigma * sigma).epsilon(0.02).scale(0));
  // The noise floor: white noise has P = 2 sigma^2 dt per unit frequency
  // (one-sided); away from the peak the mean over bins is that within 3 %,
  // and each bin's error is ~P / sqrt(segments) (independent Hann segments
  // with 50 % overlap are nearly independent: within a factor 1.5).
  double pm = 0, em = 0;
  int nb = 0;
  for (std::size_t k = 60; k < 180; ++k) { pm += ws.power[k]; em += ws.power_err[k]; ++nb; }
  pm /= nb; em /= nb;
  CHECK(pm == doctest::Approx(2 * sigma * sigma * dt).epsilon(0.03).scale(0));
  CHECK(em > pm / std::sqrt(99.0) / 1.5);
  CHECK(em < pm / std::sqrt(99.0) * 1.5);
  // The one periodogram of the whole record scatters by ~100 % per bin;
  // Welch by ~1/sqrt(99).
  const Spectrum one = power_spectrum(x, dt, Window::hann);
  double q = 0, m1 = 0;
  int n1 = 0;
  for (std::size_t k = 3000; k < 9000; ++k) { m1 += one.power[k]; ++n1; }
  m1 /= n1;
  for (std::size_t k = 3000; k < 9000; ++k) q += (one.power[k] - m1) * (one.power[k] - m1);
  CHECK(std::sqrt(q / n1) / m1 > 0.8);
  // Centroid: between the sine and the flat noise, with a small error.
  CHECK(ws.centroid > 0.5);
  CHECK(ws.centroid_err > 0);
  CHECK(ws.centroid_err < 0.05 * ws.centroid);
  // A linear trend leaks into the low bins unless it is detrended.
  std::vector<double> tr(x);
  for (std::size_t k = 0; k < n; ++k) tr[k] += 0.01 * double(k);
  const WelchSpectrum lin = welch_spectrum(tr, dt, 400, 0.5, Window::none, true);
  const WelchSpectrum mean_only = welch_spectrum(tr, dt, 400, 0.5, Window::none, false);
  const WelchSpectrum clean = welch_spectrum(x, dt, 400, 0.5, Window::none, true);
  CHECK(lin.power[1] == doctest::Approx(clean.power[1]).epsilon(1e-6).scale(0));
  CHECK(mean_only.power[1] > 100 * clean.power[1]);
}

TEST_CASE("autocorrelation: FFT with zero padding equals the direct sum") {
  Rng rng(3);
  std::vector<double> x(777);
  for (auto& v : x) v = rng.uniform() + 0.3 * std::sin(double(&v - x.data()) * 0.1);
  const auto a = autocorrelation(x, 200), b = autocorrelation_direct(x, 200);
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  CHECK(worst < 1e-12);
  CHECK(a[0] == doctest::Approx(1.0).scale(0));
}

TEST_CASE("autocorrelation: an AR(1) process decays with its known time") {
  // x_{k+1} = a x_k + noise, a = exp(-dt/tau): C(l) = a^l, decay time tau.
  const double dt = 0.1, tau = 2.0, a = std::exp(-dt / tau);
  Rng rng(17);
  std::vector<double> x(400000);
  double v = 0;
  for (auto& s : x) {
    // Sum of 4 uniforms: mean-free noise, variance 1/3.
    const double noise = rng.uniform() + rng.uniform() + rng.uniform() + rng.uniform() - 2.0;
    v = a * v + noise;
    s = v;
  }
  const auto c = autocorrelation(x, 200);
  // 400000 samples span 20000 decay times: statistical error about 1 %.
  CHECK(decay_time(c, dt) == doctest::Approx(tau).epsilon(0.05).scale(0));
  CHECK(c[20] == doctest::Approx(std::exp(-1.0)).epsilon(0.05).scale(0));
}

namespace {

// A channel of fixed-size bubbles on a grid with a prescribed v_x(y).
struct FlowField {
  Scene s;
  System sys;
};
FlowField prescribed(double (*vx)(double y, double Ly)) {
  const double Lx = 60, Ly = 20;
  std::vector<fjt::B> bs;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 20; ++j) {
      const double x = 0.5 + i, y = 0.5 + j;
      bs.push_back({x, y, 0.4, vx(y, Ly), 0.0});
    }
  Scene s = fjt::scene_of(Lx, Ly, bs, R"({"drive": {"F_d": 0.1, "H": 6}})");
  System sys = build_system(s);
  set_drive_from_count(sys, s);
  return {s, std::move(sys)};
}

double poiseuille(double y, double Ly) { return 1.5 * (1 - std::pow((y - Ly / 2) / (Ly / 2), 2)); }
double plug(double, double) { return 0.7; }

// Per process (the pid), so two test runs at once never share a file.
std::string tmp_h5(const std::string& tag) {
  return (std::filesystem::temp_directory_path() /
          ("foamjam_test_" + std::to_string(getpid()) + "_" + tag + ".h5")).string();
}

// Writes the analyses' results to a temporary file; returns its path.
std::string write_tmp(const std::string& tag, const std::vector<std::unique_ptr<Analysis>>& an, const System& sys) {
  const std::string path = tmp_h5(tag);
  H5mdWriter w(path, true, sys.domain.label(), sys.p, "{}");
  for (const auto& a : an) a->write(w);
  w.finish("complete");
  return path;
}

}  // namespace

TEST_CASE("velocity profile and centreline on a prescribed Poiseuille field") {
  FlowField f = prescribed(poiseuille);
  AnalysisSpec spec;
  spec.velocity_profile = VelocityProfileSpec{};
  spec.velocity_profile->bins = 20;  // one bin per grid row
  spec.velocity_profile->every = 1;
  spec.centreline = CentrelineSpec{};
  spec.centreline->every = 1;
  auto an = build_analyses(spec, AnalysisContext{60, 20, 6, 0.01, 10});
  for (long step = 1; step <= 3; ++step)
    for (auto& a : an) a->sample(step, step * 0.01, f.sys, nullptr);
  const std::string path = write_tmp("profile", an, f.sys);
  const auto y = h5_read_doubles(path, "/analysis/velocity_profile/y");
  const auto v = h5_read_doubles(path, "/analysis/velocity_profile/vx");
  const auto n = h5_read_doubles(path, "/analysis/velocity_profile/count");
  REQUIRE(v.size() == 20);
  for (std::size_t b = 0; b < 20; ++b) {
    CHECK(v[b] == doctest::Approx(poiseuille(y[b], 20)).epsilon(1e-12).scale(0));  // bin centre = row
    CHECK(n[b] == 3 * 54);  // 54 of 60 columns are downstream of H = 6, 3 samples
  }
  // Centreline: rows with |y - 10| <= 0.1 Ly = 2 (y = 8.5 .. 11.5), the
  // same number of bubbles in each row, at every x'.
  const auto cm = h5_read_doubles(path, "/analysis/centreline/mean");
  const double inner = (poiseuille(9.5, 20) + poiseuille(10.5, 20) + poiseuille(8.5, 20) + poiseuille(11.5, 20)) / 4;
  REQUIRE(cm.size() == 3);
  for (double c : cm) CHECK(c == doctest::Approx(inner).epsilon(1e-12).scale(0));
  const auto fl = h5_read_doubles(path, "/analysis/centreline/fluctuation");
  for (double c : fl) CHECK(std::abs(c) < 1e-12);  // a steady field does not fluctuate (rounding only)
  std::filesystem::remove(path);
}

TEST_CASE("centreline: bubbles per sample and the sampling noise floor of the fluctuation") {
  // The plug field (v_x = 0.7) with independent noise on each bubble at
  // each sample (Gaussian, std 0.2): the centreline mean then fluctuates
  // only by sampling, std/mean = 0.2 / (sqrt(n) 0.7), and the noise floor
  // must say so (within 10 %: 2000 samples give the std to ~2 %, the
  // floor's s^2 to ~1 %). n: the rows |y - 10| <= 2 (4 rows) times the
  // columns with |x' - x'_k| <= 0.05 (54 columns downstream of H = 6, x'
  // spacing 1/54: the 5 or 6 columns within 0.05 of x'_k).
  // Adding a motion all bubbles share (U(t) = 0.7 + 0.3 sin(t)) lifts the
  // fluctuation far above the floor, which stays as it was.
  for (const bool shared : {false, true}) {
    CAPTURE(shared);
    FlowField f = prescribed(plug);
    AnalysisSpec spec;
    spec.centreline = CentrelineSpec{};
    spec.centreline->every = 1;
    auto an = build_analyses(spec, AnalysisContext{60, 20, 6, 0.01, 10});
    Rng rng(3);
    auto normal = [&] { return fjt::normal(rng); };
    for (long step = 1; step <= 2000; ++step) {
      const double U = shared ? 0.7 + 0.3 * std::sin(0.05 * double(step)) : 0.7;
      for (std::size_t i = 0; i < f.sys.p.n_mobile; ++i) f.sys.p.vx[i] = U + 0.2 * normal();
      an[0]->sample(step, step * 0.01, f.sys, nullptr);
    }
    const std::string path = write_tmp("centreline_noise", an, f.sys);
    const auto n = h5_read_doubles(path, "/analysis/centreline/bubbles_per_sample");
    const auto floor = h5_read_doubles(path, "/analysis/centreline/noise_floor");
    const auto fl = h5_read_doubles(path, "/analysis/centreline/fluctuation");
    REQUIRE(n.size() == 3);
    for (std::size_t k = 0; k < 3; ++k) {
      CAPTURE(k);
      CHECK((n[k] == 20.0 || n[k] == 24.0));  // 5 or 6 columns x 4 rows
      CHECK(floor[k] == doctest::Approx(0.2 / (std::sqrt(n[k]) * 0.7)).epsilon(0.03).scale(0));
      if (!shared) CHECK(fl[k] == doctest::Approx(floor[k]).epsilon(0.1).scale(0));
      else CHECK(fl[k] > 4 * floor[k]);
    }
    std::filesystem::remove(path);
  }
}

TEST_CASE("flux of a plug: phi_line Ly U at every section") {
  FlowField f = prescribed(plug);
  AnalysisSpec spec;
  spec.flux = FluxSpec{};
  spec.flux->every = 1;
  auto an = build_analyses(spec, AnalysisContext{60, 20, 6, 0.01, 10});
  an[0]->sample(1, 0.01, f.sys, nullptr);
  const std::string path = write_tmp("flux", an, f.sys);
  const auto m = h5_read_doubles(path, "/analysis/flux/mean");
  // Slab |x' - x'_k| <= 0.05 is 5.4 long in x and holds 5 or 6 grid columns
  // depending on where it falls; compute the expectation from the grid.
  const std::vector<double> xp = {0.25, 0.5, 0.75};
  for (std::size_t k = 0; k < 3; ++k) {
    int cols = 0;
    for (int i = 0; i < 60; ++i) {
      const double x = 0.5 + i, xpr = (x - 6) / 54;
      if (std::abs(xpr - xp[k]) <= 0.05) ++cols;
    }
    const double expect = cols * 20 * M_PI * 0.16 * 0.7 / (0.1 * 54);
    CHECK(m[k] == doctest::Approx(expect).epsilon(1e-12).scale(0));
  }
  std::filesystem::remove(path);
}

#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"

TEST_CASE("bisection on a monotone stand-in finds the threshold to tolerance") {
  const double thr = 0.3721;
  int calls = 0;
  auto probe = [&](double F) {
    ++calls;
    Probe p;
    p.F_d = F;
    p.flowed = F > thr;
    return p;
  };
  UnjamResult r = bisect_threshold(probe, 1.0, 0.01);
  REQUIRE(r.bracketed);
  CHECK(r.lo <= thr);
  CHECK(r.hi > thr);
  CHECK(r.hi - r.lo <= 0.01 * r.hi);
  CHECK(std::abs(r.F_u - thr) <= 0.01 * thr);
  // 1.0 and 0.5 flow, 0.25 jams: then halving [0.25, 0.5] until its width
  // is at most 1 % of hi (0.25 / 2^k <= 0.0038: k = 7).
  CHECK(calls == 3 + 7);
  CHECK(int(r.probes.size()) == calls);
  // From below: doubling brackets it.
  calls = 0;
  UnjamResult b = bisect_threshold(probe, 0.1, 0.01);
  CHECK(b.bracketed);
  CHECK(std::abs(b.F_u - thr) <= 0.01 * thr);
  CHECK(b.probes[0].F_d == 0.1);
  CHECK(b.probes[1].F_d == 0.2);
  CHECK(b.probes[2].F_d == 0.4);
  // Nothing flows up to F_max: no bracket, F_u < 0.
  auto never = [](double F) { Probe p; p.F_d = F; return p; };
  UnjamResult n = bisect_threshold(never, 1.0, 0.01, 64.0);
  CHECK_FALSE(n.bracketed);
  CHECK(n.F_u < 0);
}

namespace {
Scene unjam_scene(double alpha) {
  return parse_scene_text(
      R"({"seed": 3, "geometry": {"N": 200, "aspect": 2},
          "forces": {"repulsion": {}, "attraction": {"alpha": )" + std::to_string(alpha) + R"(},
                     "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.3}},
          "run": {"transient": 20, "measure": 60}, "analysis": {"jam": {}}})",
      "unjam");
}
}  // namespace

TEST_CASE("unjamming force on the real model: attraction raises it (same seed)") {
  const UnjamResult a0 = find_unjamming_force(unjam_scene(0.0), 0.02);
  const UnjamResult a5 = find_unjamming_force(unjam_scene(0.5), 0.02);
  REQUIRE(a0.bracketed);
  REQUIRE(a5.bracketed);
  INFO("F_u(alpha=0) = " << a0.F_u << ", F_u(alpha=0.5) = " << a5.F_u);
  CHECK(a5.lo > a0.hi);  // the brackets do not overlap
  // Every probe above the bracket flowed, every one below jammed.
  for (const auto& p : a0.probes) CHECK(p.flowed == (p.F_d >= a0.hi));
}

TEST_CASE("jam detection ends a jammed run early and lets a flowing one finish") {
  Scene s = unjam_scene(0.5);
  s.drive.F_d = 0.002;
  const std::string path = tmp_h5("jam");
  RunOptions o;
  o.output = path;
  o.overwrite = true;
  RunSummary r = run_scene(s, o);
  CHECK(r.jam.jammed);
  CHECK(r.stopped_early);
  CHECK(r.steps < s.total_steps());
  CHECK(r.jam.t_jam >= s.run.transient + 20);  // only after transient + one window
  CHECK(h5_read_attr(path, "/analysis/jam", "jammed") == "1");
  s.drive.F_d = 0.3;
  RunSummary f = run_scene(s, o);
  CHECK_FALSE(f.jam.jammed);
  CHECK(f.steps == s.total_steps());
  std::filesystem::remove(path);
}

TEST_CASE("jam criteria on a scripted stick-slip series: first passage against persistent") {
  // One free bubble whose v_x is the script: the detector's mean v_x is
  // that value. Window 20 tau, samples every 10 steps of dt = 0.1 (1 tau),
  // threshold 2.5e-3, no transient. Flowing at 0.01, stuck (0) on
  // [50, 100), flowing on [100, 150), then either stuck to the end (t < 200)
  // or flowing to the end.
  Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}}, R"({"repulsion": {}})");
  System sys = build_system(s);
  auto run = [&](const std::string& criterion, bool stuck_at_end) {
    AnalysisSpec spec;
    spec.jam = JamSpec{};
    spec.jam->criterion = criterion;
    spec.jam->stop = false;
    auto an = build_analyses(spec, AnalysisContext{40, 20, 4, 0.1, 10});
    for (long step = 10; step < 2000; step += 10) {
      const double t = 0.1 * double(step);
      const bool stuck = (t >= 50 && t < 100) || (stuck_at_end && t >= 150);
      sys.p.vx[0] = stuck ? 0.0 : 0.01;
      an[0]->sample(step, t, sys, nullptr);
    }
    return jam_verdict(an);
  };
  // The first stuck window (mean below 2.5e-3: at most 4 of its 20
  // samples flowing) ends inside the stick phase [50, 100).
  const JamVerdict f1 = run("first", true), f2 = run("first", false);
  CHECK(f1.jammed);
  CHECK(f2.jammed);  // first passage: fooled by the stick phase
  CHECK(f1.t_jam == doctest::Approx(f2.t_jam).scale(0));
  CHECK(f2.t_jam > 50);
  CHECK(f2.t_jam < 100);
  // With stop = false the detector samples to the end: the last window is
  // the run's last (flowing at 0.01), not the one at detection.
  CHECK(f2.last_mean_vx == doctest::Approx(0.01).scale(0));
  const JamVerdict p1 = run("persistent", true), p2 = run("persistent", false);
  CHECK(p1.jammed);
  CHECK(p1.t_jam > 150);        // the jam is the last stuck stretch
  CHECK(p1.t_jam < 200);
  CHECK(p1.slips == 1);         // the stick phase on [50, 100) slipped
  CHECK(p1.t_first_stuck == doctest::Approx(f1.t_jam).scale(0));
  CHECK_FALSE(p2.jammed);       // stuck, then flowing to the end: not a jam
  CHECK(p2.t_jam == -1);
  CHECK(p2.slips == 1);
  CHECK(p2.max_mean_vx == doctest::Approx(0.01).scale(0));
}

TEST_CASE("jam window: trailing means by hand, and the one verdict the detector and the ramp's stages use") {
  // One free bubble of radius 1 in a 40 x 20 box: each sample's mean v_x
  // is the script's value and its flux pi v_x / 40. Window 3 tau at dt 0.1
  // and every 10 steps: 3 samples.
  Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}}, R"({"repulsion": {}})");
  System sys = build_system(s);
  JamWindow w(3.0, 2.5e-3, 0.1, 10);
  const double v[] = {0.01, 0.004, 0.002, 0.0, 0.0};
  const double want[] = {0.01, 0.007, 0.016 / 3, 0.006 / 3, 0.002 / 3};  // means of the last <= 3
  for (int k = 0; k < 5; ++k) {
    sys.p.vx[0] = v[k];
    w.sample(sys, 40.0);
    CHECK(w.full() == (k >= 2));
    CHECK(w.mean_vx() == doctest::Approx(want[k]).epsilon(1e-15));
    CHECK(w.mean_flux() == doctest::Approx(M_PI * want[k] / 40).epsilon(1e-14));
    CHECK(w.stuck() == (want[k] < 2.5e-3));
  }
  // The jam analysis on the same series and window: its last window mean
  // and its first stuck window are the JamWindow's, to the bit.
  AnalysisSpec spec;
  spec.jam = JamSpec{};
  spec.jam->window = 3.0;
  spec.jam->stop = false;
  auto an = build_analyses(spec, AnalysisContext{40, 20, 4, 0.1, 10});
  for (int k = 0; k < 5; ++k) {
    sys.p.vx[0] = v[k];
    an[0]->sample(10 * (k + 1), double(k + 1), sys, nullptr);
  }
  const JamVerdict jv = jam_verdict(an);
  CHECK(jv.last_mean_vx == w.mean_vx());
  CHECK(jv.jammed);
  CHECK(jv.t_jam == doctest::Approx(4.0).scale(0));  // the 4th sample: mean 0.002 < 2.5e-3
}

TEST_CASE("jam criteria on a real probe: a stick phase that slips again is a jam only at first passage") {
  // The 200-bubble unjam scene (alpha = 0.5, seed 3) at F_d = 0.034, just
  // above its F_d^u, for 20 + 200 tau: it sticks (a window below 2.5e-3
  // ending at t ~ 191) and slips again before the end. First passage calls
  // that a jam; the persistent criterion sees the slip and a flowing end.
  // Found by a scan over F_d (the run is deterministic: the same bits at
  // any thread count) with the paper's soft walls (no backstop: it moves
  // the prepared packing, and with it the F_d of this stick-slip).
  Scene s = unjam_scene(0.5);
  s.walls.backstop = false;
  s.drive.F_d = 0.034;
  s.run.measure = 200;
  s.output.frames_every = 0;
  auto verdict = [&](const std::string& criterion) {
    s.analysis.jam->criterion = criterion;
    s.analysis.jam->stop = false;
    RunOptions o;
    o.output = tmp_h5("jam_" + criterion);
    o.overwrite = true;
    const RunSummary r = run_scene(s, o);
    std::filesystem::remove(o.output);
    return r.jam;
  };
  const JamVerdict f = verdict("first"), p = verdict("persistent");
  CHECK(f.jammed);
  CHECK(f.t_jam > s.run.transient + 20);
  CHECK_FALSE(p.jammed);
  CHECK(p.slips >= 1);
  CHECK(p.t_first_stuck == f.t_jam);          // the same stick, seen by both
  CHECK(p.last_mean_vx > s.analysis.jam->threshold);  // flowing at the end
  CHECK(p.last_mean_vx == f.last_mean_vx);    // stop = false: both sample to the end
}

TEST_CASE("contact changes: hand-built states with known broken and formed contacts") {
  // A-B overlap, C apart; then A moves away from B and C onto it: one
  // contact broken (A-B), one formed (B-C); then nothing changes.
  Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}, {11.8, 10, 1.0}, {15, 10, 1.0}, {30, 10, 1.0}, {30, 12.5, 1.0}},
                          R"({"repulsion": {}})");
  System sys = build_system(s);
  AnalysisSpec spec;
  spec.contact_changes = ContactChangesSpec{};
  auto an = build_analyses(spec, AnalysisContext{40, 20, 4, 0.01, 10});
  an[0]->sample(1, 0.01, sys, nullptr);
  auto move = [&](std::uint32_t id, double x) {
    for (std::size_t k = 0; k < sys.p.size(); ++k) if (sys.p.id[k] == id) sys.p.x[k] = x;
    sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
  };
  move(0, 7.0);    // A leaves B
  move(2, 13.5);   // C touches B (distance 1.7)
  an[0]->sample(2, 0.02, sys, nullptr);
  an[0]->sample(3, 0.03, sys, nullptr);
  const std::string path = write_tmp("contacts", an, sys);
  const auto br = h5_read_doubles(path, "/analysis/contact_changes/broken");
  const auto fo = h5_read_doubles(path, "/analysis/contact_changes/formed");
  const auto nc = h5_read_doubles(path, "/analysis/contact_changes/contacts");
  REQUIRE(br.size() == 2);
  CHECK(br[0] == 1); CHECK(fo[0] == 1); CHECK(nc[0] == 1);
  CHECK(br[1] == 0); CHECK(fo[1] == 0);
  const auto hv = h5_read_doubles(path, "/analysis/contact_changes/histogram_count");
  REQUIRE(hv.size() == 2);  // values 0 and 1, once each
  CHECK(hv[0] == 1); CHECK(hv[1] == 1);
  std::filesystem::remove(path);
}

TEST_CASE("autocovariance: FFT equals the direct sum, unnormalised") {
  Rng rng(8);
  std::vector<double> x(300);
  for (auto& v : x) v = rng.uniform() * 3.0;
  const auto a = autocovariance(x, 50);
  double m = 0;
  for (double v : x) m += v;
  m /= 300;
  for (std::size_t l = 0; l <= 50; l += 7) {
    double s = 0;
    for (std::size_t k = 0; k + l < 300; ++k) s += (x[k] - m) * (x[k + l] - m);
    CHECK(a[l] == doctest::Approx(s / double(300 - l)).epsilon(1e-11).scale(0));
  }
}

TEST_CASE("velocity autocorrelation of prescribed oscillating bubbles is cos(omega lag)") {
  // 40 bubbles with v_x = cos(w t + phi_i), phases evenly spaced so the
  // instantaneous mean is zero: C(lag) = cos(w lag) (up to the finite
  // record: 2000 samples, 20 periods).
  std::vector<fjt::B> bs;
  for (int i = 0; i < 40; ++i) bs.push_back({1.0 + 1.5 * i, 5.0, 0.5});
  Scene s = fjt::scene_of(80, 10, bs, R"({"drive": {"F_d": 0.1, "H": 3}})");
  System sys = build_system(s);
  AnalysisSpec spec;
  spec.autocorrelation = AutocorrelationSpec{};
  spec.autocorrelation->every = 1;
  spec.autocorrelation->max_lag = 5.0;
  const double dts = 0.1, w = 2 * M_PI / 10.0;
  auto an = build_analyses(spec, AnalysisContext{80, 10, 3, dts, 1});
  for (long k = 1; k <= 2000; ++k) {
    const double t = double(k) * dts;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      sys.p.vx[i] = std::cos(w * t + 2 * M_PI * double(sys.p.id[i]) / 40.0);
      sys.p.vy[i] = 0;
    }
    an[0]->sample(k, t, sys, nullptr);
  }
  const std::string path = write_tmp("acf", an, sys);
  const auto lag = h5_read_doubles(path, "/analysis/autocorrelation/lag");
  const auto C = h5_read_doubles(path, "/analysis/autocorrelation/C");
  REQUIRE(C.size() == 51);
  for (std::size_t l = 0; l < C.size(); l += 5) CHECK(C[l] == doctest::Approx(std::cos(w * lag[l])).epsilon(0.01).scale(1));
  // 1/e crossing of cos(w t): t = acos(1/e)/w.
  const double td = std::stod(h5_read_attr(path, "/analysis/autocorrelation", "decay_time"));
  CHECK(td == doctest::Approx(std::acos(std::exp(-1.0)) / w).epsilon(0.02).scale(0));
  std::filesystem::remove(path);
}

TEST_CASE("velocity autocorrelation: per_bubble keeps a shared motion that instantaneous_mean removes, per component") {
  // 200 bubbles, v_x,i = a_i(t) + U(t), v_y,i = b_i(t): a_i, b_i
  // independent AR(1) processes per bubble (per-sample correlation
  // rho_a = 0.9, rho_b = 0.6, unit variance) and U a shared AR(1)
  // (rho_U = 0.99, variance 1). instantaneous_mean removes U (and the
  // bubbles' mean, O(1/200) of the variance): C_x(l) = rho_a^l,
  // C_y(l) = rho_b^l. per_bubble keeps it: C_x(l) = (rho_a^l + rho_U^l)/2
  // (equal variances), C_y unchanged, C the variance-weighted mix of both.
  // Tolerance 0.03: the sampling error of a correlation summed over 200
  // bubbles x 4000 samples is ~0.01 at these lags, that of U (one process,
  // 4000 samples, correlation time 100 samples) ~0.1 of its half: 0.05
  // on C_x with per_bubble, where the tolerance is 0.08.
  std::vector<fjt::B> bs;
  for (int i = 0; i < 200; ++i) bs.push_back({1.0 + 0.45 * i, 5.0, 0.2});
  Scene s = fjt::scene_of(100, 10, bs, R"({"drive": {"F_d": 0.1, "H": 3}})");
  System sys = build_system(s);
  const double ra = 0.9, rb = 0.6, ru = 0.99, dts = 0.1;
  for (const std::string fl : {"instantaneous_mean", "per_bubble"}) {
    CAPTURE(fl);
    AnalysisSpec spec;
    spec.autocorrelation = AutocorrelationSpec{};
    spec.autocorrelation->every = 1;
    spec.autocorrelation->max_lag = 10.0;  // 100 samples
    spec.autocorrelation->fluctuation = fl;
    auto an = build_analyses(spec, AnalysisContext{100, 10, 3, dts, 1});
    Rng rng(7);
    auto normal = [&] { return fjt::normal(rng); };
    std::vector<double> a(200, 0.0), b(200, 0.0);
    double U = 0;
    for (std::size_t i = 0; i < 200; ++i) { a[i] = normal(); b[i] = normal(); }
    U = normal();
    for (long k = 1; k <= 4000; ++k) {
      U = ru * U + std::sqrt(1 - ru * ru) * normal();
      for (std::size_t i = 0; i < 200; ++i) {
        a[i] = ra * a[i] + std::sqrt(1 - ra * ra) * normal();
        b[i] = rb * b[i] + std::sqrt(1 - rb * rb) * normal();
      }
      for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
        sys.p.vx[i] = a[sys.p.id[i]] + U;
        sys.p.vy[i] = b[sys.p.id[i]];
      }
      an[0]->sample(k, double(k) * dts, sys, nullptr);
    }
    const std::string path = write_tmp("acf_" + fl, an, sys);
    const auto Cx = h5_read_doubles(path, "/analysis/autocorrelation/C_x");
    const auto Cy = h5_read_doubles(path, "/analysis/autocorrelation/C_y");
    const auto C = h5_read_doubles(path, "/analysis/autocorrelation/C");
    REQUIRE(Cx.size() == 101);
    const bool keep = fl == "per_bubble";
    for (std::size_t l : {1u, 3u, 5u, 10u, 20u}) {
      CAPTURE(l);
      const double cx = keep ? 0.5 * (std::pow(ra, l) + std::pow(ru, l)) : std::pow(ra, l);
      const double cy = std::pow(rb, l);
      CHECK(std::abs(Cx[l] - cx) < (keep ? 0.08 : 0.03));
      CHECK(std::abs(Cy[l] - cy) < 0.03);
      // C weights the components by their variances (2 and 1 with U kept, 1 and 1 without).
      const double wx = keep ? 2.0 : 1.0;
      CHECK(C[l] == doctest::Approx((wx * Cx[l] + Cy[l]) / (wx + 1.0)).epsilon(0.05).scale(0));
    }
    // The decay times: -1/ln(rho) samples for an exponential.
    const double tx = std::stod(h5_read_attr(path, "/analysis/autocorrelation", "decay_time_x"));
    const double ty = std::stod(h5_read_attr(path, "/analysis/autocorrelation", "decay_time_y"));
    CHECK(ty == doctest::Approx(-dts / std::log(rb)).epsilon(0.1).scale(0));
    if (!keep) CHECK(tx == doctest::Approx(-dts / std::log(ra)).epsilon(0.1).scale(0));
    else CHECK(tx > 1.5 * (-dts / std::log(ra)));  // the shared slow motion lengthens it
    CHECK(h5_read_attr(path, "/analysis/autocorrelation", "fluctuation") == fl);
    std::filesystem::remove(path);
  }
}

TEST_CASE("contact changes: hysteresis stops a pair jittering at the threshold from counting; the band counts attraction") {
  // Two bubbles (R = 1, Rs = 2) whose overlap delta is set at each sample:
  // 10 samples at c + 0.1 (a contact under every definition below but
  // case C's), 200 samples of jitter c + 0.02 cos(2 pi k / 20) (10
  // periods), then 20 samples pulled apart to delta = -0.5 (one real
  // break). Around c = 0 without hysteresis ("overlap", the paper's
  // definition) each period breaks and re-forms the contact once: 10
  // formed, 11 broken with the real one; with hysteresis 0.05 the jitter
  // is not counted, only the real break. Around c = -eps = -0.1 "overlap"
  // sees no contact at all; "band" counts the jitter without hysteresis
  // and only the real break with it.
  struct Case { double c; const char* contact; double h; long broken; long formed; };
  const Case cases[] = {{0.0, "overlap", 0.0, 11, 10}, {0.0, "overlap", 0.05, 1, 0},
                        {-0.1, "overlap", 0.0, 0, 0},  {-0.1, "band", 0.0, 11, 10},
                        {-0.1, "band", 0.05, 1, 0}};
  for (const Case& k : cases) {
    CAPTURE(k.c);
    CAPTURE(std::string(k.contact));
    CAPTURE(k.h);
    Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}, {12, 10, 1.0}}, R"({"repulsion": {}, "attraction": {"alpha": 1, "eps": 0.1}})");
    System sys = build_system(s);
    AnalysisSpec spec;
    spec.contact_changes = ContactChangesSpec{};
    spec.contact_changes->contact = k.contact;
    spec.contact_changes->hysteresis = k.h;
    auto an = build_analyses(spec, AnalysisContext{40, 20, 3, 0.01, 1});
    for (long step = 1; step <= 230; ++step) {
      const double delta = step <= 10    ? k.c + 0.1
                           : step <= 210 ? k.c + 0.02 * std::cos(2 * M_PI * double(step - 11) / 20.0)
                                         : -0.5;
      for (std::size_t i = 0; i < sys.p.size(); ++i)
        if (sys.p.id[i] == 1) sys.p.x[i] = 10 + 2 - delta;
      sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
      an[0]->sample(step, double(step) * 0.01, sys, nullptr);
    }
    const std::string path = write_tmp("contact_hyst", an, sys);
    const auto b = h5_read_doubles(path, "/analysis/contact_changes/broken");
    const auto f = h5_read_doubles(path, "/analysis/contact_changes/formed");
    double nb = 0, nf = 0;
    for (double v : b) nb += v;
    for (double v : f) nf += v;
    CHECK(long(nb) == k.broken);
    CHECK(long(nf) == k.formed);
    std::filesystem::remove(path);
  }
}

TEST_CASE("contact network snapshot: pairs above 5 % overlap, by id, with minimum-image segments") {
  // A-B overlap 0.3 of Rs = 2 (15 %): kept. B-C overlap 0.05 (2.5 %): left
  // out. D-E across x = 0 overlap 0.2 (10 %): kept, segment through the wrap.
  Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}, {11.7, 10, 1.0}, {13.65, 10, 1.0}, {0.4, 15, 1.0}, {38.6, 15, 1.0}},
                          R"({"repulsion": {}})");
  System sys = build_system(s);
  AnalysisSpec spec;
  spec.contact_network = ContactNetworkSpec{};
  spec.contact_network->times = {0.5};
  auto an = build_analyses(spec, AnalysisContext{40, 20, 4, 0.01, 10});
  an[0]->sample(40, 0.4, sys, nullptr);  // before the requested time: nothing
  an[0]->sample(50, 0.5, sys, nullptr);
  const std::string path = write_tmp("network", an, sys);
  const auto i = h5_read_doubles(path, "/analysis/contact_network/i");
  const auto j = h5_read_doubles(path, "/analysis/contact_network/j");
  const auto d = h5_read_doubles(path, "/analysis/contact_network/delta");
  const auto seg = h5_read_doubles(path, "/analysis/contact_network/segment");
  const auto off = h5_read_doubles(path, "/analysis/contact_network/offset");
  REQUIRE(i.size() == 2);
  CHECK(off.size() == 2);
  CHECK(off[1] == 2);
  CHECK(i[0] == 0); CHECK(j[0] == 1); CHECK(d[0] == doctest::Approx(0.3).scale(0));
  CHECK(i[1] == 3); CHECK(j[1] == 4); CHECK(d[1] == doctest::Approx(0.2).scale(0));
  // D at x = 0.4, E seen through the boundary at 0.4 - 1.8 = -1.4.
  CHECK(seg[4] == doctest::Approx(0.4)); CHECK(seg[6] == doctest::Approx(-1.4).scale(0));
  std::filesystem::remove(path);
}

TEST_CASE("line fit: exact on a line, R^2 from its definition on noisy data") {
  const LineFit f = fit_line({0, 0.25, 0.5, 0.75, 1}, {0.3, 0.35, 0.4, 0.45, 0.5});
  CHECK(f.slope == doctest::Approx(0.2).scale(0));
  CHECK(f.intercept == doctest::Approx(0.3).scale(0));
  CHECK(f.r2 == doctest::Approx(1.0).scale(0));
  const std::vector<double> x = {0, 1, 2, 3}, y = {1, 2, 2, 4};
  const LineFit g = fit_line(x, y);
  // Normal equations by hand: slope = 0.9, intercept = 0.9; R^2 = 1 - 0.7/4.75.
  CHECK(g.slope == doctest::Approx(0.9).scale(0));
  CHECK(g.intercept == doctest::Approx(0.9).scale(0));
  CHECK(g.r2 == doctest::Approx(1 - 0.7 / 4.75).scale(0));
}

double linear_shear(double y, double Ly) { return 0.1 * (y - 0.5 * Ly); }

TEST_CASE("field: a prescribed shear flow on a grid, its vorticity, and the flux through sections by hand") {
  // One bubble (R = 0.4) per unit cell of the 60 x 20 grid, v_x = 0.1 (y -
  // 10): with 60 x 20 cells each holds one bubble, so the mean field is
  // v_x at the cell centres exactly, v_y = 0, the number density 1 and the
  // area fraction pi 0.16; the vorticity dv_y/dx - dv_x/dy of a linear
  // profile is -0.1 in every cell (central differences and the one-sided
  // ones at the edge rows are exact on a line).
  FlowField f = prescribed(linear_shear);
  AnalysisSpec spec;
  spec.field = FieldSpec{};
  spec.field->nx = 60;
  spec.field->ny = 20;
  spec.field->every = 1;
  // Upwards through x = 30 (the columns at 29.5 and 30.5 are within h = 1),
  // along +x through y = 15.2 (the row at 15.5 within h = 0.5: flux along
  // -y, zero here), and upwards through the top half only at x = 45.
  spec.field->sections = {0.5, 0.0, 0.5, 1.0, 0.0, 0.76, 1.0, 0.76, 0.75, 0.5, 0.75, 1.0};
  spec.field->half_width = 1.0;
  auto an = build_analyses(spec, AnalysisContext{60, 20, 6, 0.01, 10});
  for (long step = 1; step <= 3; ++step)
    for (auto& a : an) a->sample(step, step * 0.01, f.sys, nullptr);
  const std::string path = write_tmp("field", an, f.sys);
  const auto vx = h5_read_doubles(path, "/analysis/field/vx"), vy = h5_read_doubles(path, "/analysis/field/vy");
  const auto w = h5_read_doubles(path, "/analysis/field/vorticity"), rho = h5_read_doubles(path, "/analysis/field/number_density");
  const auto phi = h5_read_doubles(path, "/analysis/field/area_fraction");
  REQUIRE(vx.size() == 1200);
  for (std::size_t b = 0; b < 20; ++b)
    for (std::size_t a = 0; a < 60; ++a) {
      const std::size_t k = b * 60 + a;
      CHECK(vx[k] == doctest::Approx(0.1 * (double(b) + 0.5 - 10)).epsilon(1e-12).scale(1.0));
      CHECK(vy[k] == 0.0);
      CHECK(w[k] == doctest::Approx(-0.1).epsilon(1e-12).scale(0));
      CHECK(rho[k] == doctest::Approx(1.0).epsilon(1e-12).scale(0));
      CHECK(phi[k] == doctest::Approx(M_PI * 0.16).epsilon(1e-12).scale(0));
    }
  const auto q = h5_read_doubles(path, "/analysis/field/section_flux");
  REQUIRE(q.size() == 3);
  // x = 30: both columns, sum over y of 0.1 (y - 10) is 0 for the full
  // height; the top half at x = 45 (y = 10.5 .. 19.5): 2 columns x pi
  // 0.16 x 0.1 x (0.5 + 1.5 + ... + 9.5) / (2 h) = pi 0.16 x 5.
  CHECK(q[0] == doctest::Approx(0.0).scale(1.0).epsilon(1e-12));
  CHECK(q[1] == 0.0);
  CHECK(q[2] == doctest::Approx(M_PI * 0.16 * 5.0).epsilon(1e-12).scale(0));
  std::filesystem::remove(path);
}

TEST_CASE("Herschel-Bulkley fit: recovers an exact flow curve, and a Newtonian one as n = 1") {
  // sigma = 0.012 + 0.3 gamma_dot^0.45 on gamma_dot = 1e-3 .. 1: the grid
  // holds n = 0.45 exactly, so the fit is exact to rounding.
  std::vector<double> g, sg, lin;
  for (double v : {1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0}) {
    g.push_back(v);
    sg.push_back(0.012 + 0.3 * std::pow(v, 0.45));
    lin.push_back(2.5 * v);
  }
  const HBFit f = fit_herschel_bulkley(g, sg);
  REQUIRE(f.ok);
  CHECK(f.n == doctest::Approx(0.45).epsilon(1e-9).scale(0));
  CHECK(f.sigma_y == doctest::Approx(0.012).epsilon(1e-6).scale(0));
  CHECK(f.K == doctest::Approx(0.3).epsilon(1e-6).scale(0));
  const HBFit l = fit_herschel_bulkley(g, lin);
  CHECK(l.n == doctest::Approx(1.0).epsilon(1e-9).scale(0));
  CHECK(l.sigma_y == doctest::Approx(0.0).scale(1.0).epsilon(1e-9));
  CHECK(l.K == doctest::Approx(2.5).epsilon(1e-9).scale(0));
  // Too few usable points (a zero rate is dropped).
  CHECK_FALSE(fit_herschel_bulkley({0.0, 0.1, 0.2}, {0.1, 0.2, 0.3}).ok);
}

TEST_CASE("ramp: jams first, then every stage but the last stays jammed") {
  Scene s = unjam_scene(0.5);
  s.drive.F_d = 0.02;
  const std::string path = tmp_h5("ramp");
  const RampResult r = run_ramp(s, RampOptions{0.004, 60, 1.0}, path, true);
  REQUIRE(r.jammed_first);
  CHECK(r.t_jam >= s.run.transient + 20);
  REQUIRE_FALSE(r.stages.empty());
  for (std::size_t k = 0; k < r.stages.size(); ++k) {
    CHECK(r.stages[k].F_d == doctest::Approx(0.02 + 0.004 * double(k + 1)).scale(0));
    CHECK(r.stages[k].flowed == (k + 1 == r.stages.size()));
  }
  CHECK(r.F_ramp == doctest::Approx(r.stages.back().F_d).scale(0));
  CHECK(r.stages.back().mean_vx > JamSpec{}.threshold);
  CHECK(h5_read_attr(path, "/analysis/ramp", "F_ramp") != "");
  std::filesystem::remove(path);
}

TEST_CASE("the in-run spectrum equals one recomputed from the stored observable") {
  Scene s = parse_scene_text(
      R"({"seed": 2, "geometry": {"N": 120, "aspect": 2},
          "forces": {"repulsion": {}, "viscous": {}, "drive": {"F_d": 0.5}},
          "run": {"transient": 2, "measure": 20}, "output": {"observables_every": 5},
          "analysis": {"spectrum": {"of": "elastic_energy"}}})",
      "spectrum");
  const std::string path = tmp_h5("spectrum");
  RunOptions o;
  o.output = path;
  o.overwrite = true;
  run_scene(s, o);
  const auto t = h5_read_doubles(path, "/observables/elastic_energy/time");
  const auto v = h5_read_doubles(path, "/observables/elastic_energy/value");
  std::vector<double> x;
  for (std::size_t k = 0; k < t.size(); ++k) if (t[k] > s.run.transient) x.push_back(v[k]);
  CHECK(x.size() == 400);  // 20 tau at 5 steps of 0.01
  const Spectrum sp = power_spectrum(x, 0.05, Window::hann);
  const auto stored = h5_read_doubles(path, "/analysis/spectrum/power");
  REQUIRE(stored.size() == sp.power.size());
  for (std::size_t k = 0; k < stored.size(); ++k) CHECK(stored[k] == sp.power[k]);
  std::filesystem::remove(path);
}

TEST_CASE("flux conservation: int (Q1 - Q2) dt equals the change of area between the sections") {
  // With slabs of half-width h around x'1 < x'2 and the weight phi(x') rising
  // linearly across slab 1, 1 between, falling across slab 2, d/dt sum_i
  // a_i phi(x'_i) = Q1 - Q2 exactly (a_i = pi R_i^2). So the time integral of
  // the measured fluxes must equal the change of the weighted area, up to
  // the Riemann sum over samples 0.1 tau apart.
  Scene s = parse_scene_text(
      R"({"seed": 4, "geometry": {"N": 300, "aspect": 3},
          "forces": {"repulsion": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.6}},
          "run": {"transient": 50, "measure": 100}, "output": {"frames_every": 5000},
          "analysis": {"flux": {"x_prime": [0.2, 0.5, 0.8], "half_width": 0.1, "every": 10}}})",
      "flux");
  const std::string path = tmp_h5("fluxcons");
  RunOptions o;
  o.output = path;
  o.overwrite = true;
  run_scene(s, o);
  const auto t = h5_read_doubles(path, "/analysis/flux/time");
  const auto q = h5_read_doubles(path, "/analysis/flux/value");
  const auto pos = h5_read_doubles(path, "/particles/bubbles/position/value");
  const auto ft = h5_read_doubles(path, "/particles/bubbles/position/time");
  const auto R = h5_read_doubles(path, "/particles/bubbles/radius");
  const auto fixed = h5_read_doubles(path, "/particles/bubbles/fixed");
  const std::size_t nt = t.size(), nb = R.size();
  REQUIRE(nt == 1000);
  REQUIRE(ft.size() == 4);  // t = 0, 50, 100, 150
  const double Lx = s.Lx(), H = s.drive.H, h = 0.1;
  auto weight = [&](double x, double c1, double c2) {
    const double xp = (x - Lx * std::floor(x / Lx) - H) / (Lx - H);
    if (xp < c1 - h || xp > c2 + h) return 0.0;
    if (xp < c1 + h) return (xp - (c1 - h)) / (2 * h);
    if (xp > c2 - h) return 1.0 - (xp - (c2 - h)) / (2 * h);
    return 1.0;
  };
  auto M = [&](std::size_t frame, double c1, double c2) {
    double m = 0;
    for (std::size_t i = 0; i < nb; ++i)
      if (fixed[i] == 0) m += M_PI * R[i] * R[i] * weight(pos[(frame * nb + i) * 2], c1, c2);
    return m;
  };
  for (auto [a, b] : {std::pair<int, int>{0, 1}, {1, 2}, {0, 2}}) {
    double integral = 0;
    for (std::size_t k = 0; k < nt; ++k) integral += (q[std::size_t(a) * nt + k] - q[std::size_t(b) * nt + k]) * 0.1;
    const double xs[3] = {0.2, 0.5, 0.8};
    const double dM = M(3, xs[a], xs[b]) - M(1, xs[a], xs[b]);
    // Total flux through a section over 100 tau is ~ 100 area units; the
    // identity holds to the sampling error of the sum.
    double through = 0;
    for (std::size_t k = 0; k < nt; ++k) through += q[std::size_t(a) * nt + k] * 0.1;
    INFO("sections " << a << "," << b << ": integral " << integral << ", area change " << dM << ", through " << through);
    CHECK(std::abs(integral - dM) < 1e-3 * through);  // measured: 2e-4
  }
  std::filesystem::remove(path);
}

TEST_CASE("plug-profile fit recovers the parameters of a synthetic profile") {
  const double Ly = 34.7, V = 0.8, A = 0.5, ell = 3.2;
  std::vector<double> y, v;
  for (int k = 0; k < 25; ++k) {
    const double yy = (k + 0.5) * Ly / 25;
    y.push_back(yy);
    v.push_back(V - A * (std::exp(-yy / ell) + std::exp(-(Ly - yy) / ell)));
  }
  v[0] = std::nan("");  // an empty bin is skipped
  const PlugFit f = fit_plug_profile(y, v, Ly);
  REQUIRE(f.ok);
  CHECK(f.V == doctest::Approx(V).epsilon(1e-6).scale(0));
  CHECK(f.A == doctest::Approx(A).epsilon(1e-5).scale(0));
  CHECK(f.ell == doctest::Approx(ell).epsilon(1e-5).scale(0));
  CHECK(f.r2 == doctest::Approx(1.0).epsilon(1e-9).scale(0));
}

TEST_CASE("steps grouped through Integrator::advance write the same file as one step() call per step") {
  // Cadences that do not divide one another, a transient that is not a
  // multiple of any, and snapshot times between steps, so that the groups
  // of quiet steps have many lengths; every dataset must be equal bit for
  // bit.
  Scene s = parse_scene_text(
      R"({"seed": 3, "geometry": {"N": 200, "aspect": 3},
          "forces": {"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {}, "viscous_extended": {},
                     "drive": {"F_d": 0.6}},
          "run": {"transient": 3.03, "measure": 10}, "output": {"observables_every": 7, "frames_every": 400},
          "analysis": {"velocity_profile": {"every": 13}, "centreline": {"every": 11}, "flux": {"every": 10},
                       "spectrum": {}, "contact_changes": {"every": 3}, "jam": {"every": 17, "stop": false},
                       "autocorrelation": {"every": 9, "max_lag": 2}, "contact_network": {"times": [4.005, 8.3]}}})",
      "grouped");
  const std::string a = tmp_h5("grouped"), b = tmp_h5("ungrouped");
  RunOptions o;
  o.overwrite = true;
  o.output = a;
  const RunSummary ra = run_scene(s, o);
  o.output = b;
  o.group_steps = false;
  const RunSummary rb = run_scene(s, o);
  CHECK(ra.steps == rb.steps);
  CHECK(ra.rebuilds == rb.rebuilds);
  long compared = 0;
  auto same = [&](const std::string& ds) {
    INFO(ds);
    const auto x = h5_read_doubles(a, ds), y = h5_read_doubles(b, ds);
    REQUIRE(x.size() == y.size());
    CHECK(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0);
    ++compared;
  };
  for (const char* g : {"position", "velocity", "force"})
    for (const char* f : {"value", "step"}) same(std::string("/particles/bubbles/") + g + "/" + f);
  for (const std::string& obs : h5_list(a, "/observables")) same("/observables/" + obs + "/value");
  for (const std::string& an : h5_list(a, "/analysis"))
    for (const std::string& ds : h5_list(a, "/analysis/" + an)) same("/analysis/" + an + "/" + ds);
  CHECK(compared > 30);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST_CASE("stress: one overlapping pair and one moving bubble, by hand") {
  // Bubbles R = 1 at (10, 5) and (11.5, 5.8) in a 40 x 20 periodic box
  // (no walls), the second moving at v = (0.3, 0): d = 1.7, delta = 0.3,
  // repulsion f = (F0/Rs) delta = 0.15 along n = (1.5, 0.8)/1.7, contact
  // viscosity -b dv. sigma_ab = (1/A) sum_pairs f_a r_b, A = 800;
  // kinetic m v_a v_b with m = 0.1.
  Scene s = fjt::scene_of(40, 20, {{10, 5, 1}, {11.5, 5.8, 1, 0.3, 0}}, R"({"repulsion": {}, "viscous": {}})",
                          R"("walls": false)");
  System sys = build_system(s);
  sys.mass = 0.1;
  AnalysisSpec spec;
  spec.stress = StressSpec{40, 20, 1};
  auto an = build_analyses(spec, AnalysisContext{40, 20, 0, 0.01, 1});
  an[0]->sample(1, 0.01, sys, nullptr);
  const std::string path = write_tmp("stress", an, sys);
  const auto sig = h5_read_doubles(path, "/analysis/stress/sigma");  // [part][xx, xy, yx, yy]
  REQUIRE(sig.size() == 16);
  const double f = 0.15, nx = 1.5 / 1.7, ny = 0.8 / 1.7, d = 1.7, A = 800;
  const double contact[4] = {f * nx * d * nx, f * nx * d * ny, f * ny * d * nx, f * ny * d * ny};
  const double viscous[4] = {-0.3 * 1.5, -0.3 * 0.8, 0, 0};
  const double kinetic[4] = {0.1 * 0.09, 0, 0, 0};
  for (int c = 0; c < 4; ++c) {
    CAPTURE(c);
    CHECK(sig[std::size_t(c)] == doctest::Approx(contact[c] / A).epsilon(1e-12).scale(0));
    CHECK(sig[std::size_t(4 + c)] == 0.0);  // no attraction term
    CHECK(sig[std::size_t(8 + c)] == doctest::Approx(viscous[c] / A).epsilon(1e-12).scale(1e-15));
    CHECK(sig[std::size_t(12 + c)] == doctest::Approx(kinetic[c] / A).epsilon(1e-12).scale(1e-15));
  }
  CHECK(std::stod(h5_read_attr(path, "/analysis/stress", "pressure")) ==
        doctest::Approx(0.5 * (contact[0] + contact[3] + viscous[0] + kinetic[0]) / A).epsilon(1e-9).scale(0));
  // Across the channel (bins of 0.5): the segment y = 5 .. 5.8 lies 0.5 in
  // bin 10 and 0.3 in bin 11: sigma_xy = W_xy (0.5/0.8) / (Lx h) and
  // W_xy (0.3/0.8) / (Lx h), h = 0.5. The kinetic part sits in y = 5.8's bin.
  const auto sy = h5_read_doubles(path, "/analysis/stress/sigma_y");  // [part][bin][comp]
  REQUIRE(sy.size() == 4 * 40 * 4);
  auto at = [&](int part, int bin, int comp) { return sy[std::size_t((part * 40 + bin) * 4 + comp)]; };
  CHECK(at(0, 10, 1) == doctest::Approx(contact[1] * 0.625 / 20).epsilon(1e-12).scale(0));
  CHECK(at(0, 11, 1) == doctest::Approx(contact[1] * 0.375 / 20).epsilon(1e-12).scale(0));
  CHECK(at(0, 9, 1) == 0.0);
  CHECK(at(0, 12, 1) == 0.0);
  CHECK(at(3, 11, 0) == doctest::Approx(kinetic[0] / 20).epsilon(1e-12).scale(0));
  // The y-profile integrates to the total: sum_b sigma_b (Lx h) = sigma A.
  double sum = 0;
  for (int b = 0; b < 40; ++b) sum += at(2, b, 1) * 20;
  CHECK(sum == doctest::Approx(viscous[1]).epsilon(1e-12).scale(0));
  std::filesystem::remove(path);
}

TEST_CASE("stress in a periodic box: a pair across y = Ly, by hand, split over the boundary") {
  // The pair of the test above moved so that it straddles y = 20 of a
  // 40 x 20 box periodic in y: (10, 19.6) and (11.5, 0.4) are 0.8 apart
  // in y by the minimum image, so the virial totals are those above, and
  // the segment y = 19.6 .. 20.4 lies 0.4 in the top bin (39) and 0.4 in
  // bin 0 (the part past Ly wrapped): half of W_xy / (Lx h) in each.
  Scene s = fjt::scene_of(40, 20, {{10, 19.6, 1}, {11.5, 0.4, 1}}, R"({"repulsion": {}})",
                          R"("domain": {"kind": "periodic_box"})");
  System sys = build_system(s);
  AnalysisSpec spec;
  spec.stress = StressSpec{40, 20, 1};
  auto an = build_analyses(spec, AnalysisContext{40, 20, 0, 0.01, 1});
  an[0]->sample(1, 0.01, sys, nullptr);
  const std::string path = write_tmp("stress_periodic", an, sys);
  const auto sig = h5_read_doubles(path, "/analysis/stress/sigma");
  const double f = 0.15, nx = 1.5 / 1.7, ny = 0.8 / 1.7, d = 1.7, A = 800;
  const double contact[4] = {f * nx * d * nx, f * nx * d * ny, f * ny * d * nx, f * ny * d * ny};
  for (int c = 0; c < 4; ++c) CHECK(sig[std::size_t(c)] == doctest::Approx(contact[c] / A).epsilon(1e-12).scale(0));
  const auto sy = h5_read_doubles(path, "/analysis/stress/sigma_y");
  auto at = [&](int part, int bin, int comp) { return sy[std::size_t((part * 40 + bin) * 4 + comp)]; };
  CHECK(at(0, 39, 1) == doctest::Approx(contact[1] * 0.5 / 20).epsilon(1e-12).scale(0));
  CHECK(at(0, 0, 1) == doctest::Approx(contact[1] * 0.5 / 20).epsilon(1e-12).scale(0));
  double sum = 0;
  for (int b = 0; b < 40; ++b) sum += at(0, b, 3) * 20;
  CHECK(sum == doctest::Approx(contact[3]).epsilon(1e-12).scale(0));
  // No walls: no wall stresses are written.
  CHECK(h5_read_attr(path, "/analysis/stress", "wall_shear_top").empty());
  CHECK_FALSE(h5_read_attr(path, "/analysis/stress", "pressure").empty());
  std::filesystem::remove(path);
}

TEST_CASE("stress of a uniformly compressed triangular lattice: p = sqrt(3) f / a, isotropic, the same across every plane") {
  // 8 x 6 bubbles of R = 1 at spacing a = 1.8 fill a periodic box of
  // 14.4 x 6 a sqrt(3)/2; each has six neighbours overlapping by 2 - a =
  // 0.2 (force f = k_r delta = 0.1, k_r = F0/2), second neighbours are
  // a sqrt(3) > 2 apart. Summing f a n n over the 3 N pairs (directions 0,
  // 60, 120 degrees: sum of cos^2 = sum of sin^2 = 3/2) over the area
  // N a^2 sqrt(3)/2 gives sigma_xx = sigma_yy = sqrt(3) f / a, sigma_xy = 0.
  // Every horizontal plane between two rows is crossed by two bonds per
  // bubble of a row, y-force 2 n_x f sin 60: each y-bin's sigma_yy is the
  // same p (Irving-Kirkwood), whatever the bins.
  const double a = 1.8;
  const fjt::Lattice lat = fjt::triangular_lattice(8, 6, a);
  const double Lx = lat.Lx, Ly = lat.Ly;
  System sys = build_system(lat.s);
  AnalysisSpec spec;
  spec.stress = StressSpec{7, 4, 1};
  auto an = build_analyses(spec, AnalysisContext{Lx, Ly, 0, 0.01, 1});
  an[0]->sample(1, 0.01, sys, nullptr);
  const std::string path = write_tmp("stress_lattice", an, sys);
  const auto sig = h5_read_doubles(path, "/analysis/stress/sigma");
  const double p = std::sqrt(3.0) * 0.1 / a;
  CHECK(sig[0] == doctest::Approx(p).epsilon(1e-12).scale(0));
  CHECK(std::abs(sig[1]) < 1e-14);
  CHECK(std::abs(sig[2]) < 1e-14);
  CHECK(sig[3] == doctest::Approx(p).epsilon(1e-12).scale(0));
  CHECK(std::stod(h5_read_attr(path, "/analysis/stress", "pressure")) == doctest::Approx(p).epsilon(1e-9).scale(0));
  const auto sy = h5_read_doubles(path, "/analysis/stress/sigma_y");
  for (int b = 0; b < 7; ++b) {
    CAPTURE(b);
    CHECK(sy[std::size_t(b * 4 + 3)] == doctest::Approx(p).epsilon(1e-12).scale(0));  // contact part, yy
    CHECK(std::abs(sy[std::size_t(b * 4 + 1)]) < 1e-14);                     // xy
  }
  std::filesystem::remove(path);
}

TEST_CASE("contact number: a hand-built packing with rattlers, one of them found only by iterating") {
  // M0 touches four fixed bubbles (z = 4: not a rattler). M2 touches two
  // fixed bubbles and M3 (z = 3), M3 only M2 (z = 1): M3 is a rattler, and
  // without it M2 has 2 contacts, so it is one too. M4 and M5 overlap by
  // 1e-12, a minimiser's leftover below min_overlap (1e-9 (R_i + R_j)):
  // no contact, two rattlers. Z over the 5 mobile bubbles: (4 + 3 + 1 + 0
  // + 0)/5; Z of the one non-rattler: 4.
  const double o = 1.9;  // centre distance of touching unit bubbles overlapping by 0.1
  Scene s = fjt::scene_of(60, 20,
                          {{10, 10, 1.0}, {30, 10, 1.0}, {30 + o, 10, 1.0}, {45, 10, 1.0}, {47 - 1e-12, 10, 1.0},
                           {10 - o, 10, 1.0, 0, 0, true}, {10 + o, 10, 1.0, 0, 0, true}, {10, 10 - o, 1.0, 0, 0, true},
                           {10, 10 + o, 1.0, 0, 0, true}, {30 - o, 10, 1.0, 0, 0, true}, {30, 10 + o, 1.0, 0, 0, true}},
                          R"({"repulsion": {}})");
  System sys = build_system(s);
  const ContactCount c = count_contacts(sys, 1e-9);
  CHECK(c.contacts == 4 + 3 + 0);
  CHECK(c.Z == doctest::Approx(8.0 / 5.0).epsilon(1e-15).scale(0));
  CHECK(c.rattlers == 4);
  CHECK(c.non_rattlers == 1);
  CHECK(c.Z_nonrattler == 4.0);
  // Counting every overlap (threshold 0) makes M4-M5 a contact: still rattlers.
  const ContactCount all = count_contacts(sys, 0.0);
  CHECK(all.contacts == 8);
  CHECK(all.rattlers == 4);
  // Through the analysis: one sample at the end of a run that took none.
  AnalysisSpec spec;
  spec.contact_number = ContactNumberSpec{};
  auto an = build_analyses(spec, AnalysisContext{60, 20, 4, 0.01, 10});
  an[0]->finish(0, 0.0, sys);
  const std::string path = write_tmp("contact_number", an, sys);
  CHECK(h5_read_doubles(path, "/analysis/contact_number/Z_nonrattler") == std::vector<double>{4.0});
  CHECK(h5_read_attr(path, "/analysis/contact_number", "rattlers") == "4");
  CHECK(h5_read_attr(path, "/analysis/contact_number", "sampled_at_end") == "1");
  std::filesystem::remove(path);
}

TEST_CASE("msd and H5MD image: bubbles moving ballistically across both periodic boundaries") {
  // Three free bubbles (no force term) in a 20 x 20 periodic box, each at
  // its own constant velocity; in 10 tau the fastest crosses x's boundary
  // and every one crosses y's. The displacement over a lag t is v t
  // exactly, so MSD(t) = <|v|^2> t^2 (drift kept), <|v - <v>|^2> t^2 (drift
  // removed), and alpha_2 = <|v|^4> / (2 <|v|^2>^2) - 1 with the drift
  // kept. Positions are summed step by step: 1e-9 relative covers the
  // rounding of 1000 additions.
  const double v[3][2] = {{3.0, -2.0}, {-1.5, 2.5}, {0.7, 3.4}};
  const std::string common = R"("domain": {"kind": "periodic_box"}, "dynamics": {"mass": 1, "dt": 0.01},
      "stability": {"v_max": 100}, "run": {"transient": 0, "measure": 10}, "output": {"frames_every": 100, "observables_every": 10})";
  for (const std::string drift : {"kept", "removed"}) {
    CAPTURE(drift);
    Scene s = fjt::scene_of(20, 20, {{5, 5, 0.5, v[0][0], v[0][1]}, {12, 6, 0.5, v[1][0], v[1][1]}, {8, 14, 0.5, v[2][0], v[2][1]}},
                            "{}", common + R"(, "analysis": {"msd": {"every": 5, "max_lag": 8, "drift": ")" + drift + R"("}})");
    const std::string path = tmp_h5("msd_" + drift);
    RunOptions o;
    o.output = path;
    o.overwrite = true;
    run_scene(s, o);
    double mvx = 0, mvy = 0;
    for (const auto& u : v) { mvx += u[0] / 3; mvy += u[1] / 3; }
    double v2 = 0, v4 = 0, v2x = 0;
    for (const auto& u : v) {
      const double ux = drift == "kept" ? u[0] : u[0] - mvx, uy = drift == "kept" ? u[1] : u[1] - mvy;
      v2 += (ux * ux + uy * uy) / 3;
      v4 += (ux * ux + uy * uy) * (ux * ux + uy * uy) / 3;
      v2x += ux * ux / 3;
    }
    const auto lag = h5_read_doubles(path, "/analysis/msd/lag");
    const auto msd = h5_read_doubles(path, "/analysis/msd/msd");
    const auto msdx = h5_read_doubles(path, "/analysis/msd/msd_x");
    const auto ngp = h5_read_doubles(path, "/analysis/msd/non_gaussian");
    REQUIRE(lag.size() > 10);
    CHECK(lag.front() == doctest::Approx(0.05).epsilon(1e-12).scale(0));
    CHECK(lag.back() == doctest::Approx(8.0).epsilon(1e-12).scale(0));
    for (std::size_t k = 0; k < lag.size(); ++k) {
      CAPTURE(lag[k]);
      CHECK(msd[k] == doctest::Approx(v2 * lag[k] * lag[k]).epsilon(1e-9).scale(0));
      CHECK(msdx[k] == doctest::Approx(v2x * lag[k] * lag[k]).epsilon(1e-9).scale(0));
      CHECK(ngp[k] == doctest::Approx(v4 / (2 * v2 * v2) - 1).epsilon(1e-7).scale(0));
    }
    // position + image * edges is the unwrapped path x0 + v t, and the
    // stored positions stay within a skin of the box.
    const auto pos = h5_read_doubles(path, "/particles/bubbles/position/value");
    const auto img = h5_read_doubles(path, "/particles/bubbles/image/value");
    const auto t = h5_read_doubles(path, "/particles/bubbles/position/time");
    const double x0[3][2] = {{5, 5}, {12, 6}, {8, 14}};
    const std::size_t last = t.size() - 1;
    bool crossed_x = false, crossed_y = false;
    for (std::size_t i = 0; i < 3; ++i) {
      const double ux = pos[(last * 3 + i) * 2] + 20 * img[(last * 3 + i) * 2];
      const double uy = pos[(last * 3 + i) * 2 + 1] + 20 * img[(last * 3 + i) * 2 + 1];
      CHECK(ux == doctest::Approx(x0[i][0] + v[i][0] * t[last]).epsilon(1e-9).scale(0));
      CHECK(uy == doctest::Approx(x0[i][1] + v[i][1] * t[last]).epsilon(1e-9).scale(0));
      crossed_x = crossed_x || img[(last * 3 + i) * 2] != 0;
      crossed_y = crossed_y || img[(last * 3 + i) * 2 + 1] != 0;
    }
    CHECK(crossed_x);
    CHECK(crossed_y);
    std::filesystem::remove(path);
  }
}
