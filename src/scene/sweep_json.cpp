// Sweep files: parsing and expansion into jobs. Axes keep the order they are
// written in (ordered JSON); the last axis varies fastest, seeds last of all.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "foamjam/core/error.hpp"
#include "scene/json_depth.hpp"
#include "foamjam/sweep/sweep.hpp"

namespace foamjam {
namespace {


using ojson = nlohmann::ordered_json;

std::string show(const ojson& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

// A job kind's options (UnjamOptions, RampOptions) from a sweep's object,
// through their registry: types, unknown keys, ranges and choices.
template <class S>
void read_options(const ojson& o, const std::string& path, S& spec) {
  std::string keys;
  for (const auto& f : S::fields()) {
    if (!keys.empty()) keys += ", ";
    keys += f.key;
  }
  if (!o.is_object()) throw InputError(path, show(o), "expected an object with any of: " + keys);
  for (auto it = o.begin(); it != o.end(); ++it) {
    const Field<S>* f = nullptr;
    for (const auto& g : S::fields()) if (g.key == it.key()) f = &g;
    const std::string name = path + "." + it.key();
    if (!f) throw InputError(name, show(it.value()), "unknown key; allowed: " + keys);
    std::visit(
        [&](auto m) {
          using T = std::decay_t<decltype(spec.*m)>;
          if constexpr (std::is_same_v<T, double>) {
            if (!it.value().is_number()) throw InputError(name, show(it.value()), allowed(*f));
            spec.*m = it.value().template get<double>();
          } else if constexpr (std::is_same_v<T, long>) {
            if (!it.value().is_number_integer()) throw InputError(name, show(it.value()), allowed(*f));
            spec.*m = it.value().template get<long>();
          } else if constexpr (std::is_same_v<T, std::string>) {
            if (!it.value().is_string()) throw InputError(name, show(it.value()), allowed(*f));
            spec.*m = it.value().template get<std::string>();
          } else if constexpr (std::is_same_v<T, Choice>) {
            if (!it.value().is_string() || !(spec.*m).set(it.value().template get<std::string>()))
              throw InputError(name, show(it.value()), allowed(*f));
          } else {
            throw InputError(name, show(it.value()), "not an option a sweep sets");
          }
        },
        f->member);
  }
  check_fields(path, spec);
}

std::string read_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(what, "\"" + path + "\"", "cannot be opened for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ojson parse(const std::string& text, const std::string& origin) {
  check_json_depth(text, origin);
  try {
    return ojson::parse(text);
  } catch (const ojson::exception& e) {  // parse_error, and out_of_range for a number that overflows a double
    std::string what = e.what();
    throw InputError(origin + ": not valid JSON (" + what.substr(what.find(']') + 2) + ")");
  }
}

// Values of one axis: a list, or {"from", "to", "step"} (inclusive).
std::vector<ojson> axis_values(const std::string& name, const ojson& v) {
  const std::string f = "sweep.axes." + name;
  if (v.is_array()) {
    if (v.empty()) throw InputError(f, "[]", "expected at least one value");
    return std::vector<ojson>(v.begin(), v.end());
  }
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it)
      if (it.key() != "from" && it.key() != "to" && it.key() != "step")
        throw InputError(f + "." + it.key(), show(it.value()), "unknown key; allowed: from, to, step");
    for (const char* k : {"from", "to", "step"})
      if (!v.contains(k) || !v[k].is_number()) throw InputError(f + "." + k, v.contains(k) ? show(v[k]) : "nothing", "expected a number");
    const double a = v["from"], b = v["to"], st = v["step"];
    if (!(st > 0)) throw InputError(f + ".step", show(v["step"]), "expected step > 0");
    if (!(b >= a)) throw InputError(f + ".to", show(v["to"]), "expected to >= from");
    const long n = long(std::floor((b - a) / st + 1e-9)) + 1;
    if (n > 100000) throw InputError(f, show(v), "more than 1e5 values");
    std::vector<ojson> out;
    for (long k = 0; k < n; ++k) out.push_back(std::round((a + double(k) * st) * 1e12) / 1e12);
    return out;
  }
  throw InputError(f, show(v), "expected a list of values or {\"from\", \"to\", \"step\"}");
}

// Short names for the fields sweeps vary most.
std::string resolve_alias(const std::string& path) {
  if (path == "alpha") return "forces.attraction.alpha";
  if (path == "F_d") return "forces.drive.F_d";
  if (path == "N") return "geometry.N";
  if (path == "phi") return "geometry.phi";
  if (path == "dt") return "dynamics.dt";
  if (path == "mass") return "dynamics.mass";
  return path;
}

// The terms of a scene without "forces" (Scene's defaults), each with its
// default parameters ({}): an override of one forces.<term> field merges
// into them instead of leaving that term alone in "forces".
ojson default_forces() {
  const Scene d;
  ojson f = ojson::object();
  visit_sections(d, [&](const std::string& path, SectionKind kind, const auto& spec, const char*) {
    if constexpr (requires { spec.on; })
      if (kind == SectionKind::term && spec.on && path.rfind("forces.", 0) == 0) f[path.substr(7)] = ojson::object();
  });
  return f;
}

// Sets field "a.b.c" of a scene object, creating objects on the way.
void set_field(ojson& scene, const std::string& alias, const ojson& value, const std::string& where) {
  const std::string path = resolve_alias(alias);
  if (path.rfind("forces.", 0) == 0 && scene.is_object() && !scene.contains("forces")) scene["forces"] = default_forces();
  ojson* cur = &scene;
  std::size_t pos = 0;
  while (true) {
    const std::size_t dot = path.find('.', pos);
    const std::string key = path.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
    if (key.empty()) throw InputError(where, "\"" + path + "\"", "expected a dotted scene field such as forces.drive.F_d");
    if (dot == std::string::npos) { (*cur)[key] = value; return; }
    ojson& next = (*cur)[key];
    if (next.is_null() || next.is_boolean()) next = ojson::object();
    if (!next.is_object()) throw InputError(where, "\"" + path + "\"", "\"" + key + "\" is not an object in the base scene");
    cur = &next;
    pos = dot + 1;
  }
}

// The scene of one job: the base with the job's overrides (JSON text),
// parsed and validated; errors name the job.
Scene expand(const ojson& base, const Sweep::Overrides& overrides, const std::string& where) {
  ojson scene = base;
  for (const auto& [field, value] : overrides) set_field(scene, field, ojson::parse(value), where);
  try {
    return parse_scene_text(scene.dump(), where);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

}  // namespace

Scene load_scene_file(const std::string& path, const std::vector<std::string>& sets, std::optional<std::uint64_t> seed) {
  if (sets.empty() && !seed) return load_scene_file(path);
  ojson scene = parse(read_file(path, "scene file"), path);
  if (!scene.is_object()) return load_scene_file(path);  // the parser's own message
  for (const auto& kv : sets) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError("--set", "\"" + kv + "\"", "expected KEY=VALUE with a dotted scene field, e.g. forces.drive.F_d=0.3");
    const std::string key = kv.substr(0, eq), text = kv.substr(eq + 1);
    // The value as JSON (a number, true, a list, "a string"); anything
    // else is taken as a string (mode=body).
    ojson value;
    try {
      value = ojson::parse(text);
    } catch (const ojson::exception&) {
      value = text;
    }
    set_field(scene, key, value, "--set " + key);
  }
  if (seed) scene["seed"] = *seed;
  return parse_scene_text(scene.dump(), path + " (with --set/--seed)");
}

namespace {

// The sweep's base scene: inline, or a file relative to the sweep's folder.
ojson read_base(const ojson& j, const std::string& base_dir) {
  if (!j.contains("base")) throw InputError("sweep.base", "nothing", "expected a scene object or the path of a scene file");
  ojson base;
  if (j["base"].is_string()) {
    const std::filesystem::path p = std::filesystem::path(base_dir) / j["base"].get<std::string>();
    base = parse(read_file(p.string(), "sweep.base"), p.string());
  } else if (j["base"].is_object()) {
    base = j["base"];
  } else {
    throw InputError("sweep.base", show(j["base"]), "expected a scene object or the path of a scene file");
  }
  return base;
}

// The jobs' overrides: an explicit list, or the product of the axes; then
// the seeds.
void read_jobs(const ojson& j, Sweep& sw) {
  if (j.contains("jobs")) {
    if (j.contains("axes")) throw InputError("sweep.jobs", "a list", "give either jobs or axes, not both");
    if (!j["jobs"].is_array() || j["jobs"].empty()) throw InputError("sweep.jobs", show(j["jobs"]), "expected a non-empty list of objects");
    for (std::size_t k = 0; k < j["jobs"].size(); ++k) {
      const ojson& o = j["jobs"][k];
      if (!o.is_object()) throw InputError("sweep.jobs[" + std::to_string(k) + "]", show(o), "expected an object of field: value");
      Sweep::Overrides row;
      for (auto it = o.begin(); it != o.end(); ++it) row.emplace_back(it.key(), it.value().dump());
      sw.listed.push_back(row);
    }
  } else if (j.contains("axes")) {
    if (!j["axes"].is_object()) throw InputError("sweep.axes", show(j["axes"]), "expected an object of field: values");
    double n = 1;
    for (auto it = j["axes"].begin(); it != j["axes"].end(); ++it) {
      Sweep::Axis ax{it.key(), {}};
      for (const auto& v : axis_values(it.key(), it.value())) ax.values.push_back(v.dump());
      n *= double(ax.values.size());
      if (n > 1e6) throw InputError("sweep.axes", "more than 1e6 combinations", "at most 1e6 jobs");
      sw.axes.push_back(std::move(ax));
    }
  }
  if (j.contains("seeds")) {
    const ojson& s = j["seeds"];
    if (s.is_number_integer() && s.get<long>() >= 1 && s.get<long>() <= 100000)
      for (long k = 1; k <= s.get<long>(); ++k) sw.seeds.push_back(std::to_string(k));
    else if (s.is_array() && !s.empty())
      for (const auto& v : s) {
        if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long>() >= 0))
          throw InputError("sweep.seeds", show(v), "expected non-negative integers");
        sw.seeds.push_back(v.dump());
      }
    else
      throw InputError("sweep.seeds", show(s), "expected a count 1..1e5 (seeds 1..N) or a list of seeds");
  }
}

