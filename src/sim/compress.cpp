// The quasi-static protocols of sim/compress.hpp: box scaling, FIRE at
// each step, the O'Hern bisection, and the job's output.
#include "foamjam/sim/compress.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/sim/run.hpp"

namespace foamjam {
namespace {

double packing_fraction(const System& sys) {
  double a = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) a += M_PI * sys.p.radius[i] * sys.p.radius[i];
  return a / (sys.domain.Lx * sys.domain.Ly);
}

// The interaction's reach from a centre: a periodic box must be at least
// 2 of it wide and 3 of it high (build_system's minimum-image rule).
double reach(const System& sys) {
  double rmax = 0;
  for (double r : sys.p.radius) rmax = std::max(rmax, r);
  return 2 * rmax + sys.ff.params().range + sys.skin;
}

// The largest phi the box can be shrunk to (positions scaled with it)
// before its edges break the minimum-image rule.
double densest_phi(const System& sys) {
  const double c = reach(sys);
  const double f = std::max(2 * c / sys.domain.Lx, 3 * c / sys.domain.Ly);
  return packing_fraction(sys) / (f * f);
}

// Stretches the box by fx along x and fy along y, every centre with it
// (an affine map: the radii stay), and rebuilds the list.
void scale_box(System& sys, double fx, double fy) {
  Domain& d = sys.domain;
  d.Lx *= fx;
  d.Ly *= fy;
  d.inv_Lx = 1.0 / d.Lx;
  d.inv_Ly = 1.0 / d.Ly;
  for (std::size_t i = 0; i < sys.p.size(); ++i) {
    sys.p.x[i] *= fx;
    sys.p.y[i] *= fy;
  }
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
}

// To packing fraction phi, isotropically.
void set_packing_fraction(System& sys, double phi) {
  const double f = std::sqrt(packing_fraction(sys) / phi);
  scale_box(sys, f, f);
}

// The pure-shear modulus of a relaxed state: the box stretched by (1 + e)
// along x and shrunk by as much along y (its area kept), relaxed by FIRE,
// at +e and at -e. For the strain diag(e, -e) an isotropic solid answers
// tau_xx - tau_yy = 4 G e (tau = -sigma, tension positive), so
// G = [D(+e) - D(-e)] / (8 e) with D = sigma_yy - sigma_xx; the two signs
// cancel the second order. Adds its FIRE iterations to k.
// The simple-shear modulus: every centre moved by x += g (y - Ly/2) and
// the images across y shifted by g Ly (Lees-Edwards images at rest: the
// periodic box sheared as a whole), relaxed, at g = +e and -e. An
// isotropic solid answers tau_xy = G g (tau = -sigma), so G =
// [sigma_xy(-e) - sigma_xy(+e)] / (2 e).
void shear_box(System& sys, double g) {
  Domain& d = sys.domain;
  d.lees_edwards = true;
  d.le_rate = d.le_U = 0;
  d.le_offset = g * d.Ly - d.Lx * std::floor(g * d.Ly / d.Lx);
  for (std::size_t i = 0; i < sys.p.size(); ++i) sys.p.x[i] += g * (sys.p.y[i] - d.mid_y());
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
}

void measure_shear_modulus(const System& sys, const Scene& s, double e, bool simple, CompressStep& k, long& unconverged) {
  double D[2];
  for (int sgn = 0; sgn < 2; ++sgn) {
    System t = sys;
    if (simple) {
      shear_box(t, sgn == 0 ? e : -e);
    } else {
      const double f = sgn == 0 ? 1 + e : 1 / (1 + e);
      scale_box(t, f, 1 / f);
    }
    const MinimizeResult m = minimize_fire(t, s.prepare.tolerance, s.prepare.max_iterations);
    k.iterations += m.iterations;
    if (!m.converged) { k.converged = false; ++unconverged; }
    const StaticStress st = conservative_stress(t);
    D[sgn] = simple ? -st.xy : st.yy - st.xx;
  }
  // Pure shear: ln(1 + e) and ln(1 / (1 + e)) are the true strains, +-ln(1 + e).
  k.G = simple ? (D[0] - D[1]) / (2 * e) : (D[0] - D[1]) / (8 * std::log1p(e));
}

// Minimises the state and measures it.
struct Relaxer {
  const Scene& s;
  double min_overlap;
  double shear_strain;  // 0: G not measured
  bool simple_shear;    // G in simple shear (else pure shear)
  CompressResult& r;

