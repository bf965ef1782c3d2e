// The only file that includes nlohmann/json. Reads a scene strictly: every
// key must be known, every value of the right type; the first problem found
// becomes one InputError naming the field (as a JSON path), the value and
// what is allowed.
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "foamjam/core/error.hpp"
#include "scene/json_depth.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {
namespace {

using nlohmann::json;

std::string show(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// A JSON object being read: remembers which keys were consumed so that
// finish() can reject the rest as unknown.
class Obj {
 public:
  Obj(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object())
      throw InputError(path_.empty() ? "scene" : path_, show(j_), "expected a JSON object");
  }
  std::string field(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  bool has(const std::string& k) const { return j_.contains(k); }
  const json& raw(const std::string& k) {
    used_.insert(k);
    return j_.at(k);
  }
  void num(const std::string& k, double& out) {
    if (!has(k)) return;
    const json& v = raw(k);
    if (!v.is_number()) throw InputError(field(k), show(v), "expected a number");
    out = v.get<double>();
  }
  void integer(const std::string& k, long& out) {
    if (!has(k)) return;
    const json& v = raw(k);
    if (v.is_number_integer()) { out = v.get<long>(); return; }
    if (v.is_number_float()) {
      double d = v.get<double>();
      // Whole and within long's range (casting a larger value is undefined;
      // found by scripts/fuzz.sh).
      if (std::abs(d) < 9.2e18 && d == std::floor(d)) { out = static_cast<long>(d); return; }
    }
    throw InputError(field(k), show(v), "expected an integer");
  }
  void boolean(const std::string& k, bool& out) {
    if (!has(k)) return;
    const json& v = raw(k);
    if (!v.is_boolean()) throw InputError(field(k), show(v), "expected true or false");
    out = v.get<bool>();
  }
  void str(const std::string& k, std::string& out, const std::vector<std::string>& allowed) {
    if (!has(k)) return;
    const json& v = raw(k);
    std::string list;
    for (auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    if (!v.is_string()) throw InputError(field(k), show(v), "expected one of " + list);
    out = v.get<std::string>();
    for (auto& a : allowed) if (a == out) return;
    throw InputError(field(k), show(v), "expected one of " + list);
  }
  void numbers(const std::string& k, std::vector<double>& out) {
    const json& v = raw(k);
    if (!v.is_array()) throw InputError(field(k), show(v), "expected an array of numbers");
    out.clear();
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number())
        throw InputError(field(k) + "[" + std::to_string(i) + "]", show(v[i]), "expected a number");
      out.push_back(v[i].get<double>());
    }
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!used_.count(it.key())) {
        std::string list;
        for (auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw InputError(field(it.key()), show(it.value()),
                         "unknown key; allowed keys here: " + list);
      }
    }
  }
  // Declare the keys this object may hold (for the unknown-key message).
  Obj& keys(std::vector<std::string> k) { known_ = std::move(k); return *this; }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
  std::vector<std::string> known_;
};

// A sub-object `k` of `parent` with the given keys, read by `fn` when
// present; unknown keys in it are refused.
template <class F>
void section(Obj& parent, const std::string& k, std::vector<std::string> keys, F&& fn) {
  if (!parent.has(k)) return;
  Obj o(parent.raw(k), parent.field(k));
  o.keys(std::move(keys));
  fn(o);
  o.finish();
}

// A term's sub-object: absent = off, false = off, an object = on (read by
// `fn`). Returns whether the term is on.
template <class F>
bool term(Obj& parent, const std::string& k, std::vector<std::string> keys, F&& fn) {
  if (!parent.has(k)) return false;
  const json& v = parent.raw(k);
  if (v.is_boolean()) return v.get<bool>();
  if (!v.is_object()) throw InputError(parent.field(k), show(v), "expected an object (term on) or false (off)");
  section(parent, k, std::move(keys), fn);
  return true;
}

// An analysis's sub-object: absent or false = not asked for; true or an
// object = asked for, with its defaults and then the object's keys (read by
// fn into the spec).
template <class Spec, class F>
void analysis_term(Obj& parent, const std::string& k, std::vector<std::string> keys, std::optional<Spec>& spec, F&& fn) {
  if (term(parent, k, std::move(keys), [&](Obj& o) { fn(o, spec.emplace()); }) && !spec) spec.emplace();
}

