#pragma once
// Bulk simple shear: the periodic box with Lees-Edwards (sliding-brick)
// boundaries across y (docs/geometries.md). The copy of the box above it
// is shifted along x by the offset shear_rate Ly t (mod Lx) and moves
// along x at U = shear_rate Ly, so the foam is sheared at shear_rate with
// no walls. A domain kind (scene/domain_kinds.hpp), registered in
// DomainKinds (scene/domain_spec.hpp).
#include "foamjam/scene/domain_kinds.hpp"

namespace foamjam {

struct LeesEdwardsDomain : DomainKindBase {
  static constexpr const char* key = "lees_edwards";
  static constexpr const char* doc =
      "bulk simple shear: periodic in x and y with Lees-Edwards boundaries across y, no walls (the flow curve without walls)";
  static constexpr bool kWalled = false;
  static constexpr const char* kFixed = "fixed bubbles";
  double shear_rate = 0.01;
  FOAMJAM_FIELDS(LeesEdwardsDomain,
      {"shear_rate", &S::shear_rate, "1/tau", Range::of(-1e3, 1e3, "[]"), {}, "gamma_dot: the copy of the box above moves at U = shear_rate Ly along x, its offset U t mod Lx (0: the periodic box through the same code)"})
  template <class Sc>
  void check(const Sc& s) const {
    PeriodicBoxDomain{}.check(s);
    if (s.dynamics.implicit())
      throw InputError("domain.kind", "\"lees_edwards\"",
                       "Lees-Edwards boundaries need an explicit integrator (dynamics.integrator \"crank_nicolson_pc\" or "
                       "\"euler\"), not \"" + s.dynamics.integrator.str() + "\": the implicit solve does not carry the images' velocity");
    // What reads raw positions or velocities as the box's: across the
    // sheared boundary they are an image's (docs/geometries.md).
    auto refuse = [](bool given, const char* field, const char* why) {
      if (given) throw InputError(field, "given with domain.kind \"lees_edwards\"", why);
    };
    const auto& a = s.analysis;
    refuse(bool(a.msd), "analysis.msd", "its unwrapped x jumps by the images' offset across y; not measured under Lees-Edwards boundaries");
    refuse(bool(a.neighbour_changes), "analysis.neighbour_changes", "its triangulation's periodic images are not sheared; not measured under Lees-Edwards boundaries");
    refuse(bool(a.flux), "analysis.flux", "a flux through sections along x is the shear flow's own mean; use the bulk_shear results");
    refuse(bool(a.jam), "analysis.jam", "the mean v_x of a sheared box is the images' shift, not a flow to jam; use the bulk_shear results");
    refuse(bool(a.autocorrelation), "analysis.autocorrelation", "its fluctuations read v_x without the images' shift; not measured under Lees-Edwards boundaries");
    refuse(bool(a.field), "analysis.field", "its grid reads v_x without the images' shift; not measured under Lees-Edwards boundaries");
  }
  template <class Sc>
  Domain build(Domain d, const Sc&) const {
    d = d.periodic_in_y();
    d.lees_edwards = true;
    d.le_rate = shear_rate;
    d.le_U = shear_rate * d.Ly;
    return d;
  }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc&) const { fp.boundary.walls.kb = 0.0; }
};

}  // namespace foamjam
