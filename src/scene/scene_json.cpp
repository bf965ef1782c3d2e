// The only file that includes nlohmann/json. Reads a scene strictly: every
// key must be known, every value of the right type; the first problem found
// becomes one InputError naming the field (as a JSON path), the value and
// what is allowed.
#include <cmath>
#include <fstream>
#include <map>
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
  // A string, one of `choices` when there are any; `expected` is the
  // registry's message (allowed()).
  void str(const std::string& k, std::string& out, const std::vector<std::string>& choices, const std::string& expected) {
    if (!has(k)) return;
    const json& v = raw(k);
    if (!v.is_string()) throw InputError(field(k), show(v), choices.empty() ? "expected a string" : expected);
    out = v.get<std::string>();
    if (choices.empty()) return;
    for (auto& a : choices) if (a == out) return;
    throw InputError(field(k), show(v), expected);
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

// One registered field of `spec`, if the object has it: type checked here,
// the range or choices too (validate_scene checks them again on the
// resolved scene).
template <class S>
void read_field(Obj& o, const Field<S>& f, S& spec) {
  if (!o.has(f.key)) return;
  std::visit(
      [&](auto m) {
        using T = std::decay_t<decltype(spec.*m)>;
        T& out = spec.*m;
        if constexpr (std::is_same_v<T, double>) {
          o.num(f.key, out);
          if (!f.range.contains(out)) throw InputError(o.field(f.key), show(o.raw(f.key)), allowed(f));
        } else if constexpr (std::is_same_v<T, long>) {
          o.integer(f.key, out);
          if (!f.range.contains(double(out))) throw InputError(o.field(f.key), show(o.raw(f.key)), allowed(f));
        } else if constexpr (std::is_same_v<T, bool>) {
          o.boolean(f.key, out);
        } else if constexpr (std::is_same_v<T, std::optional<bool>>) {
          bool b = false;
          o.boolean(f.key, b);
          out = b;
        } else if constexpr (std::is_same_v<T, std::string>) {
          o.str(f.key, out, f.choices, allowed(f));
        } else if constexpr (std::is_same_v<T, Choice>) {
          std::string name;
          o.str(f.key, name, f.choices, allowed(f));
          out.set(name);
        } else {
          o.numbers(f.key, out);
          for (std::size_t k = 0; k < out.size(); ++k)
            if (!f.range.contains(out[k]))
              throw InputError(o.field(f.key) + "[" + std::to_string(k) + "]", show(o.raw(f.key)[k]), allowed(f));
        }
      },
      f.member);
}

// What a section checks before its fields are read (the geometry's sizing
// mode); nothing for the others.
template <class S>
void before_fields(Obj&, S&) {}

void before_fields(Obj& o, GeometrySpec& g) {
  const bool has_box = o.has("Lx") || o.has("Ly");
  if (has_box) {
    if (o.has("N"))
      throw InputError(o.field("N"), show(o.raw("N")),
                       "give either N (with phi, aspect) or Lx and Ly (with phi), not both");
    if (o.has("aspect"))
      throw InputError(o.field("aspect"), show(o.raw("aspect")),
                       "aspect applies only when N is given; with Lx and Ly it is Lx/Ly");
    if (!o.has("Lx") || !o.has("Ly"))
      throw InputError(o.field(o.has("Lx") ? "Ly" : "Lx"), "nothing", "Lx and Ly must be given together");
  }
  g.size_from = has_box ? "box_phi" : "N_phi";
}

template <class S>
void read_object(Obj& parent, const std::string& k, S& spec) {
  Obj o(parent.raw(k), parent.field(k));
  std::vector<std::string> keys;
  for (const auto& f : S::fields()) keys.push_back(f.key);
  o.keys(std::move(keys));
  before_fields(o, spec);
  for (const auto& f : S::fields()) read_field(o, f, spec);
  // A field set where the section's other values leave it unused (a key
  // two fields share, as the domain kinds' x, is used if either applies).
  for (const auto& f : S::fields()) {
    if (!f.applies_when || !o.has(f.key) || f.applies(spec)) continue;
    bool used = false;
    for (const auto& g : S::fields()) used = used || (g.key == f.key && (!g.applies || g.applies(spec)));
    if (!used)
      throw InputError(o.field(f.key), show(o.raw(f.key)),
                       std::string("applies only when ") + f.applies_when + "; remove it or change that choice");
  }
  o.finish();
}

// A section `k` of `parent` by its kind (core/fields.hpp): always (an
// object, defaults when absent), term and toggle (false = off, true or an
// object = on).
template <class S>
void read_section(Obj& parent, const std::string& k, SectionKind kind, S& spec) {
  if (kind == SectionKind::always) {
    if (parent.has(k)) read_object(parent, k, spec);
    return;
  }
  if (!parent.has(k)) {
    if constexpr (requires { spec.on; }) if (kind == SectionKind::term) spec.on = false;
    return;
  }
  if constexpr (requires { spec.on; }) {
    const json& v = parent.raw(k);
    if (v.is_boolean()) { spec.on = v.get<bool>(); return; }
    if (!v.is_object()) throw InputError(parent.field(k), show(v), "expected an object (on) or false (off)");
    spec.on = true;
    read_object(parent, k, spec);
  }
}

// An optional section (an analysis): absent or false = not asked for; true
// or an object = asked for, with its defaults and then the object's keys.
template <class S>
void read_section(Obj& parent, const std::string& k, SectionKind, std::optional<S>& spec) {
  if (!parent.has(k)) return;
  const json& v = parent.raw(k);
  if (v.is_boolean()) {
    if (v.get<bool>()) spec.emplace(); else spec.reset();
    return;
  }
  if (!v.is_object()) throw InputError(parent.field(k), show(v), "expected an object (on) or false (off)");
  read_object(parent, k, spec.emplace());
}

// "forces.drive" -> {"forces", "drive"}; "run" -> {"", "run"}.
std::pair<std::string, std::string> split_path(const std::string& path) {
  const std::size_t dot = path.find('.');
  if (dot == std::string::npos) return {"", path};
  return {path.substr(0, dot), path.substr(dot + 1)};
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

// A sweep file given where a scene is expected (`foamjam run sweep.json`):
// say so, rather than that its first sweep key is unknown.
void refuse_sweep_file(const json& j) {
  if (!j.is_object()) return;
  for (const char* k : {"axes", "jobs", "base", "kind", "seeds"})
    if (j.contains(k))
      throw InputError(k, show(j[k]),
                       "a scene has no such key: this is a sweep file (it has \"" + std::string(k) +
                           "\"); run it with foamjam sweep FILE -o OUT.h5");
}

Scene from_json(const json& j) {
  Scene s;
  refuse_sweep_file(j);
  Obj top(j, "");
  // The keys of the top level and of its parents (forces, analysis), from
  // the sections' paths.
  std::vector<std::string> top_keys = {"schema", "seed", "box", "bubbles", "description", "derived"};
  std::map<std::string, std::vector<std::string>> child_keys;
  visit_sections(s, [&](const std::string& path, SectionKind, auto&, const char*) {
    const auto [parent, key] = split_path(path);
    if (parent.empty()) { top_keys.push_back(key); return; }
    if (!child_keys.count(parent)) top_keys.push_back(parent);
    child_keys[parent].push_back(key);
  });
  // The spellings of the domain before it was one section.
  if (j.is_object()) {
    for (const char* k : {"obstacle", "constriction"})
      if (j.contains(k))
        throw InputError(k, show(j[k]),
                         std::string("the domain is one section now: write \"domain\": {\"kind\": \"") + k +
                             "\", ...} with these fields (docs/geometries.md)");
    if (j.contains("walls") && j["walls"].is_object() && j["walls"].contains("speed"))
      throw InputError("walls.speed", show(j["walls"]["speed"]),
                       "sheared walls are a domain kind now: write \"domain\": {\"kind\": \"couette\", \"speed\": U} "
                       "(docs/geometries.md)");
  }
  top.keys(top_keys);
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
  if (top.has("bubbles") || top.has("box")) {
    if (top.has("geometry"))
      throw InputError("geometry", show(top.raw("geometry")),
                       "a scene gives either geometry (generated packing) or box + bubbles, not both");
    if (!top.has("bubbles") || !top.has("box"))
      throw InputError(top.has("box") ? "bubbles" : "box", "nothing", "explicit bubbles need both box and bubbles");
    read_bubbles(top.raw("box"), top.raw("bubbles"), s);
    s.walls.on = false;  // no wall rows unless asked
  }
  std::map<std::string, Obj> parents;
  for (const auto& [p, keys] : child_keys)
    if (top.has(p)) parents.emplace(p, Obj(top.raw(p), p)).first->second.keys(keys);
  visit_sections(s, [&](const std::string& path, SectionKind kind, auto& spec, const char*) {
    const auto [parent, key] = split_path(path);
    if (parent.empty()) { read_section(top, key, kind, spec); return; }
    // Without a `forces` (or `analysis`) object the defaults stay.
    if (auto it = parents.find(parent); it != parents.end()) read_section(it->second, key, kind, spec);
  });
  // A periodic box has no walls: off unless given, refused if given on.
  if (!s.domain.walled()) {
    if (top.has("walls") && s.walls.on)
      throw InputError("walls", show(top.raw("walls")),
                       std::string("domain.kind \"") + s.domain.kind.name() + "\" has no walls: drop walls or set it false");
    s.walls.on = false;
  }
  for (const auto& [p, o] : parents) o.finish();
  top.finish();
  validate_scene(s);
  return s;
}

}  // namespace

namespace {

json parse_json_text(const std::string& text, const std::string& origin) {
  check_json_depth(text, origin);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number that overflows a double
    std::string what = e.what();
    throw InputError(origin + ": not valid JSON (" + what.substr(what.find(']') + 2) + ")");
  }
}

}  // namespace