void read_geometry(Obj o, Scene& s) {
  o.keys({"N", "phi", "aspect", "Lx", "Ly", "w"});
  auto& g = s.geometry;
  const bool has_box = o.has("Lx") || o.has("Ly");
  if (has_box) {
    if (o.has("N"))
      throw InputError(o.field("N"), show(o.raw("N")),
                       "give either N (with phi, aspect) or Lx and Ly (with phi), not both");
    if (o.has("aspect"))
      throw InputError(o.field("aspect"), show(o.raw("aspect")),
                       "aspect applies only when N is given; with Lx and Ly it is Lx/Ly");
    if (!o.has("Lx") || !o.has("Ly"))
      throw InputError(o.field(o.has("Lx") ? "Ly" : "Lx"), "nothing",
                       "Lx and Ly must be given together");
    g.size_from = "box_phi";
    o.num("Lx", g.Lx);
    o.num("Ly", g.Ly);
  } else {
    g.size_from = "N_phi";
    o.integer("N", g.N);
    o.num("aspect", g.aspect);
  }
  o.num("phi", g.phi);
  o.num("w", g.w);
  o.finish();
}

void read_bubbles(const json& box, const json& bub, Scene& s) {
  BubbleList b;
  Obj ob(box, "box");
  ob.keys({"Lx", "Ly"});
  if (!ob.has("Lx") || !ob.has("Ly"))
    throw InputError("box", show(box), "explicit bubbles need box.Lx and box.Ly");
  ob.num("Lx", b.Lx);
  ob.num("Ly", b.Ly);
  ob.finish();
  Obj o(bub, "bubbles");
  o.keys({"x", "y", "radius", "vx", "vy", "fixed"});
  for (const char* k : {"x", "y", "radius"})
    if (!o.has(k)) throw InputError(o.field(k), "nothing", "bubbles need columns x, y and radius");
  o.numbers("x", b.x);
  o.numbers("y", b.y);
  o.numbers("radius", b.radius);
  const std::size_t n = b.x.size();
  auto check_len = [&](const std::string& k, std::size_t len) {
    if (len != n)
      throw InputError(o.field(k), std::to_string(len) + " values",
                       "every column must have as many values as bubbles.x (" + std::to_string(n) + ")");
  };
  check_len("y", b.y.size());
  check_len("radius", b.radius.size());
  if (o.has("vx")) { o.numbers("vx", b.vx); check_len("vx", b.vx.size()); } else b.vx.assign(n, 0.0);
  if (o.has("vy")) { o.numbers("vy", b.vy); check_len("vy", b.vy.size()); } else b.vy.assign(n, 0.0);
  b.fixed.assign(n, false);
  if (o.has("fixed")) {
    const json& f = o.raw("fixed");
    if (!f.is_array()) throw InputError(o.field("fixed"), show(f), "expected an array of booleans");
    check_len("fixed", f.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (f[i].is_boolean()) b.fixed[i] = f[i].get<bool>();
      else if (f[i].is_number_integer() && (f[i] == 0 || f[i] == 1)) b.fixed[i] = f[i].get<int>() == 1;
      else throw InputError(o.field("fixed") + "[" + std::to_string(i) + "]", show(f[i]), "expected true/false (or 0/1)");
    }
  }
  o.finish();
  s.bubbles = std::move(b);
}