// Every combination of the non-seed fields is expanded and validated once,
// with the first seed: a seed (a non-negative integer, checked by
// read_jobs) cannot make a valid scene invalid, so this validates every
// job. In parallel (a 1e6-combination sweep has 1e6 scenes to check); the
// error reported is the lowest job's, as a serial loop would.
void validate_jobs(const ojson& base, Sweep& sw) {
  const long S = std::max<long>(1, long(sw.seeds.size()));
  const long C = sw.size() / S;
  sw.info.resize(std::size_t(C));
  long bad = C;
  std::exception_ptr bad_error;  // nothing may escape the parallel region
#pragma omp parallel for schedule(dynamic, 256)
  for (long c = 0; c < C; ++c) {
    const long k = c * S;
    const std::string where = "sweep job " + std::to_string(k);
    try {
      const Scene sc = expand(base, sw.overrides(k), where);
      if ((sw.job_kind() == JobKind::unjam || sw.job_kind() == JobKind::ramp) && !sc.drive.on)
        throw InputError(where, "no drive", "a " + sw.kind.str() + " sweep needs forces.drive");
      Sweep::Info& in = sw.info[std::size_t(c)];
      in.bubbles = sc.bubbles ? double(sc.bubbles->x.size()) : double(sc.geometry.N);
      in.cost = in.bubbles * double(sc.total_steps());
      in.drive = sc.drive.on;
      in.F_d = sc.drive.F_d;
      in.minimize = sc.prepare.minimize.value_or(false);
      in.max_iterations = sc.prepare.max_iterations;
    } catch (...) {
#pragma omp critical(foamjam_sweep_validate)
      if (c < bad) {
        bad = c;
        bad_error = std::current_exception();
      }
    }
  }
  if (bad_error) std::rethrow_exception(bad_error);
}

}  // namespace

