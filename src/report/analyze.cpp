// `foamjam analyze FILE`: status, what was simulated, observables over the
// measured window, and each analysis's headline numbers.
#include "foamjam/report/analyze.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string_view>

#include "foamjam/analysis/fits.hpp"
#include "foamjam/analysis/signal.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/error.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/sim/unjam.hpp"
#include "report/hopper_across.hpp"
#include "report/jamming_across.hpp"

namespace foamjam {
namespace {

// Mean and sample standard deviation of the finite values from `from` on
// (sd NaN below two of them); n their count.
void mean_of(const std::vector<double>& v, std::size_t from, double& m, double& sd, std::size_t& count) {
  double s = 0, q = 0, n = 0;
  for (std::size_t k = from; k < v.size(); ++k) if (std::isfinite(v[k])) { s += v[k]; n += 1; }
  m = n > 0 ? s / n : NAN;
  for (std::size_t k = from; k < v.size(); ++k) if (std::isfinite(v[k])) q += (v[k] - m) * (v[k] - m);
  sd = n > 1 ? std::sqrt(q / (n - 1)) : NAN;
  count = std::size_t(n);
}

// A standard deviation as printed: "-" where there is none (one sample).
std::string sd_text(double sd, const char* fmt = "%.3g") {
  if (!std::isfinite(sd)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, fmt, sd);
  return b;
}

// One CSV record per line (the summary's cells hold no newline); a quoted
// cell may hold commas and doubled quotes.
std::vector<std::string> csv_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool q = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (q && c == '"' && k + 1 < line.size() && line[k + 1] == '"') { cell += '"'; ++k; }
    else if (c == '"') q = !q;
    else if (c == ',' && !q) { cells.push_back(cell); cell.clear(); }
    else cell += c;
  }
  cells.push_back(cell);
  return cells;
}

}  // namespace

std::string table_cell(const std::string& v) {
  if (v.empty()) return "-";
  const bool integer = v.find_first_not_of("0123456789", v[0] == '-' ? 1 : 0) == std::string::npos && v != "-";
  if (integer) return v;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (end != v.c_str() + v.size() || !std::isfinite(x)) return v;
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

std::string summary_table(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(csv_cells(line));
  if (rows.empty()) return "";
  // The columns printed: every one but the error (printed after the table)
  // that has a value in some row.
  const std::vector<std::string>& head = rows[0];
  std::vector<std::size_t> cols;
  for (std::size_t k = 0; k < head.size(); ++k) {
    if (head[k] == "error") continue;
    bool any = false;
    for (std::size_t r = 1; r < rows.size() && !any; ++r) any = k < rows[r].size() && !rows[r][k].empty();
    if (any || rows.size() == 1) cols.push_back(k);
  }
  std::vector<std::vector<std::string>> shown;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::vector<std::string> s;
    for (std::size_t k : cols) {
      const std::string v = k < rows[r].size() ? rows[r][k] : "";
      s.push_back(r == 0 ? v : table_cell(v));
    }
    shown.push_back(std::move(s));
  }
  std::vector<std::size_t> w(cols.size(), 0);
  for (const auto& s : shown)
    for (std::size_t k = 0; k < s.size(); ++k) w[k] = std::max(w[k], s[k].size());
  std::string out;
  for (const auto& s : shown) {
    out += ' ';
    for (std::size_t k = 0; k < s.size(); ++k) {
      out += ' ';
      out += s[k];
      if (k + 1 < s.size()) out.append(w[k] - s[k].size(), ' ');
    }
    out += '\n';
  }
  return out;
}

namespace {

// What was simulated: bubbles, box, terms, integrator, steps done.
void print_run_header(const std::string& path, const Scene& s) {
  const auto radius = h5_read_doubles(path, "/particles/bubbles/radius");
  const auto fixed = h5_read_doubles(path, "/particles/bubbles/fixed");
  std::size_t nf = 0;
  for (double f : fixed) nf += f != 0;
  std::printf("  bubbles: %zu mobile, %zu fixed; box %.6g x %.6g; seed %llu\n", radius.size() - nf, nf, s.Lx(),
              s.Ly(), (unsigned long long)s.seed);
  std::printf("  terms: %s", terms_of(s).c_str());
  std::printf("\n  %s, dt = %g, mass = %g", s.dynamics.integrator.name(), s.dynamics.dt, s.dynamics.mass);
  const std::string done = h5_read_attr(path, "/parameters", "steps_done");
  if (!done.empty()) std::printf("; steps done: %s of %ld", done.c_str(), s.total_steps());
  std::printf("\n");
}

// Each observable's mean and standard deviation over the measured window.
void print_observables(const std::string& path, const Scene& s) {
  if (!h5_exists(path, "/observables/kinetic_energy/time")) return;
  const auto t = h5_read_doubles(path, "/observables/kinetic_energy/time");
  std::size_t from = 0;
  while (from < t.size() && t[from] <= s.run.transient) ++from;
  std::printf("  observables over the measured window (t > %g, %zu samples): mean (std)\n", s.run.transient,
              t.size() - from);
  for (const auto& name : h5_list(path, "/observables")) {
    double m, sd;
    std::size_t n;
    mean_of(h5_read_doubles(path, "/observables/" + name + "/value"), from, m, sd, n);
    std::printf("    %-20s %12.6g (%s)%s\n", name.c_str(), m, sd_text(sd).c_str(), n == 1 ? "  n = 1" : "");
  }
}

}  // namespace

