#include "foamjam/core/intrinsics.hpp"  // first: see there

#include "foamjam/analysis/fits.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "foamjam/core/rng.hpp"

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

namespace {

// The grid search of fit_herschel_bulkley on points with gamma_dot > 0:
// for each n the closed-form least-squares line of sigma against
// gamma_dot^n (the same line as fit_line's QR, without its cost: the
// bootstrap repeats the search hundreds of times).
HBFit hb_search(const std::vector<double>& g, const std::vector<double>& sg) {
  HBFit best;
  double best_res = std::numeric_limits<double>::infinity();
  const double m = double(g.size());
  std::vector<double> gn(g.size());
  for (int q = 50; q <= 2000; ++q) {
    const double n = q * 1e-3;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < g.size(); ++k) {
      gn[k] = std::pow(g[k], n);
      sx += gn[k]; sy += sg[k]; sxx += gn[k] * gn[k]; sxy += gn[k] * sg[k];
    }
    const double den = m * sxx - sx * sx;
    if (!(den > 0)) continue;
    const double K = (m * sxy - sx * sy) / den, s0 = (sy - K * sx) / m;
    double res = 0, tot = 0;
    for (std::size_t k = 0; k < g.size(); ++k) {
      res += std::pow(K * gn[k] + s0 - sg[k], 2);
      tot += std::pow(sg[k] - sy / m, 2);
    }
    if (res < best_res) {
      best_res = res;
      best = HBFit{s0, K, n, tot > 0 ? 1.0 - res / tot : 1.0, true};
    }
  }
  return best;
}

}  // namespace

HBFit fit_herschel_bulkley(const std::vector<double>& gamma_dot, const std::vector<double>& sigma, int resamples) {
  std::vector<double> g, sg;
  for (std::size_t k = 0; k < gamma_dot.size() && k < sigma.size(); ++k)
    if (gamma_dot[k] > 0 && std::isfinite(sigma[k])) { g.push_back(gamma_dot[k]); sg.push_back(sigma[k]); }
  if (g.size() < 3) return HBFit{};
  HBFit best = hb_search(g, sg);
  best.sigma_y_err = best.K_err = best.n_err = std::numeric_limits<double>::quiet_NaN();
  if (resamples <= 0) return best;
  Rng rng(20261222);
  std::vector<double> a, b, vs, vk, vn;
  for (int r = 0; r < resamples; ++r) {
    std::set<double> rates;
    do {
      a.clear(); b.clear(); rates.clear();
      for (std::size_t k = 0; k < g.size(); ++k) {
        const std::size_t j = std::min(g.size() - 1, std::size_t(rng.uniform() * double(g.size())));
        a.push_back(g[j]); b.push_back(sg[j]); rates.insert(g[j]);
      }
    } while (rates.size() < 3);
    const HBFit f = hb_search(a, b);
    if (!f.ok) continue;
    vs.push_back(f.sigma_y); vk.push_back(f.K); vn.push_back(f.n);
  }
  auto sd = [](const std::vector<double>& v) {
    double m = 0, q = 0;
    for (double x : v) m += x / double(v.size());
    for (double x : v) q += (x - m) * (x - m);
    return v.size() > 1 ? std::sqrt(q / double(v.size() - 1)) : std::numeric_limits<double>::quiet_NaN();
  };
  best.sigma_y_err = sd(vs);
  best.K_err = sd(vk);
  best.n_err = sd(vn);
  best.resamples = int(vs.size());
  return best;
}

std::vector<std::pair<double, double>> kaplan_meier(const std::vector<double>& value, const std::vector<bool>& observed) {
  std::vector<std::size_t> order(value.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return value[a] < value[b]; });
  std::vector<std::pair<double, double>> out;
  double S = 1;
  std::size_t at_risk = order.size();
  for (std::size_t k = 0; k < order.size();) {
    const double n = value[order[k]];
    std::size_t events = 0, here = 0;
    for (; k < order.size() && value[order[k]] == n; ++k, ++here) events += observed[order[k]];
    if (events) {
      S *= 1.0 - double(events) / double(at_risk);
      out.push_back({n, S});
    }
    at_risk -= here;
  }
  return out;
}

}  // namespace foamjam
