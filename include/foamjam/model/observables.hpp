#pragma once
// The observable columns of the domain's boundaries, one struct each: when
// it applies (from the runtime domain, never a kind's name), its columns
// with their H5MD units, and its values from the state's BoundarySample.
// The run's observable set (src/sim/run.cpp) folds over the list after the
// energies' and the drive's columns, so a new boundary's observables are a
// struct here.
#include <tuple>
#include <vector>

#include "foamjam/model/system.hpp"

namespace foamjam {

struct ObservableColumn {
  const char* name;
  const char* unit;
};

// The total force on the fixed bubbles (walls, an obstacle's ring).
struct FixedForceObservables {
  static bool on(const System& s) { return s.p.size() > s.p.n_mobile; }
  static constexpr ObservableColumn columns[] = {{"wall_force_x", "F0"}, {"wall_force_y", "F0"}};
  static void values(const BoundarySample& b, double, std::vector<double>& r) {
    r.push_back(b.wall_fx);
    r.push_back(b.wall_fy);
  }
};

// The obstacle's part of it: drag along x, lift along y.
struct ObstacleObservables {
  static bool on(const System& s) { return s.domain.has_obstacle; }
  static constexpr ObservableColumn columns[] = {{"obstacle_drag", "F0"}, {"obstacle_lift", "F0"}};
  static void values(const BoundarySample& b, double, std::vector<double>& r) {
    r.push_back(b.obstacle_fx);
    r.push_back(b.obstacle_fy);
  }
};

// Sheared walls: the shear stress each row exerts, sigma_top = -F_top,x / Lx
// and sigma_bottom = F_bottom,x / Lx (equal in a steady state).
struct ShearObservables {
  static bool on(const System& s) { return s.domain.wall_speed != 0; }
  static constexpr ObservableColumn columns[] = {{"shear_stress_top", "F0/<R>"}, {"shear_stress_bottom", "F0/<R>"}};
  static void values(const BoundarySample& b, double Lx, std::vector<double>& r) {
    r.push_back(-b.top_fx / Lx);
    r.push_back(b.bottom_fx / Lx);
  }
};

using BoundaryObservables = std::tuple<FixedForceObservables, ObstacleObservables, ShearObservables>;

}  // namespace foamjam
