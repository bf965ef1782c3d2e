#pragma once
// Fits across runs (src/analysis/fits.cpp): a least-squares line, and the
// Herschel-Bulkley flow curve.
#include <utility>
#include <vector>

namespace foamjam {

// Least-squares line y = slope x + intercept with R^2 (Eigen).
struct LineFit { double slope = 0, intercept = 0, r2 = 0; };
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

// Herschel-Bulkley flow curve sigma = sigma_y + K gamma_dot^n by least
// squares: for each exponent n on a grid (0.05 .. 2 in steps of 1e-3) the
// linear fit of sigma against gamma_dot^n (least squares), the n of the
// smallest residual kept. Needs 3 points with gamma_dot > 0 (else ok =
// false).
// The errors: the standard deviations of sigma_y, K and n over
// `resamples` bootstrap fits (the runs resampled with replacement, from a
// fixed seed so the same runs give the same errors; a resample with fewer
// than 3 distinct rates is drawn again); 0 resamples: none (NaN).
struct HBFit {
  double sigma_y = 0, K = 0, n = 0, r2 = 0;
  bool ok = false;
  double sigma_y_err = 0, K_err = 0, n_err = 0;
  int resamples = 0;
};
HBFit fit_herschel_bulkley(const std::vector<double>& gamma_dot, const std::vector<double>& sigma, int resamples = 0);

// The Kaplan-Meier estimate of a survival function S(n) = P(T > n) from
// values T_k, each an event (observed) or a censoring (the event had not
// come by T_k): at each distinct event value n, S after it, the product
// of (1 - events / at risk) over the event values up to n, where at risk
// counts the values >= n (at a tie, the censored values count as at risk).
std::vector<std::pair<double, double>> kaplan_meier(const std::vector<double>& value, const std::vector<bool>& observed);

}  // namespace foamjam