Sweep parse_sweep_text(const std::string& text, const std::string& origin, const std::string& base_dir) {
  const ojson j = parse(text, origin);
  if (!j.is_object()) throw InputError("sweep", show(j), "expected a JSON object");
  static const std::vector<std::string> known = {"schema", "description", "kind", "base", "axes", "seeds", "jobs",
                                                 "unjam", "ramp", "compress", "job_time_limit", "keep_job_files"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const auto& k : known) ok |= k == it.key();
    if (!ok) throw InputError("sweep." + it.key(), show(it.value()),
                              "unknown key; allowed: schema, description, kind, base, axes, seeds, jobs, unjam, ramp, compress, job_time_limit, keep_job_files");
  }
  Sweep sw;
  sw.text = text;
  if (j.contains("schema") && !(j["schema"].is_number_integer() && j["schema"] == 1))
    throw InputError("sweep.schema", show(j["schema"]), "this foamjam reads sweep schema 1");
  if (j.contains("kind")) {
    if (!j["kind"].is_string() || !sw.kind.set(j["kind"].get<std::string>()))
      throw InputError("sweep.kind", show(j["kind"]), expected_one_of(sw.kind.all()));
  }
  const ojson base = read_base(j, base_dir);
  if (j.contains("keep_job_files")) {
    if (!j["keep_job_files"].is_boolean())
      throw InputError("sweep.keep_job_files", show(j["keep_job_files"]), "expected true or false");
    sw.keep_job_files = j["keep_job_files"];
  }
  if (j.contains("job_time_limit")) {
    const ojson& t = j["job_time_limit"];
    if (!t.is_number() || !(t.get<double>() > 0 && t.get<double>() < 1e9))
      throw InputError("sweep.job_time_limit", show(t), "expected a wall time in seconds, 0 < job_time_limit < 1e9");
    sw.job_time_limit = t;
  }
  if (j.contains("unjam")) read_options(j["unjam"], "sweep.unjam", sw.unjam);
  if (j.contains("ramp")) read_options(j["ramp"], "sweep.ramp", sw.ramp);
  if (j.contains("compress")) read_options(j["compress"], "sweep.compress", sw.compress);
  read_jobs(j, sw);
  if (double(sw.size()) > 1e6)
    throw InputError("sweep", std::to_string(sw.size()) + " jobs", "at most 1e6 jobs");
  sw.base = base.dump();
  validate_jobs(base, sw);
  return sw;
}

