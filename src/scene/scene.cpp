// Range and consistency checks of a scene, and the values derived from it
// (box size or N, inlet length H, whether to minimise). Runs before any
// output is opened.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/geometry/domain.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {
namespace {

std::string num(double v) { return fmt_num(v); }

void need(bool ok, const std::string& field, double value, const std::string& allowed) {
  if (!ok || std::isnan(value)) throw InputError(field, num(value), allowed);
}

}  // namespace

long Scene::total_steps() const {
  return std::lround((run.transient + run.measure) / dynamics.dt);
}

namespace {

// A scene given as explicit bubbles: every value finite, every mobile
// centre in the channel, at least one mobile bubble.
void validate_bubbles(Scene& s) {
  const double inf = std::numeric_limits<double>::infinity();
  auto& b = *s.bubbles;
  need(b.Lx > 0 && b.Lx < inf, "box.Lx", b.Lx, "expected a finite number > 0");
  need(b.Ly > 0 && b.Ly < inf, "box.Ly", b.Ly, "expected a finite number > 0");
  std::size_t n_mobile = 0;
  for (std::size_t i = 0; i < b.x.size(); ++i) {
    std::string at = "[";  // built in steps: GCC 12 warns falsely (-Wrestrict) on "[" + s + "]"
    at += std::to_string(i);
    at += ']';
    need(std::isfinite(b.x[i]), "bubbles.x" + at, b.x[i], "expected a finite number");
    need(b.radius[i] > 0 && b.radius[i] < inf, "bubbles.radius" + at, b.radius[i],
         "expected a finite number > 0");
    need(std::isfinite(b.vx[i]), "bubbles.vx" + at, b.vx[i], "expected a finite number");
    need(std::isfinite(b.vy[i]), "bubbles.vy" + at, b.vy[i], "expected a finite number");
    if (b.fixed[i]) {
      need(std::isfinite(b.y[i]), "bubbles.y" + at, b.y[i], "expected a finite number");
    } else {
      ++n_mobile;
      need(b.y[i] >= 0 && b.y[i] <= b.Ly, "bubbles.y" + at, b.y[i],
           "a mobile bubble's centre must lie in the channel, 0 <= y <= box.Ly = " + num(b.Ly));
    }
  }
  if (n_mobile == 0) throw InputError("bubbles.fixed", "all true", "at least one bubble must be mobile");
  if (!s.prepare.minimize) s.prepare.minimize = false;
}

// A scene sized from its geometry: the box from N (or N from the box),
// leaving out what the domain blocks (an obstacle's disc, a constriction's
// bumps: Domain::open_area).
void size_geometry(Scene& s) {
  auto& g = s.geometry;
  check_fields("geometry", g);
  const double R2 = g.mean_R2();
  // What the domain blocks (an obstacle's disc, a constriction's bumps)
  // is not open area (Domain::open_area).
  check_fields("domain", s.domain);
  const auto [blocked, blocked_fraction] = s.domain.blocked(s);
  if (g.from_N()) {
    const double gas = M_PI * double(g.N) * R2;
    if (const auto box = s.domain.box_for(s, gas, g.phi, g.aspect)) {
      g.Lx = box->first;
      g.Ly = box->second;
    } else {
      const Domain d = Domain::sized_for(gas, g.phi, g.aspect, blocked, blocked_fraction);
      g.Lx = d.Lx;
      g.Ly = d.Ly;
    }
  } else {
    const double n = std::round(g.phi * (g.Lx * g.Ly * (1 - blocked_fraction) - blocked) / (M_PI * R2));
    if (n < 1 || n > 1e8)
      throw InputError("geometry", "Lx=" + num(g.Lx) + ", Ly=" + num(g.Ly) + ", phi=" + num(g.phi),
                       "these give N = " + num(n) + " bubbles; allowed 1 <= N <= 1e8");
    g.N = static_cast<long>(n);
    g.aspect = g.Lx / g.Ly;
  }
  if (!s.prepare.minimize) s.prepare.minimize = true;
}

// The analyses' checks that their fields' own ranges cannot say.
void check_analyses(const Scene& s) {
  const auto& an = s.analysis;
  if (an.outflow && !(s.domain.kind == "hopper"))
    throw InputError("analysis.outflow", "given with domain.kind \"" + s.domain.kind.str() + "\"",
                     "the outflow counts the bubbles leaving a hopper's exit: domain.kind \"hopper\" only");
  if ((an.velocity_profile || an.centreline || an.flux) && !s.drive.on)
    throw InputError("analysis", "a channel measurement", "x' = (x - H)/(Lx - H) needs the drive's inlet: add forces.drive");
  if (an.velocity_profile)
    need(an.velocity_profile->x_from < an.velocity_profile->x_to, "analysis.velocity_profile.x_from",
         an.velocity_profile->x_from, "expected x_from < x_to (x_to = " + num(an.velocity_profile->x_to) + ")");
  if (an.centreline && an.centreline->x_prime.empty())
    throw InputError("analysis.centreline.x_prime", "[]", "expected at least one x' position in [0, 1]");
  if (an.flux && an.flux->x_prime.empty())
    throw InputError("analysis.flux.x_prime", "[]", "expected at least one x' position in [0, 1]");
  if (an.field && an.field->sections.size() % 4 != 0)
    throw InputError("analysis.field.sections", std::to_string(an.field->sections.size()) + " numbers",
                     "expected four numbers per section (x0, y0, x1, y1, fractions of Lx and Ly)");
  if (an.field)
    for (std::size_t k = 0; k + 3 < an.field->sections.size(); k += 4)
      if (an.field->sections[k] == an.field->sections[k + 2] && an.field->sections[k + 1] == an.field->sections[k + 3])
        throw InputError("analysis.field.sections", "section " + std::to_string(k / 4) + " of zero length",
                         "expected two distinct end points");
  if (an.contact_changes && an.contact_changes->contact == "band" && !s.forces.attraction.on)
    throw InputError("analysis.contact_changes.contact", "\"band\"",
                     "the attraction band delta >= -eps needs forces.attraction; use \"overlap\" without it");
  if (an.spectrum && an.spectrum->welch()) {
    const double sample = s.dynamics.dt * double(s.output.observables_every);
    need(an.spectrum->segment <= s.run.measure, "analysis.spectrum.segment", an.spectrum->segment,
         "expected a segment no longer than the measured window, run.measure = " + num(s.run.measure));
    need(an.spectrum->segment >= 4 * sample, "analysis.spectrum.segment", an.spectrum->segment,
         "expected at least 4 energy samples per segment: segment >= 4 dt observables_every = " + num(4 * sample));
  }
  if (an.contact_network) {
    const auto& t = an.contact_network->times;
    for (std::size_t k = 1; k < t.size(); ++k)
      need(t[k] >= t[k - 1], "analysis.contact_network.times[" + std::to_string(k) + "]", t[k],
           "expected times in increasing order");
  }
  if (an.spectrum && an.spectrum->of == "attractive_energy" && !s.forces.attraction.on)
    throw InputError("analysis.spectrum.of", "\"attractive_energy\"", "needs forces.attraction");
}

}  // namespace

