#pragma once
// Field registries: every scene field is declared once, next to the struct
// member that holds it and its default (the member initialiser), with its
// key, unit, allowed range or choices and doc string. The scene parser,
// the resolved-scene JSON, the range checks with their messages and the
// docs/scene.md table are all generated from these lists
// (src/scene/scene_json.cpp, src/scene/scene.cpp, `foamjam fields`), so
// a new field is one line here and one member.
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"

namespace foamjam {

// A number in the docs and in range texts, short: 1e5, 0.05, 1000.
inline std::string fmt_bound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  // The exponent without its + and leading zeros (built char by char:
  // std::string::replace here trips GCC 12's -Wrestrict false positive).
  std::string s;
  for (const char* p = buf; *p; ++p) {
    s += *p;
    if (*p != 'e') continue;
    ++p;
    if (*p == '-') s += *p++;
    else if (*p == '+') ++p;
    while (*p == '0' && p[1]) ++p;
    s += p;
    break;
  }
  return s;
}

// An interval of allowed numbers; each end open or closed, infinite when
// not bounded. A finite interval end also excludes inf; NaN is never in.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;

  static Range any() { return {}; }  // any finite number
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Range at_least(double a) { return {a, std::numeric_limits<double>::infinity(), false, true}; }
  static Range above(double a) { return {a, std::numeric_limits<double>::infinity(), true, true}; }
  // Closed or open ends by the spelling of the interval: "[]", "[)", "(]", "()".
  static Range of(double a, double b, const char* ends) { return {a, b, ends[0] == '(', ends[1] == ')'}; }

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  bool bounded() const { return std::isfinite(lo) || std::isfinite(hi); }
  // "0 < key <= 1", "key > 0", "key >= 1" (a number bounded on no side
  // reads "a finite number").
  std::string text(const std::string& key) const {
    const bool l = std::isfinite(lo), h = std::isfinite(hi);
    if (l && h) return fmt_bound(lo) + (lo_open ? " < " : " <= ") + key + (hi_open ? " < " : " <= ") + fmt_bound(hi);
    if (l) return key + (lo_open ? " > " : " >= ") + fmt_bound(lo);
    if (h) return key + (hi_open ? " < " : " <= ") + fmt_bound(hi);
    return "a finite number";
  }
};

// A choice among a fixed list of names (a scene string field), held as
// its index into a static list: trivially copyable, so the structs the
// hot loops copy (the pair laws) can hold one, and compared by name.
struct Choice {
  const char* const* names = nullptr;
  unsigned count = 0, index = 0;
  Choice() = default;
  template <std::size_t N>
  constexpr Choice(const char* const (&n)[N], unsigned i = 0) : names(n), count(unsigned(N)), index(i) {}
  const char* name() const { return names[index]; }
  std::string str() const { return names[index]; }
  bool operator==(std::string_view n) const { return n == names[index]; }
  // The choice as its enum E, whose enumerators are in the order of the
  // names (each choice declares the two side by side).
  template <class E>
  E as() const { return E(index); }
  // Sets the choice by name in code (tests, benchmarks); input goes
  // through set() and the registry's message. An unknown name is a bug.
  Choice& operator=(std::string_view n) {
    if (!set(n)) throw std::invalid_argument("Choice: \"" + std::string(n) + "\" is not one of its names");
    return *this;
  }
  // Sets the choice by name; false (unchanged) when it is none of them.
  bool set(std::string_view n) {
    for (unsigned k = 0; k < count; ++k)
      if (n == names[k]) { index = k; return true; }
    return false;
  }
  std::vector<std::string> all() const { return {names, names + count}; }
};

template <class S>
using Member = std::variant<double S::*, long S::*, bool S::*, std::string S::*, std::vector<double> S::*,
                            std::optional<bool> S::*, Choice S::*>;

template <class S>
struct Field {
  std::string key;
  Member<S> member;
  std::string unit;                  // "<R>", "tau", "F0", "steps", ... ("" dimensionless)
  Range range = Range::any();        // numbers, integers and each element of a list
  std::vector<std::string> choices;  // strings: the allowed values
  std::string doc;
  std::string shown_default = {};    // docs: what the default is when not the member's value
  // Whether the field applies to this section's other values (checked and
  // written only then; nullptr: always).
  bool (*applies)(const S&) = nullptr;
  // When given: a scene that sets the field where it does not apply is
  // refused, naming this condition ("geometry.radii is \"triangular\"");
  // nullptr: it is accepted and unused (a field another choice may need).
  const char* applies_when = nullptr;
};

template <class S>
using Fields = std::vector<Field<S>>;