long Sweep::combos() const {
  if (!listed.empty()) return long(listed.size());
  long n = 1;
  for (const auto& a : axes) n *= long(a.values.size());
  return n;
}

std::string Sweep::name(long k) const {
  char s[32];
  std::snprintf(s, sizeof s, "job_%05ld", k);
  return s;
}

Sweep::Overrides Sweep::overrides(long k) const {
  const long S = std::max<long>(1, long(seeds.size()));
  long c = k / S;
  Overrides o;
  if (!listed.empty()) {
    o = listed[std::size_t(c)];
  } else {
    std::vector<std::size_t> idx(axes.size());
    for (std::size_t a = axes.size(); a-- > 0;) {  // the last axis fastest
      const long n = long(axes[a].values.size());
      idx[a] = std::size_t(c % n);
      c /= n;
    }
    for (std::size_t a = 0; a < axes.size(); ++a) o.emplace_back(axes[a].field, axes[a].values[idx[a]]);
  }
  if (!seeds.empty()) o.emplace_back("seed", seeds[std::size_t(k % S)]);
  return o;
}

SweepJob Sweep::job(long k) const {
  SweepJob jb;
  jb.id = k;
  jb.name = name(k);
  jb.axes = overrides(k);
  jb.scene = expand(ojson::parse(base), jb.axes, "sweep job " + std::to_string(k));
  return jb;
}

std::vector<std::string> Sweep::fields() const {
  // First-seen order over the jobs: each listed row's fields then the
  // seed (an explicit list's rows may set different fields), or the axes
  // then the seed.
  std::vector<std::string> f;
  auto add = [&](const std::string& x) {
    if (std::find(f.begin(), f.end(), x) == f.end()) f.push_back(x);
  };
  for (const auto& row : listed) {
    for (const auto& kv : row) add(kv.first);
    if (!seeds.empty()) add("seed");
  }
  for (const auto& a : axes) add(a.field);
  if (!seeds.empty()) add("seed");
  return f;
}

Sweep load_sweep_file(const std::string& path) {
  const std::string text = read_file(path, "sweep file");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_sweep_text(text, path, dir.empty() ? "." : dir);
}

}  // namespace foamjam