  CompressStep operator()(System& sys, CompressStage stage) const {
    const MinimizeResult m = minimize_fire(sys, s.prepare.tolerance, s.prepare.max_iterations);
    const PairSums e = sys.compute_forces_masked(sys.ff.params().mask & kConservativeTerms, false, true);
    const StaticStress st = conservative_stress(sys);
    const ContactCount c = count_contacts(sys, min_overlap);
    CompressStep k;
    k.stage = stage;
    k.phi = packing_fraction(sys);
    k.sigma_xx = st.xx;
    k.sigma_xy = st.xy;
    k.sigma_yy = st.yy;
    k.pressure = st.pressure();
    k.energy = (e.elastic + e.attractive - e.well) / double(std::max<std::size_t>(1, sys.p.n_mobile));
    k.Z = c.Z;
    k.Z_nonrattler = c.Z_nonrattler;
    k.contacts = c.contacts;
    k.rattlers = c.rattlers;
    k.non_rattlers = c.non_rattlers;
    k.nonrattler_contacts = c.nonrattler_contacts;
    k.iterations = m.iterations;
    k.converged = m.converged;
    k.max_force = m.max_force;
    if (!m.converged) ++r.unconverged;
    if (shear_strain > 0 && (stage == CompressStage::step || stage == CompressStage::above))
      measure_shear_modulus(sys, s, shear_strain, simple_shear, k, r.unconverged);
    r.steps.push_back(k);
    return k;
  }
};

// The phi of step k = 1..n from a to b: linear, or geometric in phi - ref.
double step_phi(const CompressOptions& o, double a, double b, long k) {
  const double t = double(k) / double(o.points);
  if (o.spacing.index == 0) return a + (b - a) * t;
  return o.phi_ref + (a - o.phi_ref) * std::pow((b - o.phi_ref) / (a - o.phi_ref), t);
}

void run_steps(System& sys, const CompressOptions& o, const Relaxer& relax) {
  const double a = packing_fraction(sys);
  for (long k = 1; k <= o.points; ++k) {
    set_packing_fraction(sys, step_phi(o, a, o.phi_end, k));
    relax(sys, CompressStage::step);
  }
}

// The O'Hern bisection from the relaxed packing `start` (its record
// `first`), then the steps above phi_c. One packing moves: compressed by
// h while unjammed, decompressed by h while jammed, h halved at every
// change of direction; it ends at a change of direction after a move of
// h <= phi_tol, so the last two states (one jammed, one unjammed) are one
// move of one packing apart and the jammed one is barely jammed (its
// pressure is of the order of the threshold).
void run_bisection(System& start, const CompressStep& first, const CompressOptions& o, const Relaxer& relax) {
  CompressResult& r = relax.r;
  auto jammed = [&](const CompressStep& k) { return k.pressure > o.p_threshold; };
  System& x = start;
  System last = x;  // the state before the last move
  CompressStep at = first, before = first;
  double phi = first.phi, h = o.phi_step;
  bool up = !jammed(first), switched = false;
  for (;;) {
    const double target = up ? phi + h : phi - h;
    if (target > o.phi_max) { r.stopped = "not jammed up to phi_max = " + fmt_num(o.phi_max, 6); return; }
    if (target < 0.05) { r.stopped = "still jammed at phi = " + fmt_num(phi, 6) + " decompressing"; return; }
    last = x;
    before = at;
    set_packing_fraction(x, target);
    at = relax(x, switched ? CompressStage::bisect : CompressStage::bracket);
    phi = target;
    if (jammed(at) != up) continue;  // no change of direction
    if (h <= o.phi_tol) break;       // the last move crossed, and it was small enough
    switched = true;
    up = !up;
    h *= 0.5;
  }
  // x and last straddle the threshold, h apart.
  const bool x_jammed = jammed(at);
  if (!x_jammed) std::swap(x, last);  // x: the jammed one (the packing kept)
  r.bracketed = true;
  r.phi_hi = x_jammed ? phi : (up ? phi - h : phi + h);
  r.phi_lo = x_jammed ? (up ? phi - h : phi + h) : phi;
  r.phi_c = 0.5 * (r.phi_lo + r.phi_hi);
  r.jammed = x_jammed ? at : before;
  r.excess_contacts = r.jammed.nonrattler_contacts - (2 * (r.jammed.non_rattlers - 1) + 1);
  if (o.above_points == 0) return;
  System above = x;
  for (long k = 0; k < o.above_points; ++k) {
    const double t = o.above_points > 1 ? double(k) / double(o.above_points - 1) : 0.0;
    set_packing_fraction(above, r.phi_c + o.above_min * std::pow(o.above_max / o.above_min, t));
    relax(above, CompressStage::above);
  }
}

}  // namespace

