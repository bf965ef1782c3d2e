#pragma once
// The scene's `domain` section (DomainSpec): the registered domain kinds
// (scene/domain_kinds.hpp, scene/domains/), the chosen one and the
// dispatch to it. Registering a kind is its include and its entry in
// DomainKinds.
#include <string>
#include <utility>

#include "foamjam/scene/domain_kinds.hpp"
#include "foamjam/scene/domains/hopper.hpp"
#include "foamjam/scene/domains/lees_edwards.hpp"
#include "foamjam/scene/domains/obstacle_array.hpp"

namespace foamjam {

// The scene's `domain` section: the kind and its fields (those of the
// chosen kind apply; another kind's are refused). DomainKindList holds the
// list once: the kinds' names, the dispatch on the chosen one and the
// registry lifted from theirs.
namespace domain_detail {
template <class D, std::size_t I>
bool kind_is(const D& d) { return d.kind.index == I; }
template <class K>
const char* kind_condition() {
  static const std::string w = std::string("domain.kind is \"") + K::key + "\"";
  return w.c_str();
}
// Kind K's fields as fields of D (derived from K: a base's member pointer
// is a D member pointer), applying when kind I is chosen.
template <class D, std::size_t I, class K>
void lift(Fields<D>& out) {
  for (const auto& f : K::fields()) {
    Field<D> g;
    g.key = f.key;
    std::visit([&](auto m) { g.member = m; }, f.member);
    g.unit = f.unit;
    g.range = f.range;
    g.choices = f.choices;
    g.doc = std::string(K::key) + ": " + f.doc;
    g.shown_default = f.shown_default;
    g.applies = &kind_is<D, I>;
    g.applies_when = kind_condition<K>();
    out.push_back(std::move(g));
  }
}
}  // namespace domain_detail

template <class... K>
struct DomainKindList : K... {
  static constexpr std::size_t kCount = sizeof...(K);
  static constexpr const char* kKinds[kCount] = {K::key...};

 protected:
  template <class F>
  decltype(auto) visit_index(unsigned index, F& f) const { return visit_at<0, F, K...>(index, f); }
  template <class D>
  static Fields<D> lifted() {
    Fields<D> out;
    lift_each<D>(out, std::index_sequence_for<K...>{});
    return out;
  }

 private:
  template <std::size_t I, class F, class K0, class... Ks>
  decltype(auto) visit_at(unsigned index, F& f) const {
    if constexpr (sizeof...(Ks) == 0) return f(static_cast<const K0&>(*this));
    else return index == I ? f(static_cast<const K0&>(*this)) : visit_at<I + 1, F, Ks...>(index, f);
  }
  template <class D, std::size_t... I>
  static void lift_each(Fields<D>& out, std::index_sequence<I...>) {
    (domain_detail::lift<D, I, K>(out), ...);
  }
};

// The registered kinds, in the docs' order.
using DomainKinds =
    DomainKindList<ChannelDomain, PeriodicBoxDomain, ObstacleDomain, ConstrictionDomain, CouetteDomain, ObstacleArrayDomain,
                   LeesEdwardsDomain, HopperDomain>;

struct DomainSpec : DomainKinds {
  Choice kind{kKinds};
  // Calls f(k) with k the chosen kind's struct.
  template <class F>
  decltype(auto) visit(F&& f) const { return visit_index(kind.index, f); }
  template <class K>
  bool is() const { return kind == K::key; }
  template <class K>
  const K* as() const { return is<K>() ? static_cast<const K*>(this) : nullptr; }
  bool walled() const { return visit([](const auto& k) { return std::decay_t<decltype(k)>::kWalled; }); }
  const char* fixed_bubbles() const { return visit([](const auto& k) { return std::decay_t<decltype(k)>::kFixed; }); }
  template <class Sc>
  std::pair<double, double> blocked(const Sc& s) const { return visit([&](const auto& k) { return k.blocked(s); }); }
  template <class Sc>
  std::optional<std::pair<double, double>> box_for(const Sc& s, double gas, double phi, double aspect) const {
    return visit([&](const auto& k) { return k.box_for(s, gas, phi, aspect); });
  }
  template <class Sc>
  void check(const Sc& s) const { visit([&](const auto& k) { k.check(s); }); }
  template <class Sc>
  Domain build(Domain d, const Sc& s) const { return visit([&](const auto& k) { return k.build(d, s); }); }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc& s) const { visit([&](const auto& k) { k.backstops(fp, s); }); }
  template <class Sc>
  double packing_margin(const Sc& s) const { return visit([&](const auto& k) { return k.packing_margin(s); }); }
  template <class Sc>
  void append_fixed(const Domain& d, const Sc& s, Particles& p) const { visit([&](const auto& k) { k.append_fixed(d, s, p); }); }
  // The registry: `kind`, then every kind's fields, each applying when its
  // kind is chosen (two kinds may share a key: x).
  static const Fields<DomainSpec>& fields() {
    static const Fields<DomainSpec> f = [] {
      Fields<DomainSpec> out = with_choices<DomainSpec>(
          {{"kind", &DomainSpec::kind, "", {}, {},
            "the domain (docs/geometries.md): \"channel\" (the paper's), \"periodic_box\" (bulk), \"obstacle\", "
            "\"constriction\", \"couette\" (sheared walls), \"obstacle_array\" (a periodic lattice of obstacles), \"lees_edwards\" (bulk simple shear), \"hopper\" (a funnel draining under the body force); the chosen kind's fields below apply"}});
      const Fields<DomainSpec> kinds = lifted<DomainSpec>();
      out.insert(out.end(), kinds.begin(), kinds.end());
      return out;
    }();
    return f;
  }
};

}  // namespace foamjam