Scene parse_scene_text(const std::string& text, const std::string& origin) { return from_json(parse_json_text(text, origin)); }

Scene parse_stored_scene_text(const std::string& text, const std::string& origin) {
  json j = parse_json_text(text, origin);
  // Files written before the domain was one section: their resolved scene
  // has walls.speed (0 for fixed walls) and a top-level obstacle or
  // constriction; read as the domain kind they were.
  if (j.is_object()) {
    if (j.contains("walls") && j["walls"].is_object() && j["walls"].contains("speed")) {
      const json u = j["walls"]["speed"];
      j["walls"].erase("speed");
      if (!(u.is_number() && u.get<double>() == 0)) j["domain"] = json{{"kind", "couette"}, {"speed", u}};
    }
    for (const char* k : {"obstacle", "constriction"})
      if (j.contains(k)) {
        json d = j[k].is_object() ? j[k] : json::object();
        d["kind"] = k;
        j["domain"] = d;
        j.erase(k);
      }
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

namespace {

template <class S>
json fields_json(const S& spec) {
  json o = json::object();
  for (const auto& f : S::fields()) {
    if (f.applies && !f.applies(spec)) continue;
    std::visit(
        [&](auto m) {
          using T = std::decay_t<decltype(spec.*m)>;
          if constexpr (std::is_same_v<T, std::optional<bool>>) {
            if (spec.*m) o[f.key] = *(spec.*m);
          } else if constexpr (std::is_same_v<T, Choice>) {
            o[f.key] = (spec.*m).str();
          } else {
            o[f.key] = spec.*m;
          }
        },
        f.member);
  }
  return o;
}

template <class S>
void write_section(json& slot, SectionKind kind, const S& spec) {
  if constexpr (requires { spec.on; }) {
    if (!spec.on) {
      if (kind == SectionKind::toggle) slot = false;
      return;
    }
  }
  slot = fields_json(spec);
}
template <class S>
void write_section(json& slot, SectionKind, const std::optional<S>& spec) {
  if (spec) slot = fields_json(*spec);
}

}  // namespace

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
    // The inputs of the sizing mode (the fields that apply), so the
    // resolved scene reads back as the same scene; what was derived from
    // them goes under "derived".
    const auto& g = s.geometry;
    if (g.from_N()) j["derived"] = {{"Lx", g.Lx}, {"Ly", g.Ly}};
    else j["derived"] = {{"N", g.N}};
  }
  j["forces"] = json::object();
  j["analysis"] = json::object();
  visit_sections(s, [&](const std::string& path, SectionKind kind, const auto& spec, const char*) {
    if (s.bubbles && path == "geometry") return;
    const auto [parent, key] = split_path(path);
    json tmp;
    write_section(tmp, kind, spec);
    if (tmp.is_null()) return;
    (parent.empty() ? j : j[parent])[key] = std::move(tmp);
  });
  return j.dump(2);
}

}  // namespace foamjam