void check_compress(const Scene& s, const CompressOptions& o) {
  check_fields("compress", o);
  if (!s.domain.is<PeriodicBoxDomain>())
    throw InputError("domain.kind", "\"" + std::string(s.domain.kind.name()) + "\"",
                     "a compress job scales a periodic box: expected \"periodic_box\"");
  if (s.drive.on)
    throw InputError("forces.drive", "present", "a compress job relaxes the packing without a drive: remove forces.drive");
  if (o.bisects() && !(o.above_min < o.above_max) && o.above_points > 1)
    throw InputError("compress.above_max", fmt_num(o.above_max), "expected more than above_min = " + fmt_num(o.above_min));
  const System sys = build_system(s);
  if (!(sys.ff.params().mask & kConservativeTerms))
    throw InputError("forces.repulsion", "absent", "a compress job minimises the conservative terms: add forces.repulsion");
  const double phi0 = packing_fraction(sys), top = densest_phi(sys);
  if (o.stepped() && o.spacing.index == 1 && !(o.phi_ref < std::min(o.phi_end, phi0)))
    throw InputError("compress.phi_ref", fmt_num(o.phi_ref),
                     "spacing \"log\" needs phi_ref below both ends, phi_end = " + fmt_num(o.phi_end) +
                         " and the packing's phi = " + fmt_num(phi0, 6));
  if (o.kind() == Protocol::compress && !(o.phi_end > phi0))
    throw InputError("compress.phi_end", fmt_num(o.phi_end), "compress: expected more than the packing's phi = " + fmt_num(phi0, 6));
  if (o.kind() == Protocol::decompress && !(o.phi_end < phi0))
    throw InputError("compress.phi_end", fmt_num(o.phi_end), "decompress: expected less than the packing's phi = " + fmt_num(phi0, 6));
  const double highest = o.stepped() ? std::max(phi0, o.phi_end) : std::max(phi0, o.phi_max + (o.above_points > 0 ? o.above_max : 0.0));
  if (highest > top)
    throw InputError(o.stepped() ? "compress.phi_end" : "compress.phi_max", fmt_num(o.stepped() ? o.phi_end : o.phi_max),
                     "at phi = " + fmt_num(highest, 6) + " the box (" + std::to_string(sys.p.n_mobile) +
                         " bubbles) would be narrower than the minimum image allows (phi <= " + fmt_num(top, 6) +
                         "); more bubbles make a bigger box");
}

void run_protocol(System& sys, const Scene& s, const CompressOptions& o, CompressResult& r) {
  const double min_overlap = s.analysis.contact_number ? s.analysis.contact_number->min_overlap : ContactNumberSpec{}.min_overlap;
  const Relaxer relax{s, min_overlap, o.shear_strain, o.simple_shear(), r};
  const CompressStep first = relax(sys, CompressStage::start);
  if (o.stepped()) run_steps(sys, o, relax);
  else run_bisection(sys, first, o, relax);
}

