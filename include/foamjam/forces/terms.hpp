#pragma once
// The pair terms of the bubble model (docs/model.md), one small evaluator each.
// Pair geometry: d = |r_i - r_j|, n = (r_i - r_j)/d, Rs = R_i + R_j,
// overlap delta = Rs - d (> 0 overlapping, < 0 a gap of -delta).
// A conservative term returns the normal force on i along n (positive
// pushes i away from j) and its pair energy; a viscous term returns the
// coefficient g such that the force on i is -g (v_i - v_j).
// All are symmetric in (i, j), so the force on j is the exact negation.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include "foamjam/core/fields.hpp"
#include "foamjam/forces/boundary.hpp"

namespace foamjam {

// What one pair contributes to the sampled energies (ForceParams::energy):
// each conservative law adds its own column (PairLaw::add_energy).
struct PairEnergy {
  double elastic = 0, attractive = 0, well = 0;
  bool contact = false, band = false;
};

// A pair law is one struct, the single source of everything about it:
//  key, doc     its scene section forces.<key> (and `on`, its parameters
//               and their registry, FOAMJAM_FIELDS), from which the parser,
//               the resolved scene, the range checks and docs/scene.md follow;
//  kind         conservative (force, energy, stiffness) or viscous
//               (coefficient g: the force on i is -g (v_i - v_j));
//  part         which part of the stress analysis its force belongs to;
//  kVariantBits variants compiled separately (the attraction's cutoff, the
//               repulsion's law), chosen at run time by variant();
//  bind(ctx)    its derived constants (alpha F0, 1/eps^2, ...), set before
//               use from its fields and the scene's force scale;
//  reach()      how far beyond contact it acts (0: contact only);
//  active(delta), force<V>, energy (add_energy<V>: its energy column),
//  stiffness<V> (max |dF/d delta| where it acts at this delta, for the
//  stability bounds), coefficient (viscous).
// PairLaws lists them. The term mask, the pair loop, the stability bounds,
// the implicit matrix, the stress split, the energies and the scene walk
// that list, so a new law is its struct and its entry there.
enum class LawKind { conservative, viscous };
enum class StressPart : int { contact = 0, attraction = 1, viscous = 2 };  // the stress analysis' parts

// A law's formulas and the sums over the laws run inside the pair loop's
// SIMD lanes: every step of them must inline, or GCC leaves the loop
// scalar, hence always_inline and plain folds over index sequences.
#define FOAMJAM_LANE __attribute__((always_inline)) inline

// What a law's derived constants may depend on beyond its own fields.
struct LawContext {
  double F0 = 1.0;  // forces.repulsion.F0: the force scale of every law
};

// Repulsion for delta > 0, k_r = F0/Rs; the law (variant) is a scene choice.
//  harmonic (paper, variant 0): F = k_r delta n, E = k_r delta^2 / 2,
//    dF/d delta = k_r.
//  hertz (variant 1): F = F0 (delta/Rs)^(3/2) n, E = (2/5) F0 delta
//    (delta/Rs)^(3/2) (energy ~ delta^(5/2): the law of emulsions and 3D-like
//    contacts), dF/d delta = (3/2) k_r (delta/Rs)^(1/2); equal to the
//    harmonic law at delta = Rs, softer below. The max() keeps the root
//    finite where the law is inactive (the pair loop evaluates it
//    branch-free and discards it there).
struct Repulsion {
  static constexpr const char* key = "repulsion";
  static constexpr const char* doc = "F = k_r delta n (harmonic) or F0 (delta/Rs)^(3/2) n (hertz), k_r = F0/Rs, Rs = R_i+R_j, for delta > 0";
  static constexpr LawKind kind = LawKind::conservative;
  static constexpr StressPart part = StressPart::contact;
  static constexpr unsigned kVariantBits = 1;  // the law: 0 harmonic, 1 hertz
  bool on = true;
  double F0 = 1.0;
  static constexpr const char* kLaws[] = {"harmonic", "hertz"};
  Choice law{kLaws};
  unsigned variant() const { return law.index; }
  void bind(const LawContext&) {}
  double reach() const { return 0; }
  FOAMJAM_LANE bool active(double delta) const { return delta > 0; }
  template <unsigned V>
  FOAMJAM_LANE double force(double delta, double inv_Rs) const {
    if constexpr (V == 1) {
      const double u = delta * inv_Rs, x = u > 0 ? u : 0.0;
      return F0 * x * std::sqrt(x);
    }
    return F0 * inv_Rs * delta;
  }
  template <unsigned V>
  FOAMJAM_LANE double energy(double delta, double inv_Rs) const {
    if constexpr (V == 1) {
      const double x = std::max(delta * inv_Rs, 0.0);
      return 0.4 * F0 * delta * x * std::sqrt(x);
    }
    return 0.5 * F0 * inv_Rs * delta * delta;
  }
  template <unsigned V>
  FOAMJAM_LANE double stiffness(double delta, double inv_Rs) const {
    if constexpr (V == 1) return 1.5 * F0 * inv_Rs * std::sqrt(std::max(delta * inv_Rs, 0.0));
    return F0 * inv_Rs;
  }
  template <unsigned V>
  void add_energy(double delta, double inv_Rs, PairEnergy& e) const {
    e.elastic = energy<V>(delta, inv_Rs);
    e.contact = true;
  }
  FOAMJAM_FIELDS(Repulsion,
      {"F0", &S::F0, "", Range::positive(), {}, "repulsion strength, k_r = F0/(R_i+R_j) (also scales k_a and the drive's unit)"},
      {"law", &S::law, "", {}, {}, "\"harmonic\": the paper's k_r delta (energy ~ delta^2); \"hertz\": F0 (delta/Rs)^(3/2) (energy ~ delta^(5/2), emulsions; the attraction keeps k_a = alpha k_r)"})
};

// Attraction in the band -eps <= delta <= 0, k_a = alpha k_r; the cutoff
// (variant 1: smooth) is a scene choice.
//  hard (paper): F = k_a delta n, jumping from -k_a eps to 0 at the cutoff.
//    E = k_a delta^2 / 2 (the paper's "attractive energy"). The pair
//    potential U = E - k_a eps^2/2 inside the band, 0 outside, is
//    continuous, so the force is conservative (-dU/dr) away from the kink.
//    |dF/d delta| = k_a.
//  smooth (foamjam's alternative): F = k_a delta (1 - delta^2/eps^2) n,
//    continuous, equal to the hard force to first order near contact and
//    tapering to 0 at the cutoff; E = k_a (delta^2/2 - delta^4/(4 eps^2)),
//    and U = E - k_a eps^2/4 is C^1 at the cutoff. dF/d delta =
//    k_a (1 - 3 delta^2/eps^2), largest in size (2 k_a) at the band edge.
// Both E vanish at contact; well depth W = E(-eps) (hard: k_a eps^2/2,
// smooth: k_a eps^2/4) is released when a pair leaves the band.
struct Attraction {
  static constexpr const char* key = "attraction";
  static constexpr const char* doc = "F = k_a delta n in the band -eps <= delta <= 0, k_a = alpha k_r";
  static constexpr LawKind kind = LawKind::conservative;
  static constexpr StressPart part = StressPart::attraction;
  static constexpr unsigned kVariantBits = 1;  // the cutoff: 0 hard, 1 smooth
  bool on = false;
  double alpha = 1.0, eps = 0.1;
  static constexpr const char* kCutoffs[] = {"hard", "smooth"};
  Choice cutoff{kCutoffs};
  // Derived (bind): alpha F0 and 1/eps^2.
  double ka0 = 1.0, inv_eps2 = 100.0;
  Attraction() = default;
  Attraction(double F0, double alpha_, double eps_) : on(true), alpha(alpha_), eps(eps_) { bind({F0}); }
  bool smooth() const { return cutoff.index == 1; }
  unsigned variant() const { return cutoff.index; }
  void bind(const LawContext& c) { ka0 = alpha * c.F0; inv_eps2 = 1.0 / (eps * eps); }
  double reach() const { return eps; }
  FOAMJAM_LANE bool active(double delta) const { return (delta <= 0) & (delta >= -eps); }
  template <unsigned V>
  FOAMJAM_LANE double force(double delta, double inv_Rs) const {
    double f = ka0 * inv_Rs * delta;
    if constexpr (V == 1) f *= 1.0 - delta * delta * inv_eps2;
    return f;
  }
  template <unsigned V>
  FOAMJAM_LANE double energy(double delta, double inv_Rs) const {
    const double ka = ka0 * inv_Rs, d2 = delta * delta;
    if constexpr (V == 1) return ka * (0.5 * d2 - 0.25 * d2 * d2 * inv_eps2);
    return 0.5 * ka * d2;
  }
  template <unsigned V>
  FOAMJAM_LANE double well(double inv_Rs) const { return (V == 1 ? 0.25 : 0.5) * (ka0 * inv_Rs) * eps * eps; }
  template <unsigned V>
  FOAMJAM_LANE double stiffness(double, double inv_Rs) const { return (V == 1 ? 2.0 : 1.0) * (ka0 * inv_Rs); }
  template <unsigned V>
  void add_energy(double delta, double inv_Rs, PairEnergy& e) const {
    e.attractive = energy<V>(delta, inv_Rs);
    e.well = well<V>(inv_Rs);
    e.band = true;
  }
  FOAMJAM_FIELDS(Attraction,
      {"alpha", &S::alpha, "", Range::of(0, 1e3, "[)"), {}, "attraction relative to repulsion, k_a = alpha k_r"},
      {"eps", &S::eps, "<R>", Range::of(0, 1, "(]"), {}, "band width -eps <= delta <= 0 (paper: a tenth of <R>)"},
      {"cutoff", &S::cutoff, "", {}, {}, "\"hard\": the paper's jump to 0 at -eps; \"smooth\": k_a delta (1 - delta^2/eps^2) (docs/model-choices.md)"})
};

// Contact viscosity: F = -b (v_i - v_j) for delta > 0.
struct ViscousContact {
  static constexpr const char* key = "viscous";
  static constexpr const char* doc = "contact viscosity -b (v_i - v_j) for delta > 0";
  static constexpr LawKind kind = LawKind::viscous;
  static constexpr StressPart part = StressPart::viscous;
  static constexpr unsigned kVariantBits = 0;
  bool on = true;
  double b = 1.0;
  unsigned variant() const { return 0; }
  void bind(const LawContext&) {}
  double reach() const { return 0; }
  FOAMJAM_LANE bool active(double delta) const { return delta > 0; }
  FOAMJAM_LANE double coefficient(double) const { return b; }
  FOAMJAM_FIELDS(ViscousContact,
      {"b", &S::b, "", Range::positive(), {}, "viscous constant of -b (v_i - v_j) for delta > 0"})
};

// Extended viscosity: F = -b (v_i - v_j) eta/(eta - delta) for
// -eps_v <= delta <= 0 (equal to the contact value at delta = 0). The
// min() keeps the formula finite where the law is inactive (the pair
// loop evaluates it branch-free and discards it there).
struct ViscousExtended {
  static constexpr const char* key = "viscous_extended";
  static constexpr const char* doc = "-b (v_i - v_j) eta/(eta - delta) for -eps_v <= delta <= 0";
  static constexpr LawKind kind = LawKind::viscous;
  static constexpr StressPart part = StressPart::viscous;
  static constexpr unsigned kVariantBits = 0;
  bool on = true;
  double b = 1.0, eta = 0.05, eps_v = 0.1;
  double b_eta = 0.05;  // derived (bind): b eta
  ViscousExtended() = default;
  ViscousExtended(double b_, double eta_, double eps_v_) : b(b_), eta(eta_), eps_v(eps_v_) { bind({}); }
  unsigned variant() const { return 0; }
  void bind(const LawContext&) { b_eta = b * eta; }
  double reach() const { return eps_v; }
  FOAMJAM_LANE bool active(double delta) const { return (delta <= 0) & (delta >= -eps_v); }
  FOAMJAM_LANE double coefficient(double delta) const { return b_eta / (eta - std::min(delta, 0.0)); }
  FOAMJAM_FIELDS(ViscousExtended,
      {"b", &S::b, "", Range::positive(), {}, "its viscous constant"},
      {"eta", &S::eta, "<R>", Range::of(0, 10, "(]"), {}, "the paper's \"small non-zero parameter\" (foamjam's choice; the paper gives none)"},
      {"eps_v", &S::eps_v, "<R>", Range::of(0, 1, "[]"), {}, "its reach (foamjam's choice: = eps)"})
};

// The pair laws of a scene (Scene::forces) and of a force evaluation
// (ForceParams), in the docs' order. all() is the list every generic walk
// folds over; a new law is a member and its entry in all().
struct PairLaws {
  Repulsion repulsion;
  Attraction attraction;
  ViscousContact viscous;
  ViscousExtended viscous_extended;
  auto all() { return std::tie(repulsion, attraction, viscous, viscous_extended); }
  auto all() const { return std::tie(repulsion, attraction, viscous, viscous_extended); }
  // Trivially copyable (the pair loop keeps a local copy: a law's choices
  // are Choice, not strings, or GCC stops vectorising the loop).
  // The derived constants of every law (call after setting parameters).
  void bind() {
    const LawContext c{repulsion.F0};
    std::apply([&](auto&... l) { (l.bind(c), ...); }, all());
  }
};

static_assert(std::is_trivially_copyable_v<PairLaws>, "a pair law holds a string: use Choice (see PairLaws)");

// The term mask: per law in list order one bit "on" followed by its
// variant bits. The step is compiled for each canonical mask (variant bits
// zero where the law is off): src/forces/force_field.cpp.
namespace law_detail {
template <class T>
struct decay_tuple;
template <class... T>
struct decay_tuple<std::tuple<T...>> { using type = std::tuple<std::decay_t<T>...>; };
}  // namespace law_detail
using PairLawTypes = typename law_detail::decay_tuple<decltype(std::declval<const PairLaws&>().all())>::type;
inline constexpr std::size_t kPairLaws = std::tuple_size_v<PairLawTypes>;

template <std::size_t K>
constexpr unsigned law_shift() {
  if constexpr (K == 0) return 0;
  else return law_shift<K - 1>() + 1 + std::tuple_element_t<K - 1, PairLawTypes>::kVariantBits;
}
template <class L, std::size_t K = 0>
constexpr std::size_t law_index() {
  static_assert(K < kPairLaws, "not a pair law of PairLaws");
  if constexpr (std::is_same_v<std::tuple_element_t<K, PairLawTypes>, L>) return K;
  else return law_index<L, K + 1>();
}
template <class L>
inline constexpr unsigned kOnBit = 1u << law_shift<law_index<L>()>();
template <class L>
inline constexpr unsigned kVariantMask = ((1u << L::kVariantBits) - 1u) << (law_shift<law_index<L>()>() + 1);
template <class L>
constexpr unsigned variant_of(unsigned m) { return (m & kVariantMask<L>) >> (law_shift<law_index<L>()>() + 1); }
template <class L>
unsigned law_bits(const L& l) { return l.on ? kOnBit<L> | (l.variant() << (law_shift<law_index<L>()>() + 1)) : 0u; }

inline constexpr unsigned kTermMaskCount = 1u << law_shift<kPairLaws>();
inline constexpr unsigned kRepulsion = kOnBit<Repulsion>;
inline constexpr unsigned kAttraction = kOnBit<Attraction>;
inline constexpr unsigned kAttractionSmooth = kVariantMask<Attraction>;  // with kAttraction: the smooth cutoff
inline constexpr unsigned kViscous = kOnBit<ViscousContact>;
inline constexpr unsigned kViscousExtended = kOnBit<ViscousExtended>;

// The bits (on and variant) of the laws of one kind, as a mask.
template <LawKind Kind, std::size_t... K>
constexpr unsigned laws_of_kind(std::index_sequence<K...>) {
  using T = PairLawTypes;
  return ((std::tuple_element_t<K, T>::kind == Kind
               ? kOnBit<std::tuple_element_t<K, T>> | kVariantMask<std::tuple_element_t<K, T>>
               : 0u) | ... | 0u);
}
inline constexpr unsigned kConservativeTerms = laws_of_kind<LawKind::conservative>(std::make_index_sequence<kPairLaws>{});
inline constexpr unsigned kViscousTerms = laws_of_kind<LawKind::viscous>(std::make_index_sequence<kPairLaws>{});

// Variant bits cleared where a law is off: the mask the step is compiled for.
template <std::size_t... K>
constexpr unsigned canonical_mask(unsigned m, std::index_sequence<K...>) {
  using T = PairLawTypes;
  m &= kTermMaskCount - 1;
  ((m &= (m & kOnBit<std::tuple_element_t<K, T>>) ? ~0u : ~kVariantMask<std::tuple_element_t<K, T>>), ...);
  return m;
}
constexpr unsigned canonical_mask(unsigned m) { return canonical_mask(m, std::make_index_sequence<kPairLaws>{}); }
// The scene's mask: the bits of the laws that are on.
inline unsigned term_mask(const PairLaws& laws) {
  return std::apply([](const auto&... l) { return (law_bits(l) | ... | 0u); }, laws.all());
}
// The reach of the laws that are on beyond contact (0: contact only).
inline double law_reach(const PairLaws& laws) {
  double r = 0;
  std::apply([&](const auto&... l) { ((r = l.on ? std::max(r, l.reach()) : r), ...); }, laws.all());
  return r;
}


// A law's formulas at the variant mask m selects (a constant where m is:
// the pair loop's template mask).
template <class L>
FOAMJAM_LANE double law_force(const L& law, unsigned m, double delta, double inv_Rs) {
  if constexpr (L::kVariantBits == 0) return law.template force<0>(delta, inv_Rs);
  else return variant_of<L>(m) ? law.template force<1>(delta, inv_Rs) : law.template force<0>(delta, inv_Rs);
}
template <class L>
FOAMJAM_LANE double law_stiffness(const L& law, unsigned m, double delta, double inv_Rs) {
  if constexpr (L::kVariantBits == 0) return law.template stiffness<0>(delta, inv_Rs);
  else return variant_of<L>(m) ? law.template stiffness<1>(delta, inv_Rs) : law.template stiffness<0>(delta, inv_Rs);
}
template <class L>
FOAMJAM_LANE void law_energy(const L& law, unsigned m, double delta, double inv_Rs, PairEnergy& e) {
  if constexpr (L::kVariantBits == 0) law.template add_energy<0>(delta, inv_Rs, e);
  else if (variant_of<L>(m)) law.template add_energy<1>(delta, inv_Rs, e);
  else law.template add_energy<0>(delta, inv_Rs, e);
}

// The sums over the laws enabled in mask m: the one place the laws
// combine. The pair loop passes its compile-time mask (the tests on m
// fold away, so only the scene's terms are compiled in); the stability
// bounds, the implicit matrix and the stress pass the scene's mask.
namespace law_detail {
template <class L>
FOAMJAM_LANE void select_force(const L& law, unsigned m, double delta, double inv_Rs, double& fn) {
  if constexpr (L::kind == LawKind::conservative)
    if (m & kOnBit<L>) {
      const double f = law_force(law, m, delta, inv_Rs);
      fn = law.active(delta) ? f : fn;
    }
}
template <class L>
FOAMJAM_LANE void select_coefficient(const L& law, unsigned m, double delta, double& g) {
  if constexpr (L::kind == LawKind::viscous)
    if (m & kOnBit<L>) {
      const double c = law.coefficient(delta);
      g = law.active(delta) ? c : g;
    }
}
template <class L>
FOAMJAM_LANE void add_stiffness(const L& law, unsigned m, double delta, double inv_Rs, double& k) {
  if constexpr (L::kind == LawKind::conservative)
    if ((m & kOnBit<L>) && law.active(delta)) k += law_stiffness(law, m, delta, inv_Rs);
}
template <class L>
FOAMJAM_LANE void add_energy(const L& law, unsigned m, double delta, double inv_Rs, PairEnergy& e) {
  if constexpr (L::kind == LawKind::conservative)
    if ((m & kOnBit<L>) && law.active(delta)) law_energy(law, m, delta, inv_Rs, e);
}
template <class L, class F>
inline void part_force(const L& law, unsigned m, double delta, double inv_Rs, F& f) {
  if constexpr (L::kind == LawKind::conservative)
    if ((m & kOnBit<L>) && law.active(delta)) f(L::part, law_force(law, m, delta, inv_Rs));
}
template <std::size_t... K>
FOAMJAM_LANE double normal_force(const PairLaws& laws, unsigned m, double delta, double inv_Rs, std::index_sequence<K...>) {
  const auto t = laws.all();
  double fn = 0;
  (select_force(std::get<K>(t), m, delta, inv_Rs, fn), ...);
  return fn;
}
template <std::size_t... K>
FOAMJAM_LANE double viscous_coefficient(const PairLaws& laws, unsigned m, double delta, std::index_sequence<K...>) {
  const auto t = laws.all();
  double g = 0;
  (select_coefficient(std::get<K>(t), m, delta, g), ...);
  return g;
}
template <std::size_t... K>
FOAMJAM_LANE double stiffness(const PairLaws& laws, unsigned m, double delta, double inv_Rs, std::index_sequence<K...>) {
  const auto t = laws.all();
  double k = 0;
  (add_stiffness(std::get<K>(t), m, delta, inv_Rs, k), ...);
  return k;
}
template <std::size_t... K>
FOAMJAM_LANE PairEnergy pair_energy(const PairLaws& laws, unsigned m, double delta, double inv_Rs, std::index_sequence<K...>) {
  const auto t = laws.all();
  PairEnergy e;
  (add_energy(std::get<K>(t), m, delta, inv_Rs, e), ...);
  return e;
}
template <class F, std::size_t... K>
inline void each_normal_force(const PairLaws& laws, unsigned m, double delta, double inv_Rs, F& f, std::index_sequence<K...>) {
  const auto t = laws.all();
  (part_force(std::get<K>(t), m, delta, inv_Rs, f), ...);
}
}  // namespace law_detail

// The normal force on i along n. The conservative laws' ranges do not
// overlap (repulsion delta > 0, attraction delta <= 0), so at most one
// acts: a select, not a sum (one masked blend per law in the pair loop's
// SIMD lanes, not an add).
FOAMJAM_LANE double normal_force(const PairLaws& laws, unsigned m, double delta, double inv_Rs) {
  return law_detail::normal_force(laws, m, delta, inv_Rs, std::make_index_sequence<kPairLaws>{});
}
// The viscous coefficient g of a pair (0 when no viscous law acts): the
// force on i is -g (v_i - v_j). The viscous laws' ranges do not overlap.
FOAMJAM_LANE double viscous_coefficient(const PairLaws& laws, unsigned m, double delta) {
  return law_detail::viscous_coefficient(laws, m, delta, std::make_index_sequence<kPairLaws>{});
}
// max |dF_n/d delta| of the conservative laws acting at delta.
FOAMJAM_LANE double stiffness(const PairLaws& laws, unsigned m, double delta, double inv_Rs) {
  return law_detail::stiffness(laws, m, delta, inv_Rs, std::make_index_sequence<kPairLaws>{});
}
FOAMJAM_LANE PairEnergy pair_energy(const PairLaws& laws, unsigned m, double delta, double inv_Rs) {
  return law_detail::pair_energy(laws, m, delta, inv_Rs, std::make_index_sequence<kPairLaws>{});
}
// Calls f(part, F_n) for each conservative law acting at delta (the
// stress split).
template <class F>
inline void each_normal_force(const PairLaws& laws, unsigned m, double delta, double inv_Rs, F&& f) {
  law_detail::each_normal_force(laws, m, delta, inv_Rs, f, std::make_index_sequence<kPairLaws>{});
}

// One-body terms: a force on each mobile bubble from its own state, not
// from a pair. Each is one struct: its scene section (key, doc, `on`, its
// parameters with their registry, as a scene section's), force() added to
// the bubble's force start and coefficient(), its share of the diagonal of
// the viscous coupling (the stability bounds and the implicit scheme's
// matrix; 0 for a term that does not depend on v). BodyTerms lists them:
// the scene (forces.<key>), the force start (ForceStart), the stability
// bounds, the implicit matrix and the observables (<key>_power) walk that
// list, so a new one-body term is its struct and its entry in the list.
// They act only where the drive does (EvalRequest::drive: runs, not the
// minimiser), and a scene without one compiles the start loops without them.

// Plate drag: F_i = -b_p (v_i - v_bg(y_i)), the friction of a quasi-2D foam
// against its confining plates; with a background flow v_bg it is the
// mean-field (drag against an imposed affine flow) variant of the bubble
// model. v_bg = (vx_bg + shear_rate (y - Ly/2), vy_bg).
struct PlateDrag {
  static constexpr const char* key = "plate_drag";
  static constexpr const char* doc = "one-body drag -b_p (v_i - v_bg) against the confining plates, v_bg = (vx_bg + shear_rate (y - Ly/2), vy_bg)";
  bool on = false;
  double b_p = 1.0, vx_bg = 0.0, vy_bg = 0.0, shear_rate = 0.0;
  double coefficient() const { return b_p; }
  // y_mid = y - Ly/2.
  void force(double y_mid, double vx, double vy, double& fx, double& fy) const {
    fx -= b_p * (vx - (vx_bg + shear_rate * y_mid));
    fy -= b_p * (vy - vy_bg);
  }
  FOAMJAM_FIELDS(PlateDrag,
      {"b_p", &S::b_p, "b", Range::positive(), {}, "drag coefficient per bubble"},
      {"vx_bg", &S::vx_bg, "<R>/tau", Range::any(), {}, "background velocity along x (at y = Ly/2)"},
      {"vy_bg", &S::vy_bg, "<R>/tau", Range::any(), {}, "background velocity along y"},
      {"shear_rate", &S::shear_rate, "1/tau", Range::any(), {}, "background shear d v_bg,x / dy"})
};

using BodyTerms = std::tuple<PlateDrag>;
inline constexpr std::size_t kBodyTerms = std::tuple_size_v<BodyTerms>;

inline bool any_on(const BodyTerms& b) {
  return std::apply([](const auto&... t) { return (t.on || ...); }, b);
}
// Sum of the terms' coefficients (0 when none is on).
inline double body_coefficient(const BodyTerms& b) {
  return std::apply([](const auto&... t) { return ((t.on ? t.coefficient() : 0.0) + ... + 0.0); }, b);
}
// Adds the force of every term that is on to (fx, fy).
inline void body_force(const BodyTerms& b, double y_mid, double vx, double vy, double& fx, double& fy) {
  std::apply([&](const auto&... t) { ((t.on ? t.force(y_mid, vx, vy, fx, fy) : void()), ...); }, b);
}
// Each term's force on one bubble (0 for a term that is off), in list order.
inline std::array<std::array<double, 2>, kBodyTerms> body_forces(const BodyTerms& b, double y_mid, double vx, double vy) {
  std::array<std::array<double, 2>, kBodyTerms> out{};
  std::size_t k = 0;
  std::apply([&](const auto&... t) { ((t.on ? t.force(y_mid, vx, vy, out[k][0], out[k][1]) : void(), ++k), ...); }, b);
  return out;
}

// The terms of one scene with their parameters: the step context of forces.
struct ForceParams : PairLaws {
  unsigned mask = 0;
  double range = 0;       // max interaction reach beyond contact: delta >= -range
  // Drive: F_p x_hat on mobile bubbles with 0 <= x mod Lx < edge. The
  // paper's inlet drive has edge = H; the body force edge = +inf (every
  // mobile bubble); the plug drive moves edge at each evaluation so that it
  // holds its N_d bubbles (System::set_drive).
  bool drive = false;
  double F_p = 0;         // per-bubble force [F0]
  double H = 0;           // inlet length [<R>] (also the origin of x')
  double edge = 0;        // driven where x mod Lx < edge [<R>]
  // The boundaries' backstops (forces/boundary.hpp), as the domain kind
  // sets them (DomainSpec::backstops).
  BoundaryForces boundary;
  BodyTerms body;  // the one-body terms, as the scene gives them
};

inline double viscous_coefficient(const ForceParams& fp, double delta) { return viscous_coefficient(fp, fp.mask, delta); }

}  // namespace foamjam