int analyze_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError("file", "\"" + path + "\"", "does not exist");
  const std::string status = h5_read_root_attr(path, "foamjam_status");
  if (status.empty() || !h5_exists(path, "/parameters/scene"))
    throw InputError("file", "\"" + path + "\"", "is not a foamjam output (no foamjam_status or /parameters/scene)");
  const Scene s = parse_stored_scene_text(h5_read_string(path, "/parameters/scene"), path + ":/parameters/scene");
  std::printf("%s: %s\n", path.c_str(), status.c_str());
  const std::string err = h5_read_root_attr(path, "foamjam_error");
  if (!err.empty()) std::printf("  error: %s\n", err.c_str());
  print_run_header(path, s);
  // The groups beside /analysis (the drive's, the obstacle's) print their
  // own heading, in the forms' order; each analysis under its name.
  for (const StoredForm* f : stored_forms())
    if (f->summary && std::string_view(f->group).rfind("/analysis/", 0) != 0 && h5_exists(path, f->group))
      f->summary(StoredGroup(path, f->group), s);
  print_observables(path, s);
  for (const auto& a : h5_list(path, "/analysis")) {
    std::printf("  analysis %s\n", a.c_str());
    const StoredForm* f = stored_form("/analysis/" + a);
    if (f && f->summary) f->summary(StoredGroup(path, f->group), s);
  }
  return 0;
}