// A Choice field's allowed values are its member's names (the default
// struct's), so they are written once, with the member.
// (GCC 12 warns, for sections without a Choice, about the member access
// that get_if rules out: a false positive, silenced here only.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif
template <class S>
Fields<S> with_choices(Fields<S> f) {
  for (auto& x : f)
    if (auto m = std::get_if<Choice S::*>(&x.member); m && x.choices.empty()) {
      const S d{};
      x.choices = (d.**m).all();
    }
  return f;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// Declares a section's registry inside its struct: fields() returns the
// list (built once), whose entries name members as &S::member.
#define FOAMJAM_FIELDS(Self, ...)                      \
  static const ::foamjam::Fields<Self>& fields() {     \
    using S = Self;                                    \
    static const ::foamjam::Fields<S> f = ::foamjam::with_choices<S>({__VA_ARGS__}); \
    return f;                                          \
  }

// How a section of the scene is switched on:
//  always: an object of parameters, defaults when absent;
//  term: absent or false = off, an object = on with `on` set (a force term:
//    without a `forces` object the scene keeps the default terms);
//  toggle: as term, but absent keeps the default and true is on (walls);
//  optional: absent or false = not built, true or an object = built (an
//    analysis, held as std::optional<Spec>).
enum class SectionKind { always, term, toggle, optional };

// "expected one of \"a\", \"b\"": the choices a value may take, for messages.
inline std::string expected_one_of(const std::vector<std::string>& choices) {
  std::string r = "expected one of ";
  for (std::size_t k = 0; k < choices.size(); ++k) r += (k ? ", \"" : "\"") + choices[k] + "\"";
  return r;
}

// "expected 0 < eps <= 1 (in <R>)": what a field allows, for messages and docs.
template <class S>
std::string allowed(const Field<S>& f) {
  const bool integer = std::holds_alternative<long S::*>(f.member);
  if (!f.choices.empty()) return expected_one_of(f.choices);
  std::string r = "expected ";
  if (integer) r += f.range.bounded() ? "an integer " + f.range.text(f.key) : "an integer";
  else r += f.range.text(f.key);
  if (!f.unit.empty()) r += " (in " + f.unit + ")";
  return r;
}

// Throws InputError naming `path.key` when a value of spec is outside its
// field's range or choices (fields that do not apply are skipped).
template <class S>
void check_fields(const std::string& path, const S& spec) {
  for (const auto& f : S::fields()) {
    if (f.applies && !f.applies(spec)) continue;
    const std::string field = path + "." + f.key;
    std::visit(
        [&](auto m) {
          using T = std::decay_t<decltype(spec.*m)>;
          const T& v = spec.*m;
          if constexpr (std::is_same_v<T, double>) {
            if (!f.range.contains(v)) throw InputError(field, fmt_num(v), allowed(f));
          } else if constexpr (std::is_same_v<T, long>) {
            if (!f.range.contains(double(v))) throw InputError(field, std::to_string(v), allowed(f));
          } else if constexpr (std::is_same_v<T, Choice>) {
            if (v.index >= v.count) throw InputError(field, std::to_string(v.index), allowed(f));
          } else if constexpr (std::is_same_v<T, std::string>) {
            bool ok = f.choices.empty();
            for (const auto& c : f.choices) ok = ok || c == v;
            if (!ok) throw InputError(field, "\"" + v + "\"", allowed(f));
          } else if constexpr (std::is_same_v<T, std::vector<double>>) {
            for (std::size_t k = 0; k < v.size(); ++k)
              if (!f.range.contains(v[k])) throw InputError(field + "[" + std::to_string(k) + "]", fmt_num(v[k]), allowed(f));
          }
        },
        f.member);
  }
}

// A field's default (its value in `d`, a default-constructed S) as the
// docs show it.
template <class S>
std::string shown_default(const Field<S>& f, const S& d) {
  if (!f.shown_default.empty()) return f.shown_default;
  return std::visit(
      [&](auto m) -> std::string {
        using T = std::decay_t<decltype(d.*m)>;
        const T& v = d.*m;
        if constexpr (std::is_same_v<T, double>) return fmt_bound(v);
        else if constexpr (std::is_same_v<T, long>) return std::to_string(v);
        else if constexpr (std::is_same_v<T, bool>) return v ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>) return "\"" + v + "\"";
        else if constexpr (std::is_same_v<T, Choice>) return "\"" + v.str() + "\"";
        else if constexpr (std::is_same_v<T, std::optional<bool>>) return v ? (*v ? "true" : "false") : "";
        else {
          std::string s = "[";
          for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + fmt_bound(v[k]);
          return s + "]";
        }
      },
      f.member);
}

}  // namespace foamjam