void validate_scene(Scene& s) {
  if (s.bubbles) validate_bubbles(s);
  else size_geometry(s);
  s.domain.check(s);
  // Defaults that depend on other values. The walls' backstop is on for
  // every walled domain, the paper's channel included: soft rows of wall
  // bubbles otherwise let small bubbles escape (docs/model-choices.md).
  if (!s.walls.backstop) s.walls.backstop = s.walls.on;
  const double Lx = s.Lx();
  if (s.drive.H < 0) s.drive.H = 0.1 * Lx;  // the parser rejects a given H <= 0
  // Every registered field's range or choices (core/fields.hpp).
  visit_sections(s, [&](const std::string& path, SectionKind, const auto& spec, const char*) {
    using T = std::decay_t<decltype(spec)>;
    if constexpr (requires { spec.has_value(); }) {
      if (spec) check_fields(path, *spec);
    } else if constexpr (requires { spec.on; }) {
      if (spec.on) check_fields(path, spec);
    } else if constexpr (std::is_same_v<T, GeometrySpec>) {
      if (!s.bubbles) check_fields(path, spec);
    } else {
      check_fields(path, spec);
    }
  });
  // What a field's own range cannot say.
  need(s.drive.H <= Lx, "forces.drive.H", s.drive.H, "expected 0 < H <= Lx = " + num(Lx));
  if (s.drive.on && s.drive.mode_is() != DriveModeChoice::inlet && s.drive.N_d.as<DriveCount>() != DriveCount::initial)
    throw InputError("forces.drive.N_d", "\"" + s.drive.N_d.str() + "\"",
                     "only the \"inlet\" mode recounts N_d; mode \"" + s.drive.mode.str() +
                         "\" holds its total by construction: drop N_d or use mode \"inlet\"");
  if (!s.dynamics.implicit() && s.dynamics.mass == 0)
    throw InputError("dynamics.mass", "0",
                     "the massless (overdamped) limit needs dynamics.integrator \"implicit_euler\"; expected mass > 0 with \"" +
                         s.dynamics.integrator.str() + "\"");
  const double steps = (s.run.transient + s.run.measure) / s.dynamics.dt;
  need(steps <= 1e12, "run", steps, "transient + measure give more than 1e12 steps");
  check_analyses(s);
}