namespace {

struct Across {
  struct U { double alpha; double F_u; std::uint64_t seed; };
  struct Rn { double alpha, F_d, v, fl; std::uint64_t seed; };
  bool per_seed = false;  // the collapse divides by the same seed's F_d^u (else the seed mean)
  void print_flow_curve() const;
  struct Sh { double alpha, U, rate, stress, err; };
  std::vector<U> unj;
  std::vector<Rn> runs;
  std::vector<Sh> shear, bulk;  // sheared walls (U: wall speed), Lees-Edwards (U: the imposed rate)
  report_detail::JammingAcross jamming;
  report_detail::HopperAcross hopper;
  // One run's results: the file's root (prefix "") or a sweep job's group.
  void collect(const std::string& path, const std::string& prefix) {
    if (!h5_exists(path, prefix + "/parameters/scene")) return;
    const Scene s = parse_stored_scene_text(h5_read_string(path, prefix + "/parameters/scene"), path);
    const double alpha = s.forces.attraction.on ? s.forces.attraction.alpha : 0.0;
    jamming.collect(path, prefix, s);
    hopper.collect(path, prefix, s);
    if (h5_exists(path, prefix + "/analysis/unjamming")) {
      const std::string F = h5_read_attr(path, prefix + "/analysis/unjamming", "F_u");
      if (!F.empty() && std::stod(F) > 0) unj.push_back({alpha, std::stod(F), s.seed});
    }
    if (h5_exists(path, prefix + "/analysis/shear")) {
      auto at = [&](const char* k) { const std::string v = h5_read_attr(path, prefix + "/analysis/shear", k); return v.empty() ? NAN : std::stod(v); };
      shear.push_back({alpha, at("wall_speed"), at("shear_rate"), at("shear_stress"), at("shear_stress_err")});
    }
    if (h5_exists(path, prefix + "/analysis/bulk_shear")) {
      auto at = [&](const char* k) { const std::string v = h5_read_attr(path, prefix + "/analysis/bulk_shear", k); return v.empty() ? NAN : std::stod(v); };
      bulk.push_back({alpha, at("shear_rate"), at("shear_rate"), at("shear_stress"), at("shear_stress_err")});
    }
    if (h5_exists(path, prefix + "/analysis/centreline/mean") && s.drive.on) {
      const auto m = h5_read_doubles(path, prefix + "/analysis/centreline/mean");
      const auto f = h5_read_doubles(path, prefix + "/analysis/centreline/fluctuation");
      runs.push_back({alpha, s.drive.F_d, m[m.size() / 2], f[f.size() / 2], s.seed});
    }
  }
  void print() const {
    print_flow_curve();
    jamming.print();
    hopper.print();
    std::map<double, std::vector<double>> by_alpha;
    for (const auto& u : unj) by_alpha[u.alpha].push_back(u.F_u);
    if (!by_alpha.empty()) {
      std::printf("across runs: unjamming force against alpha (std/mean: sample standard deviation over the seeds / mean; "
                  "range/mean: (max - min) / mean)\n  %8s %6s %12s %10s %11s\n",
                  "alpha", "seeds", "mean F_d^u", "std/mean", "range/mean");
      std::vector<double> xs, ys;
      for (const auto& [a, v] : by_alpha) {
        double m = 0, lo = v[0], hi = v[0];
        for (double x : v) { m += x; lo = std::min(lo, x); hi = std::max(hi, x); }
        m /= double(v.size());
        double q = 0;
        for (double x : v) q += (x - m) * (x - m);
        const double sd = v.size() > 1 ? std::sqrt(q / double(v.size() - 1)) : NAN;
        std::printf("  %8g %6zu %12.6g %10s %10.2f%%\n", a, v.size(), m, (sd_text(100 * sd / m, "%.2f") + (std::isfinite(sd) ? "%" : "")).c_str(),
                    100 * (hi - lo) / m);
        for (double x : v) { xs.push_back(a); ys.push_back(x); }
      }
      if (by_alpha.size() >= 2) {
        const LineFit f = fit_line(xs, ys);
        std::printf("  fit: F_d^u = %.6g alpha + %.6g  (R^2 = %.4f, %zu runs)\n", f.slope, f.intercept, f.r2, xs.size());
      }
    }
    if (!runs.empty() && !by_alpha.empty()) {
      std::printf("across runs: centreline velocity (middle x') against F_d / F_d^u (F_d^u: %s)\n  %8s %6s %8s %10s %12s %10s\n",
                  per_seed ? "the same seed's" : "the mean over the seeds", "alpha", "seed", "F_d", "F_d/F_d^u",
                  "v_centre", "std/mean");
      for (const auto& r : runs) {
        auto it = by_alpha.find(r.alpha);
        if (it == by_alpha.end()) continue;
        double m = 0;
        if (per_seed) {
          for (const auto& u : unj) if (u.alpha == r.alpha && u.seed == r.seed) m = u.F_u;
          if (!(m > 0)) continue;  // no F_d^u for this seed
        } else {
          for (double x : it->second) m += x;
          m /= double(it->second.size());
        }
        std::printf("  %8g %6llu %8g %10.4g %12.6g %10.4g\n", r.alpha, (unsigned long long)r.seed, r.F_d, r.F_d / m, r.v, r.fl);
      }
    }
  }
};

// The flow curves per alpha: the seed mean of the shear stress against
// the shear rate at each wall speed U (sheared walls: the wall shear
// stress against the bulk shear rate) or imposed rate (Lees-Edwards: the
// virial shear stress), and the Herschel-Bulkley fit over the runs
// (fit_herschel_bulkley) with bootstrap errors; with both, the fits side
// by side.
namespace {
constexpr int kHBResamples = 400;
std::map<double, HBFit> print_curve(const std::vector<Across::Sh>& runs, const char* title, const char* key) {
  std::map<double, HBFit> fits;
  if (runs.empty()) return fits;
  std::map<double, std::map<double, std::vector<const Across::Sh*>>> by;
  for (const auto& r : runs) by[r.alpha][r.U].push_back(&r);
  std::printf("across runs: %s\n  %8s %10s %6s %12s %12s %12s\n", title, "alpha", key, "seeds", "gamma_dot", "sigma", "sigma_err");
  for (const auto& [a, byU] : by) {
    std::vector<double> g, sg;
    for (const auto& [speed, rs] : byU) {
      double mg = 0, ms = 0, e2 = 0;
      for (const auto* r : rs) { mg += r->rate / double(rs.size()); ms += r->stress / double(rs.size()); e2 += r->err * r->err; }
      const double err = std::sqrt(e2) / double(rs.size());
      std::printf("  %8g %10g %6zu %12.6g %12.6g %12.4g\n", a, speed, rs.size(), mg, ms, err);
      for (const auto* r : rs) { g.push_back(r->rate); sg.push_back(r->stress); }
    }
    const HBFit f = fit_herschel_bulkley(g, sg, kHBResamples);
    if (f.ok) {
      std::printf("  alpha %g: Herschel-Bulkley sigma = sigma_y + K gamma_dot^n: sigma_y = %.4g +- %.2g, K = %.4g +- %.2g, "
                  "n = %.3f +- %.3f (R^2 = %.4f, %zu runs; errors: sd of %d bootstrap fits over the runs)\n",
                  a, f.sigma_y, f.sigma_y_err, f.K, f.K_err, f.n, f.n_err, f.r2, g.size(), f.resamples);
      fits[a] = f;
    } else {
      std::printf("  alpha %g: fewer than 3 runs with a positive shear rate: no Herschel-Bulkley fit\n", a);
    }
  }
  return fits;
}
}  // namespace

void Across::print_flow_curve() const {
  const auto walls = print_curve(shear, "flow curve of the sheared walls (sigma: wall shear stress, seed mean; gamma_dot: bulk shear rate)", "U");
  const auto bulk_fits = print_curve(bulk, "flow curve without walls, Lees-Edwards (sigma: virial shear stress, seed mean; gamma_dot: imposed)", "rate");
  if (walls.empty() || bulk_fits.empty()) return;
  std::printf("across runs: Herschel-Bulkley with and without walls (walls / Lees-Edwards)\n  %8s %22s %22s %18s\n", "alpha",
              "sigma_y", "K", "n");
  for (const auto& [a, w] : walls) {
    const auto it = bulk_fits.find(a);
    if (it == bulk_fits.end()) continue;
    const HBFit& b = it->second;
    std::printf("  %8g %10.4g / %-10.4g %10.4g / %-10.4g %8.3f / %-8.3f\n", a, w.sigma_y, b.sigma_y, w.K, b.K, w.n, b.n);
  }
}

// A sweep file: status, the summary table, the across-run analyses.
int analyze_sweep(const std::string& path, Across& acc) {
  std::printf("%s: sweep, %s\n", path.c_str(), h5_read_root_attr(path, "foamjam_status").c_str());
  // A dataset (sweeps written before it was one kept it as an attribute).
  const std::string table = h5_exists(path, "/sweep/summary_csv") ? h5_read_string(path, "/sweep/summary_csv")
                                                                   : h5_read_attr(path, "/sweep", "summary_csv");
  std::fputs(summary_table(table).c_str(), stdout);
  for (const auto& j : h5_list(path, "/jobs")) {
    const std::string err = h5_read_attr(path, "/jobs/" + j, "foamjam_error");
    if (!err.empty()) std::printf("  %s failed: %s\n", j.c_str(), err.c_str());
    acc.collect(path, "/jobs/" + j);
  }
  return 0;
}

}  // namespace

