#include "foamjam/analysis/frame_fields.hpp"

#include <cmath>

#include "foamjam/model/system.hpp"
#include "analysis/pair_forces.hpp"

namespace foamjam {

using namespace analysis_detail;

FrameFields frame_fields(const System& sys, bool contacts, bool stress) {
  FrameFields out;
  const std::size_t n = sys.p.size();
  if (contacts) {
    out.contacts.assign(n, 0);
    sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double Rs) {
      if (!(delta > kContactOverlap * Rs)) return;
      ++out.contacts[i];
      ++out.contacts[j];
    });
  }
  if (stress) {
    std::vector<double> s(3 * n, 0.0);  // sum f (x) r, unnormalised: xx, xy (mean of xy, yx), yy
    auto add = [&](std::size_t i, double fx, double fy, double rx, double ry, double w) {
      s[3 * i] += w * fx * rx;
      s[3 * i + 1] += w * 0.5 * (fx * ry + fy * rx);
      s[3 * i + 2] += w * fy * ry;
    };
    for_each_pair_force(sys, [&](std::uint32_t i, std::uint32_t j, double dx, double dy, const double (&F)[3][2]) {
      const double fx = F[0][0] + F[1][0] + F[2][0], fy = F[0][1] + F[1][1] + F[2][1];
      // f_ji (x) r_ji = f_ij (x) r_ij: half to each bubble.
      add(i, fx, fy, dx, dy, 0.5);
      add(j, fx, fy, dx, dy, 0.5);
    });
    const auto& p = sys.p;
    for_each_backstop_force(sys, [&](std::size_t i, double fy, double line) { add(i, 0.0, fy, 0.0, p.y[i] - line, 1.0); });
    out.stress.resize(3 * n);
    out.pressure.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double a = M_PI * p.radius[i] * p.radius[i];
      for (int c = 0; c < 3; ++c) out.stress[3 * i + c] = s[3 * i + c] / a;
      out.pressure[i] = 0.5 * (out.stress[3 * i] + out.stress[3 * i + 2]);
    }
  }
  return out;
}

}  // namespace foamjam
