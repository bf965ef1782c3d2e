#include "foamjam/core/intrinsics.hpp"  // first: see there

#include "foamjam/analysis/fits.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace foamjam {

LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit f;
  const Eigen::Index n = Eigen::Index(x.size());
  if (n < 2 || y.size() != x.size()) return f;
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) { A(k, 0) = x[std::size_t(k)]; A(k, 1) = 1.0; b(k) = y[std::size_t(k)]; }
  const Eigen::Vector2d c = A.colPivHouseholderQr().solve(b);
  f.slope = c(0);
  f.intercept = c(1);
  const double mean = b.mean();
  const double ss_res = (A * c - b).squaredNorm(), ss_tot = (b.array() - mean).square().sum();
  f.r2 = ss_tot > 0 ? 1.0 - ss_res / ss_tot : 1.0;
  return f;
}

HBFit fit_herschel_bulkley(const std::vector<double>& gamma_dot, const std::vector<double>& sigma) {
  HBFit best;
  std::vector<double> g, sg;
  for (std::size_t k = 0; k < gamma_dot.size() && k < sigma.size(); ++k)
    if (gamma_dot[k] > 0 && std::isfinite(sigma[k])) { g.push_back(gamma_dot[k]); sg.push_back(sigma[k]); }
  if (g.size() < 3) return best;
  double best_res = std::numeric_limits<double>::infinity();
  std::vector<double> gn(g.size());
  for (int q = 50; q <= 2000; ++q) {
    const double n = q * 1e-3;
    for (std::size_t k = 0; k < g.size(); ++k) gn[k] = std::pow(g[k], n);
    const LineFit f = fit_line(gn, sg);
    double res = 0;
    for (std::size_t k = 0; k < g.size(); ++k) res += std::pow(f.slope * gn[k] + f.intercept - sg[k], 2);
    if (res < best_res) {
      best_res = res;
      best = HBFit{f.intercept, f.slope, n, f.r2, true};
    }
  }
  return best;
}

}  // namespace foamjam