namespace {

// The recorded states under /analysis/compression, one entry per state.
void write_states(H5mdWriter& w, const std::vector<CompressStep>& st) {
  const std::size_t n = st.size();
  auto col = [&](const char* name, auto get, const char* unit) {
    std::vector<double> v(n);
    for (std::size_t k = 0; k < n; ++k) v[k] = double(get(st[k]));
    w.write_analysis("compression", name, v, {n}, unit);
  };
  col("stage", [](const CompressStep& k) { return int(k.stage); }, "0 start, 1 step, 2 bracket, 3 bisect, 4 above phi_c");
  col("phi", [](const CompressStep& k) { return k.phi; }, "1 (packing fraction)");
  col("pressure", [](const CompressStep& k) { return k.pressure; }, "F0/<R>");
  col("sigma_xx", [](const CompressStep& k) { return k.sigma_xx; }, "F0/<R> (compressive positive)");
  col("sigma_xy", [](const CompressStep& k) { return k.sigma_xy; }, "F0/<R>");
  col("sigma_yy", [](const CompressStep& k) { return k.sigma_yy; }, "F0/<R> (compressive positive)");
  col("energy", [](const CompressStep& k) { return k.energy; }, "F0 <R> per mobile bubble");
  col("Z", [](const CompressStep& k) { return k.Z; }, "1 (contacts per mobile bubble)");
  col("Z_nonrattler", [](const CompressStep& k) { return k.Z_nonrattler; }, "1 (contacts per non-rattler)");
  col("contacts", [](const CompressStep& k) { return k.contacts; }, "1 (pairs)");
  col("nonrattler_contacts", [](const CompressStep& k) { return k.nonrattler_contacts; }, "1 (pairs)");
  col("rattlers", [](const CompressStep& k) { return k.rattlers; }, "1 (bubbles)");
  col("iterations", [](const CompressStep& k) { return k.iterations; }, "1 (FIRE iterations)");
  col("converged", [](const CompressStep& k) { return k.converged ? 1 : 0; }, "1 = FIRE converged");
  col("max_force", [](const CompressStep& k) { return k.max_force; }, "F0");
  if (std::any_of(st.begin(), st.end(), [](const CompressStep& k) { return !std::isnan(k.G); }))
    col("G", [](const CompressStep& k) { return k.G; }, "F0/<R> (shear modulus, in the shear of the parameters' \"shear\"; NaN: not measured)");
}

void write_verdict(H5mdWriter& w, const CompressResult& r, const CompressOptions& o, const System& sys) {
  w.set_analysis_attr("compression", "protocol", o.protocol.name());
  w.set_analysis_attr("compression", "unconverged", double(r.unconverged));
  if (o.bisects()) {
    w.set_analysis_attr("compression", "bracketed", r.bracketed ? 1.0 : 0.0);
    w.set_analysis_attr("compression", "p_threshold", o.p_threshold);
    if (!r.stopped.empty()) w.set_analysis_attr("compression", "stopped", r.stopped);
    if (r.bracketed) {
      w.set_analysis_attr("compression", "phi_c", r.phi_c);
      w.set_analysis_attr("compression", "phi_lo", r.phi_lo);
      w.set_analysis_attr("compression", "phi_hi", r.phi_hi);
      w.set_analysis_attr("compression", "pressure_c", r.jammed.pressure);
      w.set_analysis_attr("compression", "Z_c", r.jammed.Z_nonrattler);
      w.set_analysis_attr("compression", "rattlers_c", double(r.jammed.rattlers));
      w.set_analysis_attr("compression", "non_rattlers_c", double(r.jammed.non_rattlers));
      w.set_analysis_attr("compression", "contacts_c", double(r.jammed.nonrattler_contacts));
      w.set_analysis_attr("compression", "excess_contacts", double(r.excess_contacts));
    }
  }
  // The packing kept: positions by id, its box.
  const auto& p = sys.p;
  std::vector<double> pos(2 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    pos[2 * p.id[i]] = sys.domain.wrap_x(p.x[i]);
    pos[2 * p.id[i] + 1] = sys.domain.wrap_y(p.y[i]);
  }
  w.write_analysis("compression", "packing_position", pos, {p.size(), 2}, "<R>");
  w.write_analysis("compression", "packing_edges", {sys.domain.Lx, sys.domain.Ly}, {2}, "<R>");
  w.set_analysis_attr("compression", "packing_phi", packing_fraction(sys));
  std::ostringstream par;
  par << "{\"protocol\": \"" << o.protocol.name() << "\"";
  for (const auto& f : CompressOptions::fields()) {
    if (f.key == "protocol" || (f.applies && !f.applies(o))) continue;
    par << ", \"" << f.key << "\": " << shown_default(f, o);
  }
  par << "}";
  w.set_analysis_attr("compression", "parameters", par.str());
}

}  // namespace

