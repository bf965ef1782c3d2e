#pragma once
// Helpers the analyses share (src/analysis/*.cpp): a list as text, the bin
// of a coordinate, a count histogram, the channel's x', mean and standard
// deviation of finite entries.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/geometry/domain.hpp"
#include "foamjam/io/h5md.hpp"

namespace foamjam::analysis_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string list(const std::vector<double>& v) {
  std::ostringstream s;
  s << "[";
  for (std::size_t k = 0; k < v.size(); ++k) s << (k ? ", " : "") << v[k];
  s << "]";
  return s.str();
}

// The bin of u in [0, 1) among n equal bins, values outside in the end bins.
inline std::size_t bin_of(double u, long n) {
  return std::size_t(std::min(std::max(long(std::floor(u * double(n))), 0L), n - 1));
}

// Histogram of a per-comparison count (non-negative integers): bins 0, 1,
// ..., max, as histogram_value and histogram_count.
inline void write_count_histogram(H5mdWriter& w, const std::string& group, const std::vector<double>& counts,
                           const char* what) {
  double mx = 0;
  for (double b : counts) mx = std::max(mx, b);
  std::vector<double> hist(std::size_t(mx) + 1, 0.0), edges(std::size_t(mx) + 1);
  for (double b : counts) hist[std::size_t(b)] += 1;
  for (std::size_t k = 0; k < edges.size(); ++k) edges[k] = double(k);
  w.write_analysis(group, "histogram_value", edges, {edges.size()}, what);
  w.write_analysis(group, "histogram_count", hist, {hist.size()}, "comparisons");
}

struct Channel {
  AnalysisContext c;
  double xprime(const Domain& box, double x) const { return (box.wrap_x(x) - c.H) / (c.Lx - c.H); }
};

// Mean and standard deviation of the finite entries.
inline void mean_std(const std::vector<double>& v, double& mean, double& sd) {
  double s = 0, n = 0;
  for (double x : v) if (std::isfinite(x)) { s += x; n += 1; }
  mean = n > 0 ? s / n : kNaN;
  double q = 0;
  for (double x : v) if (std::isfinite(x)) q += (x - mean) * (x - mean);
  sd = n > 1 ? std::sqrt(q / (n - 1)) : kNaN;
}

}  // namespace foamjam::analysis_detail