int analyze_files(const std::vector<std::string>& paths, bool collapse_per_seed) {
  Across acc;
  acc.per_seed = collapse_per_seed;
  for (const auto& path : paths) {
    if (!std::filesystem::exists(path)) throw InputError("file", "\"" + path + "\"", "does not exist");
    if (h5_read_root_attr(path, "foamjam_kind") == "sweep") {
      analyze_sweep(path, acc);
      continue;
    }
    analyze_file(path);
    acc.collect(path, "");
  }
  acc.print();
  return 0;
}

int recompute_spectrum(const std::string& path, const std::string& observable, const std::string& window, bool csv) {
  if (h5_read_root_attr(path, "foamjam_status").empty())
    throw InputError("file", "\"" + path + "\"", "is not a foamjam output");
  if (window != "hann" && window != "none") throw InputError("--window", window, "expected hann or none");
  const std::string g = "/observables/" + observable;
  if (!h5_exists(path, g + "/value")) {
    std::string have;
    for (const auto& n : h5_list(path, "/observables")) have += (have.empty() ? "" : ", ") + n;
    throw InputError("--spectrum", observable, "not stored in " + path + "; stored: " + (have.empty() ? "none" : have));
  }
  const Scene s = parse_stored_scene_text(h5_read_string(path, "/parameters/scene"), path);
  const auto t = h5_read_doubles(path, g + "/time");
  const auto v = h5_read_doubles(path, g + "/value");
  std::vector<double> x;
  for (std::size_t k = 0; k < t.size(); ++k) if (t[k] > s.run.transient) x.push_back(v[k]);
  const double dts = s.dynamics.dt * double(s.output.observables_every);
  const Spectrum sp = power_spectrum(x, dts, window == "hann" ? Window::hann : Window::none);
  if (csv) {
    std::printf("frequency,power\n");
    for (std::size_t k = 0; k < sp.power.size(); ++k) std::printf("%.10g,%.10g\n", sp.frequency[k], sp.power[k]);
    return 0;
  }
  std::size_t kmax = 1;
  for (std::size_t k = 1; k < sp.power.size(); ++k) if (sp.power[k] > sp.power[kmax]) kmax = k;
  std::printf("%s: spectrum of %s over t > %g (%zu samples, %s window): peak at f = %.6g /tau, power %.6g\n",
              path.c_str(), observable.c_str(), s.run.transient, x.size(), window.c_str(),
              sp.power.size() > 1 ? sp.frequency[kmax] : 0.0, sp.power.size() > 1 ? sp.power[kmax] : 0.0);
  return 0;
}

}  // namespace foamjam