namespace {

// GCC 12 warns, through std::visit over every member type, of accesses
// to members a small section does not have (false positives: the visit
// dispatches on the type the field holds); silenced for the docs table.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif
template <class S>
void field_rows(std::string& out, const std::string& path, const S& defaults) {
  for (const auto& f : S::fields()) {
    std::string allowed_text;
    if (!f.choices.empty()) {
      for (std::size_t k = 0; k < f.choices.size(); ++k) allowed_text += (k ? ", `\"" : "`\"") + f.choices[k] + "\"`";
    } else if (std::holds_alternative<bool S::*>(f.member) || std::holds_alternative<std::optional<bool> S::*>(f.member)) {
      allowed_text = "`true`, `false`";
    } else {
      const bool integer = std::holds_alternative<long S::*>(f.member);
      const bool list = std::holds_alternative<std::vector<double> S::*>(f.member);
      allowed_text = f.range.bounded() ? "`" + f.range.text(f.key) + "`" : "finite";
      if (integer) allowed_text = "integer, " + allowed_text;
      if (list) allowed_text = "list, each " + allowed_text;
    }
    const std::string d = shown_default(f, defaults);
    const bool literal = f.shown_default.empty() || d.find(' ') == std::string::npos;
    std::string doc = f.doc;  // a | would end the cell
    for (std::size_t k = doc.find('|'); k != std::string::npos; k = doc.find('|', k + 2)) doc.replace(k, 1, "\\|");
    out += "| `" + path + "." + f.key + "` | " + (d.empty() ? "" : literal ? "`" + d + "`" : d) + " | " +
           (f.unit.empty() ? "" : "`" + f.unit + "`") + " | " + allowed_text + " | " + doc + " |\n";
  }
}

}  // namespace

std::string scene_fields_markdown() {
  std::string out = "| key | default | unit | allowed | meaning |\n| --- | --- | --- | --- | --- |\n";
  const Scene d;
  visit_sections(d, [&](const std::string& path, SectionKind kind, const auto& spec, const char* doc) {
    std::string state;
    if constexpr (requires { spec.has_value(); }) {
      state = "off";
      using T = typename std::decay_t<decltype(spec)>::value_type;
      out += "| **`" + path + "`** | " + state + " | | | " + doc + " |\n";
      static const T defaults{};
      field_rows(out, path, defaults);
    } else {
      if constexpr (requires { spec.on; })
        if (kind == SectionKind::term) state = spec.on ? "on" : "off";
      out += "| **`" + path + "`** | " + state + " | | | " + doc + " |\n";
      field_rows(out, path, spec);
    }
  });
  return out;
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

std::string terms_of(const Scene& s) {
  std::string t;
  visit_sections(s, [&](const std::string& path, SectionKind, const auto& spec, const char*) {
    if constexpr (requires { spec.on; }) {
      if (!spec.on || path.rfind("forces.", 0) != 0) return;
      t += (t.empty() ? "" : ", ") + path.substr(7);
      if constexpr (std::is_same_v<std::decay_t<decltype(spec)>, Attraction>)
        t += " (alpha = " + fmt_num(spec.alpha) + ", " + spec.cutoff.str() + " cutoff)";
      if constexpr (std::is_same_v<std::decay_t<decltype(spec)>, DriveSpec>) t += " (F_d = " + fmt_num(spec.F_d) + ")";
    }
  });
  return t.empty() ? "none" : t;
}

std::vector<std::string> scene_warnings(const Scene& s) {
  std::vector<std::string> w;
  const bool dissipation = s.forces.viscous.on || s.forces.viscous_extended.on || body_coefficient(s.body) > 0;
  if (s.forces.attraction.on && !s.forces.repulsion.on)
    w.push_back("forces: attraction without repulsion: nothing keeps bubbles from collapsing onto each other (add forces.repulsion)");
  if (!dissipation && (s.drive.on || s.forces.attraction.on))
    w.push_back("forces: no viscous term: nothing dissipates the drive or the attraction's energy (add forces.viscous)");
  if (!s.forces.repulsion.on && !s.forces.attraction.on && !s.forces.viscous.on && !s.forces.viscous_extended.on)
    w.push_back("forces: no pair term at all: the bubbles do not interact");
  return w;
}

namespace {

std::vector<std::string> sections_on(const Scene& s) {
  std::vector<std::string> on;
  visit_sections(s, [&](const std::string& path, SectionKind kind, const auto& spec, const char*) {
    if constexpr (requires { spec.has_value(); }) {
      if (spec) on.push_back(path);
    } else if constexpr (requires { spec.on; }) {
      if (kind != SectionKind::always && spec.on) on.push_back(path);
    }
  });
  return on;
}

}  // namespace

std::vector<std::string> sections_added(const Scene& before, const Scene& after) {
  const std::vector<std::string> a = sections_on(before), b = sections_on(after);
  std::vector<std::string> out;
  for (const auto& p : b)
    if (std::find(a.begin(), a.end(), p) == a.end()) out.push_back(p);
  return out;
}

}  // namespace foamjam
