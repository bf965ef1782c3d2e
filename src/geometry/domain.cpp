#include "foamjam/geometry/domain.hpp"

#include <algorithm>
#include <cmath>

#include "foamjam/core/format.hpp"

namespace foamjam {

std::string Domain::escape_reason(double y) const {
  return "it escaped the channel (y = " + fmt_num(y, 6) + ", walls at 0 and " + fmt_num(Ly, 6) + ")";
}

void Domain::append_wall_bubbles(Particles& p, double r) const {
  const std::size_t nw = std::max<std::size_t>(1, std::size_t(std::ceil(Lx / (2 * r) - 1e-12)));
  const double spacing = Lx / double(nw);
  std::uint32_t next_id = 0;
  for (auto v : p.id) next_id = std::max(next_id, v + 1);
  const std::size_t n0 = p.size();
  p.resize(n0 + 2 * nw);
  for (std::size_t row = 0; row < 2; ++row) {
    for (std::size_t k = 0; k < nw; ++k) {
      const std::size_t i = n0 + row * nw + k;
      p.x[i] = (double(k) + 0.5) * spacing;
      p.y[i] = row == 0 ? wall_lo() : wall_hi();
      p.radius[i] = r;
      p.vx[i] = wall_velocity(p.y[i]);
      p.vy[i] = p.fx[i] = p.fy[i] = 0;
      p.id[i] = next_id++;
    }
  }
}

void Domain::append_obstacle_bubbles(Particles& p, double r) const {
  const std::size_t n = std::max<std::size_t>(3, std::size_t(std::ceil(M_PI * obstacle.R / r - 1e-12)));
  std::uint32_t next_id = 0;
  for (auto v : p.id) next_id = std::max(next_id, v + 1);
  const std::size_t n0 = p.size();
  p.resize(n0 + n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = n0 + k;
    const double a = 2 * M_PI * double(k) / double(n);
    p.x[i] = wrap_x(obstacle.x + obstacle.R * std::cos(a));
    p.y[i] = obstacle.y + obstacle.R * std::sin(a);
    p.radius[i] = r;
    p.vx[i] = p.vy[i] = p.fx[i] = p.fy[i] = 0;
    p.id[i] = next_id++;
  }
}

}  // namespace foamjam