CompressResult run_compress(const Scene& s, const CompressOptions& o, const std::string& output, bool overwrite) {
  check_compress(s, o);
  const auto t0 = std::chrono::steady_clock::now();
  Prepared pr = prepare_for_output(s, output);
  System& sys = pr.sys;
  H5mdWriter w(output, overwrite, sys.domain.label(), sys.p, scene_to_json(s));
  w.declare_frame_fields(s.output.frame_contacts, s.output.frame_stress);
  write_frame_of(w, s.output, 0, 0.0, sys);
  w.set_parameter("prepare_iterations", double(pr.prepare.iterations));
  w.flush();
  CompressResult r;
  try {
    run_protocol(sys, s, o, r);
  } catch (const Interrupted& e) {
    write_states(w, r.steps);
    const std::string m = std::string(e.what()) + "; " + output + " keeps the " + std::to_string(r.steps.size()) +
                          " states minimised before it (status interrupted); a compress job does not resume: run it "
                          "again with --force to start over";
    w.set_run_info(kWallSecondsAttr, seconds_since(t0));
    w.finish("interrupted", m);
    throw Interrupted(m);
  } catch (const RunError& e) {
    write_states(w, r.steps);
    w.finish("failed", e.what());
    throw;
  }
  write_states(w, r.steps);
  write_verdict(w, r, o, sys);
  w.set_run_info(kWallSecondsAttr, seconds_since(t0));
  w.finish("complete");
  return r;
}

extern const StoredForm kCompressionForm{"/analysis/compression", [](const StoredGroup& g, const Scene&) {
  const auto phi = g.doubles("phi"), p = g.doubles("pressure"), z = g.doubles("Z_nonrattler");
  std::printf("    protocol %s: %zu minimised states, phi %.6g .. %.6g%s\n", g.attr("protocol").c_str(), phi.size(),
              phi.empty() ? 0.0 : *std::min_element(phi.begin(), phi.end()),
              phi.empty() ? 0.0 : *std::max_element(phi.begin(), phi.end()),
              g.attr("unconverged") == "0" ? "" : (", " + g.attr("unconverged") + " not converged").c_str());
  if (g.attr("protocol") != "bisect") {
    if (!phi.empty()) std::printf("    last: phi %.6g, p %.4g F0/<R>, Z of the non-rattlers %.4g\n", phi.back(), p.back(), z.back());
    return;
  }
  if (g.attr("bracketed") != "1") { std::printf("    no jamming point: %s\n", g.attr("stopped").c_str()); return; }
  std::printf("    phi_c = %s (bracket [%s, %s]); at phi_hi p = %s F0/<R>, Z_c = %s over %s non-rattlers (%s rattlers), "
              "%s contacts, %s beyond isostatic 2 (N' - 1) + 1\n",
              g.attr("phi_c").c_str(), g.attr("phi_lo").c_str(), g.attr("phi_hi").c_str(), g.attr("pressure_c").c_str(),
              g.attr("Z_c").c_str(), g.attr("non_rattlers_c").c_str(), g.attr("rattlers_c").c_str(),
              g.attr("contacts_c").c_str(), g.attr("excess_contacts").c_str());
}, {{"phi_c", "phi_c"}, {"Z_c", "Z_c"}, {"rattlers_c", "rattlers_c"}, {"excess_contacts", "excess_contacts"}}};

}  // namespace foamjam
