#pragma once
// Private: every listed pair's force by part (contact, attraction,
// viscous), from the evaluators the pair loop calls (forces/terms.hpp),
// and the walls' backstop on each mobile bubble. The owner of how the
// virial reads the forces: the stress analysis and the frames' per-bubble
// stress both walk them here.
#include <cstdint>

#include "foamjam/forces/terms.hpp"
#include "foamjam/model/system.hpp"

namespace foamjam::analysis_detail {

// f(i, j, dx, dy, F) for each listed pair within reach with distinct
// centres: r = r_i - r_j = (dx, dy) (minimum image), F[part][0..1] the force
// on i from j by part (StressPart), -F on j.
template <class Fn>
void for_each_pair_force(const System& sys, Fn&& f) {
  const auto& fp = sys.ff.params();
  const auto& p = sys.p;
  const unsigned m = fp.mask;
  sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double dx, double dy, double d, double delta, double Rs) {
    if (!(d > 0) || delta < -fp.range) return;  // coincident centres carry no virial (r = 0)
    const double inv_Rs = 1 / Rs, nx = dx / d, ny = dy / d;
    double fn[2] = {0.0, 0.0};  // by part: contact, attraction
    each_normal_force(fp, m, delta, inv_Rs, [&](StressPart part, double v) { fn[int(part)] += v; });
    const double g = viscous_coefficient(fp, m, delta);
    const double F[3][2] = {{fn[0] * nx, fn[0] * ny}, {fn[1] * nx, fn[1] * ny}, {-g * ((p.vx[i] - p.vx[j]) - sys.domain.image_dvx(p.y[i] - p.y[j])), -g * (p.vy[i] - p.vy[j])}};
    f(i, j, dx, dy, F);
  });
}

// f(i, fy, line) for each mobile bubble the walls' backstop pushes: fy
// its force, line the wall line (y) it pushes from.
template <class Fn>
void for_each_backstop_force(const System& sys, Fn&& f) {
  const WallBackstop& walls = sys.ff.params().boundary.walls;
  if (!walls.on()) return;
  const auto& p = sys.p;
  for (std::size_t i = 0; i < p.n_mobile; ++i) {
    const double fy = walls.fy(sys.domain, p.y[i], p.radius[i]);
    if (fy == 0) continue;
    f(i, fy, fy > 0 ? sys.domain.wall_lo() : sys.domain.wall_hi());
  }
}

}  // namespace foamjam::analysis_detail