Scene from_json(const json& j) {
  Scene s;
  Obj top(j, "");
  top.keys({"schema", "seed", "geometry", "box", "bubbles", "walls", "forces", "dynamics",
            "run", "output", "prepare", "neighbours", "stability", "analysis", "description",
            "derived"});
  // "derived" is what foamjam computed when it resolved a scene; it is
  // recomputed from the inputs, so it is accepted and ignored.
  if (top.has("derived")) top.raw("derived");
  if (top.has("schema")) {
    long v = 0;
    top.integer("schema", v);
    if (v != kSceneSchema)
      throw InputError("schema", std::to_string(v), "this foamjam reads scene schema " + std::to_string(kSceneSchema));
  }
  if (top.has("description")) {
    const json& d = top.raw("description");
    if (!d.is_string()) throw InputError("description", show(d), "expected a string");
  }
  if (top.has("seed")) {
    const json& v = top.raw("seed");
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
      throw InputError("seed", show(v), "expected a non-negative integer");
    s.seed = v.get<std::uint64_t>();
  }
  const bool explicit_bubbles = top.has("bubbles") || top.has("box");
  if (explicit_bubbles) {
    if (top.has("geometry"))
      throw InputError("geometry", show(top.raw("geometry")),
                       "a scene gives either geometry (generated packing) or box + bubbles, not both");
    if (!top.has("bubbles") || !top.has("box"))
      throw InputError(top.has("box") ? "bubbles" : "box", "nothing", "explicit bubbles need both box and bubbles");
    const json& box = top.raw("box");
    read_bubbles(box, top.raw("bubbles"), s);
    s.walls.on = false;  // no wall rows unless asked
  } else if (top.has("geometry")) {
    read_geometry(Obj(top.raw("geometry"), "geometry"), s);
  }
  if (top.has("walls")) {
    const json& w = top.raw("walls");
    if (w.is_boolean()) {
      s.walls.on = w.get<bool>();
    } else {
      Obj o(w, "walls");
      o.keys({"radius", "backstop", "backstop_stiffness"});
      s.walls.on = true;
      o.num("radius", s.walls.radius);
      if (o.has("backstop")) { bool b = true; o.boolean("backstop", b); s.walls.backstop = b; }
      o.num("backstop_stiffness", s.walls.backstop_stiffness);
      o.finish();
    }
  }
  if (top.has("forces")) {
    Obj f(top.raw("forces"), "forces");
    f.keys({"repulsion", "attraction", "viscous", "viscous_extended", "drive"});
    s.repulsion.on = term(f, "repulsion", {"F0"}, [&](Obj& o) { o.num("F0", s.repulsion.F0); });
    s.attraction.on = term(f, "attraction", {"alpha", "eps", "cutoff"}, [&](Obj& o) {
      o.num("alpha", s.attraction.alpha);
      o.num("eps", s.attraction.eps);
      std::string c = "hard";
      o.str("cutoff", c, {"hard", "smooth"});
      s.attraction.cutoff = c == "hard" ? Cutoff::hard : Cutoff::smooth;
    });
    s.viscous.on = term(f, "viscous", {"b"}, [&](Obj& o) { o.num("b", s.viscous.b); });
    s.viscous_extended.on = term(f, "viscous_extended", {"b", "eta", "eps_v"}, [&](Obj& o) {
      o.num("b", s.viscous_extended.b);
      o.num("eta", s.viscous_extended.eta);
      o.num("eps_v", s.viscous_extended.eps_v);
    });
    s.drive.on = term(f, "drive", {"F_d", "H", "mode", "N_d"}, [&](Obj& o) {
      o.num("F_d", s.drive.F_d);
      if (o.has("H")) {
        o.num("H", s.drive.H);
        if (!(s.drive.H > 0)) throw InputError(o.field("H"), show(o.raw("H")), "expected H > 0 (inlet length in <R>)");
      }
      o.str("mode", s.drive.mode, {"inlet", "body", "plug"});
      o.str("N_d", s.drive.N_d, {"initial", "instantaneous"});
      if (s.drive.mode != "inlet" && s.drive.N_d != "initial")
        throw InputError(o.field("N_d"), show(o.raw("N_d")),
                         "only the \"inlet\" mode recounts N_d; mode \"" + s.drive.mode +
                             "\" holds its total by construction: drop N_d or use mode \"inlet\"");
    });
    f.finish();
  }
  section(top, "dynamics", {"integrator", "dt", "mass", "cg_tolerance", "cg_max_iterations"}, [&](Obj& o) {
    o.str("integrator", s.dynamics.integrator, {"crank_nicolson_pc", "euler", "implicit_euler"});
    o.num("dt", s.dynamics.dt);
    o.num("mass", s.dynamics.mass);
    o.num("cg_tolerance", s.dynamics.cg_tolerance);
    o.integer("cg_max_iterations", s.dynamics.cg_max_iterations);
  });
  section(top, "run", {"transient", "measure"}, [&](Obj& o) {
    o.num("transient", s.run.transient);
    o.num("measure", s.run.measure);
  });
  section(top, "output", {"frames_every", "observables_every", "checkpoint_every"}, [&](Obj& o) {
    o.integer("checkpoint_every", s.output.checkpoint_every);
    o.integer("frames_every", s.output.frames_every);
    o.integer("observables_every", s.output.observables_every);
  });
  section(top, "prepare", {"minimize", "tolerance", "max_iterations"}, [&](Obj& o) {
    if (o.has("minimize")) { bool m = true; o.boolean("minimize", m); s.prepare.minimize = m; }
    o.num("tolerance", s.prepare.tolerance);
    o.integer("max_iterations", s.prepare.max_iterations);
  });
  section(top, "neighbours", {"skin", "sort_every"}, [&](Obj& o) {
    o.num("skin", s.neighbours.skin);
    o.integer("sort_every", s.neighbours.sort_every);
  });
  section(top, "stability", {"v_max", "margin"}, [&](Obj& o) {
    o.num("v_max", s.stability.v_max);
    o.num("margin", s.stability.margin);
  });
  if (top.has("analysis")) {
    Obj a(top.raw("analysis"), "analysis");
    a.keys({"velocity_profile", "centreline", "flux", "spectrum", "contact_changes", "jam", "autocorrelation",
            "contact_network", "stress"});
    auto& an = s.analysis;
    analysis_term(a, "velocity_profile", {"bins", "x_from", "x_to", "every", "fit"}, an.velocity_profile,
                  [](Obj& o, VelocityProfileSpec& v) {
                    o.integer("bins", v.bins);
                    o.num("x_from", v.x_from);
                    o.num("x_to", v.x_to);
                    o.integer("every", v.every);
                    o.boolean("fit", v.fit);
                  });
    analysis_term(a, "centreline", {"x_prime", "half_width", "band", "every"}, an.centreline,
                  [](Obj& o, CentrelineSpec& c) {
                    if (o.has("x_prime")) o.numbers("x_prime", c.x_prime);
                    o.num("half_width", c.half_width);
                    o.num("band", c.band);
                    o.integer("every", c.every);
                  });
    analysis_term(a, "flux", {"x_prime", "half_width", "every"}, an.flux, [](Obj& o, FluxSpec& f) {
      if (o.has("x_prime")) o.numbers("x_prime", f.x_prime);
      o.num("half_width", f.half_width);
      o.integer("every", f.every);
    });
    analysis_term(a, "spectrum", {"of", "window"}, an.spectrum, [](Obj& o, SpectrumSpec& sp) {
      o.str("of", sp.of, {"elastic_energy", "kinetic_energy", "attractive_energy"});
      o.str("window", sp.window, {"hann", "none"});
    });
    analysis_term(a, "contact_changes", {"every"}, an.contact_changes,
                  [](Obj& o, ContactChangesSpec& c) { o.integer("every", c.every); });
    analysis_term(a, "jam", {"window", "threshold", "criterion", "stop", "every"}, an.jam, [](Obj& o, JamSpec& jam) {
      o.num("window", jam.window);
      o.num("threshold", jam.threshold);
      o.str("criterion", jam.criterion, {"first", "persistent"});
      o.boolean("stop", jam.stop);
      o.integer("every", jam.every);
    });
    analysis_term(a, "autocorrelation", {"every", "max_lag"}, an.autocorrelation,
                  [](Obj& o, AutocorrelationSpec& c) {
                    o.integer("every", c.every);
                    o.num("max_lag", c.max_lag);
                  });
    analysis_term(a, "contact_network", {"times", "min_overlap"}, an.contact_network,
                  [](Obj& o, ContactNetworkSpec& c) {
                    if (o.has("times")) o.numbers("times", c.times);
                    o.num("min_overlap", c.min_overlap);
                  });
    analysis_term(a, "stress", {"bins", "x_bins", "every"}, an.stress, [](Obj& o, StressSpec& st) {
      o.integer("bins", st.bins);
      o.integer("x_bins", st.x_bins);
      o.integer("every", st.every);
    });
    a.finish();
  }
  top.finish();
  validate_scene(s);
  return s;
}

}  // namespace

Scene parse_scene_text(const std::string& text, const std::string& origin) {
  check_json_depth(text, origin);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number that overflows a double
    std::string what = e.what();
    throw InputError(origin + ": not valid JSON (" + what.substr(what.find(']') + 2) + ")");
  }
  return from_json(j);
}

Scene load_scene_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("scene file", "\"" + path + "\"", "cannot be opened for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scene_text(ss.str(), path);
}

std::string scene_to_json(const Scene& s) {
  json j;
  j["schema"] = s.schema;
  j["seed"] = s.seed;
  if (s.bubbles) {
    const auto& b = *s.bubbles;
    j["box"] = {{"Lx", b.Lx}, {"Ly", b.Ly}};
    j["bubbles"] = {{"x", b.x}, {"y", b.y}, {"radius", b.radius}, {"vx", b.vx}, {"vy", b.vy},
                    {"fixed", b.fixed}};
  } else {
    const auto& g = s.geometry;
    // The inputs of the sizing mode, so the resolved scene reads back as the
    // same scene; what was derived from them goes under "derived".
    if (g.size_from == "N_phi") {
      j["geometry"] = {{"N", g.N}, {"phi", g.phi}, {"aspect", g.aspect}, {"w", g.w}};
      j["derived"] = {{"Lx", g.Lx}, {"Ly", g.Ly}};
    } else {
      j["geometry"] = {{"Lx", g.Lx}, {"Ly", g.Ly}, {"phi", g.phi}, {"w", g.w}};
      j["derived"] = {{"N", g.N}};
    }
  }
  if (s.walls.on)
    j["walls"] = {{"radius", s.walls.radius}, {"backstop", s.walls.backstop.value_or(false)},
                  {"backstop_stiffness", s.walls.backstop_stiffness}};
  else j["walls"] = false;
  json f = json::object();
  if (s.repulsion.on) f["repulsion"] = {{"F0", s.repulsion.F0}};
  if (s.attraction.on)
    f["attraction"] = {{"alpha", s.attraction.alpha}, {"eps", s.attraction.eps},
                       {"cutoff", s.attraction.cutoff == Cutoff::hard ? "hard" : "smooth"}};
  if (s.viscous.on) f["viscous"] = {{"b", s.viscous.b}};
  if (s.viscous_extended.on)
    f["viscous_extended"] = {{"b", s.viscous_extended.b}, {"eta", s.viscous_extended.eta},
                             {"eps_v", s.viscous_extended.eps_v}};
  if (s.drive.on) f["drive"] = {{"F_d", s.drive.F_d}, {"H", s.drive.H}, {"mode", s.drive.mode}, {"N_d", s.drive.N_d}};
  j["forces"] = f;
  j["dynamics"] = {{"integrator", s.dynamics.integrator}, {"dt", s.dynamics.dt}, {"mass", s.dynamics.mass}};
  if (s.dynamics.integrator == "implicit_euler") {
    j["dynamics"]["cg_tolerance"] = s.dynamics.cg_tolerance;
    j["dynamics"]["cg_max_iterations"] = s.dynamics.cg_max_iterations;
  }
  j["run"] = {{"transient", s.run.transient}, {"measure", s.run.measure}};
  j["output"] = {{"frames_every", s.output.frames_every}, {"observables_every", s.output.observables_every}};
  if (s.output.checkpoint_every > 0) j["output"]["checkpoint_every"] = s.output.checkpoint_every;
  j["prepare"] = {{"minimize", s.prepare.minimize.value_or(true)}, {"tolerance", s.prepare.tolerance},
                  {"max_iterations", s.prepare.max_iterations}};
  j["neighbours"] = {{"skin", s.neighbours.skin}, {"sort_every", s.neighbours.sort_every}};
  j["stability"] = {{"v_max", s.stability.v_max}, {"margin", s.stability.margin}};
  json an = json::object();
  const auto& a = s.analysis;
  if (a.velocity_profile)
    an["velocity_profile"] = {{"bins", a.velocity_profile->bins}, {"x_from", a.velocity_profile->x_from},
                              {"x_to", a.velocity_profile->x_to}, {"every", a.velocity_profile->every},
                              {"fit", a.velocity_profile->fit}};
  if (a.centreline)
    an["centreline"] = {{"x_prime", a.centreline->x_prime}, {"half_width", a.centreline->half_width},
                        {"band", a.centreline->band}, {"every", a.centreline->every}};
  if (a.flux)
    an["flux"] = {{"x_prime", a.flux->x_prime}, {"half_width", a.flux->half_width}, {"every", a.flux->every}};
  if (a.spectrum) an["spectrum"] = {{"of", a.spectrum->of}, {"window", a.spectrum->window}};
  if (a.contact_changes) an["contact_changes"] = {{"every", a.contact_changes->every}};
  if (a.autocorrelation)
    an["autocorrelation"] = {{"every", a.autocorrelation->every}, {"max_lag", a.autocorrelation->max_lag}};
  if (a.contact_network)
    an["contact_network"] = {{"times", a.contact_network->times}, {"min_overlap", a.contact_network->min_overlap}};
  if (a.stress) an["stress"] = {{"bins", a.stress->bins}, {"x_bins", a.stress->x_bins}, {"every", a.stress->every}};
  if (a.jam)
    an["jam"] = {{"window", a.jam->window}, {"threshold", a.jam->threshold}, {"criterion", a.jam->criterion},
                 {"stop", a.jam->stop},
                 {"every", a.jam->every}};
  j["analysis"] = an;
  return j.dump(2);
}

}  // namespace foamjam
