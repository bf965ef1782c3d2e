// Spectra and autocorrelations with FFTW. Plans are made with
// FFTW_ESTIMATE (measured plans vary from run to run, per the FFTW FAQ) and
// under one lock: FFTW's planner is not thread-safe, and sweeps run many
// realisations in one process.
#include "foamjam/core/intrinsics.hpp"  // first: see there

#include "foamjam/analysis/signal.hpp"

#include <fftw3.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <mutex>

namespace foamjam {
namespace {

std::mutex& planner_lock() {
  static std::mutex m;
  return m;
}

// An FFTW plan made and destroyed under the planner lock.
class Plan {
 public:
  template <class Make>
  explicit Plan(Make make) {
    std::lock_guard<std::mutex> g(planner_lock());
    p_ = make();
  }
  ~Plan() {
    std::lock_guard<std::mutex> g(planner_lock());
    fftw_destroy_plan(p_);
  }
  Plan(const Plan&) = delete;
  Plan& operator=(const Plan&) = delete;
  void execute() const { fftw_execute(p_); }

 private:
  fftw_plan p_;
};

// Real-to-complex transform of `in` (length n); returns |X_k|^2, k = 0..n/2.
std::vector<double> abs2_rfft(std::vector<double> in) {
  const int n = int(in.size());
  const int nc = n / 2 + 1;
  fftw_complex* out = fftw_alloc_complex(std::size_t(nc));
  std::vector<double> p(static_cast<std::size_t>(nc));
  {
    const Plan plan([&] { return fftw_plan_dft_r2c_1d(n, in.data(), out, FFTW_ESTIMATE); });
    plan.execute();
    for (int k = 0; k < nc; ++k) p[std::size_t(k)] = out[k][0] * out[k][0] + out[k][1] * out[k][1];
  }
  fftw_free(out);
  return p;
}

double mean_of(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return x.empty() ? 0.0 : s / double(x.size());
}

}  // namespace

Spectrum power_spectrum(const std::vector<double>& x, double dt, Window w) {
  Spectrum sp;
  const std::size_t n = x.size();
  if (n < 2) return sp;
  const double m = mean_of(x);
  std::vector<double> y(n), win(n, 1.0);
  if (w == Window::hann)
    for (std::size_t k = 0; k < n; ++k) win[k] = 0.5 - 0.5 * std::cos(2 * M_PI * double(k) / double(n));
  double w2 = 0;
  for (std::size_t k = 0; k < n; ++k) { y[k] = (x[k] - m) * win[k]; w2 += win[k] * win[k]; }
  w2 /= double(n);
  const std::vector<double> a = abs2_rfft(y);
  const double df = 1.0 / (double(n) * dt);
  sp.frequency.resize(a.size());
  sp.power.resize(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    sp.frequency[k] = double(k) * df;
    // Two-sided |X_k|^2 / n^2 is the mean square in bin k; fold negative
    // frequencies onto positive ones (not DC, nor Nyquist for even n).
    const bool single = k == 0 || (n % 2 == 0 && k == n / 2);
    sp.power[k] = (single ? 1.0 : 2.0) * a[k] / (double(n) * double(n) * w2 * df);
  }
  return sp;
}

double spectral_centroid(const Spectrum& s) {
  double num = 0, den = 0;
  for (std::size_t k = 1; k < s.power.size(); ++k) { num += s.frequency[k] * s.power[k]; den += s.power[k]; }
  return den > 0 ? num / den : 0.0;
}

namespace {
// The bin above DC with the largest power (0 when there is none).
double peak_frequency(const Spectrum& s) {
  std::size_t best = 0;
  for (std::size_t k = 1; k < s.power.size(); ++k) if (best == 0 || s.power[k] > s.power[best]) best = k;
  return best > 0 ? s.frequency[best] : 0.0;
}
// Mean and standard error of the mean of v.
void mean_err(const std::vector<double>& v, double& m, double& e) {
  m = 0;
  for (double x : v) m += x / double(v.size());
  double q = 0;
  for (double x : v) q += (x - m) * (x - m);
  e = v.size() > 1 ? std::sqrt(q / double(v.size() - 1) / double(v.size())) : 0.0;
}
}  // namespace

WelchSpectrum welch_spectrum(const std::vector<double>& x, double dt, std::size_t segment, double overlap, Window w,
                             bool linear_detrend) {
  WelchSpectrum r;
  const std::size_t n = x.size();
  if (segment < 2 || n < segment) return r;
  const std::size_t hop = std::max<std::size_t>(1, std::size_t(std::floor(double(segment) * (1.0 - overlap))));
  std::vector<Spectrum> seg;
  std::vector<double> y(segment), cents, peaks;
  for (std::size_t a = 0; a + segment <= n; a += hop) {
    // Detrend: remove the segment's least-squares line (its mean when
    // linear_detrend is false; power_spectrum removes the mean again, a
    // no-op then).
    double mt = 0, my = 0;
    for (std::size_t k = 0; k < segment; ++k) { mt += double(k); my += x[a + k]; }
    mt /= double(segment); my /= double(segment);
    double stt = 0, sty = 0;
    for (std::size_t k = 0; k < segment; ++k) { stt += (double(k) - mt) * (double(k) - mt); sty += (double(k) - mt) * (x[a + k] - my); }
    const double slope = linear_detrend && stt > 0 ? sty / stt : 0.0;
    for (std::size_t k = 0; k < segment; ++k) y[k] = x[a + k] - my - slope * (double(k) - mt);
    seg.push_back(power_spectrum(y, dt, w));
    cents.push_back(spectral_centroid(seg.back()));
    peaks.push_back(peak_frequency(seg.back()));
  }
  r.segments = seg.size();
  const std::size_t nb = seg[0].power.size();
  r.frequency = seg[0].frequency;
  r.power.assign(nb, 0.0);
  r.power_err.assign(nb, 0.0);
  std::vector<double> col(seg.size());
  for (std::size_t k = 0; k < nb; ++k) {
    for (std::size_t s = 0; s < seg.size(); ++s) col[s] = seg[s].power[k];
    mean_err(col, r.power[k], r.power_err[k]);
  }
  Spectrum avg{r.frequency, r.power};
  r.centroid = spectral_centroid(avg);
  r.peak = peak_frequency(avg);
  double m = 0;
  mean_err(cents, m, r.centroid_err);
  mean_err(peaks, m, r.peak_err);
  return r;
}

namespace {
// C(l) / C(0) (all 0 when C(0) is not positive: a constant signal).
std::vector<double> normalised(std::vector<double> c) {
  const double c0 = c.empty() ? 0.0 : c[0];
  for (auto& v : c) v = c0 > 0 ? v / c0 : 0.0;
  return c;
}
}  // namespace

std::vector<double> autocorrelation(const std::vector<double>& x, std::size_t max_lag) {
  return normalised(autocovariance(x, max_lag));
}

std::vector<double> autocovariance(const std::vector<double>& x, std::size_t max_lag) {
  const std::size_t n = x.size();
  if (n == 0) return {};
  max_lag = std::min(max_lag, n - 1);
  const double m = mean_of(x);
  std::size_t nfft = 1;
  while (nfft < 2 * n) nfft <<= 1;  // zero padding: no circular wrap
  std::vector<double> y(nfft, 0.0);
  for (std::size_t k = 0; k < n; ++k) y[k] = x[k] - m;
  // Power spectrum, then back: the circular autocorrelation of the padded
  // signal equals the linear one for lags < n.
  const int nc = int(nfft / 2 + 1);
  fftw_complex* spec = fftw_alloc_complex(std::size_t(nc));
  std::vector<double> back(nfft);
  {
    const Plan fwd([&] { return fftw_plan_dft_r2c_1d(int(nfft), y.data(), spec, FFTW_ESTIMATE); });
    const Plan inv([&] { return fftw_plan_dft_c2r_1d(int(nfft), spec, back.data(), FFTW_ESTIMATE); });
    fwd.execute();
    for (int k = 0; k < nc; ++k) {
      spec[k][0] = spec[k][0] * spec[k][0] + spec[k][1] * spec[k][1];
      spec[k][1] = 0;
    }
    inv.execute();
  }
  fftw_free(spec);
  std::vector<double> c(max_lag + 1);
  // The c2r transform is unnormalised: it returns nfft times the inverse.
  for (std::size_t l = 0; l <= max_lag; ++l) c[l] = back[l] / double(nfft) / double(n - l);
  return c;
}

std::vector<double> autocorrelation_direct(const std::vector<double>& x, std::size_t max_lag) {
  const std::size_t n = x.size();
  if (n == 0) return {};
  max_lag = std::min(max_lag, n - 1);
  const double m = mean_of(x);
  std::vector<double> c(max_lag + 1, 0.0);
  for (std::size_t l = 0; l <= max_lag; ++l) {
    double s = 0;
    for (std::size_t k = 0; k + l < n; ++k) s += (x[k] - m) * (x[k + l] - m);
    c[l] = s / double(n - l);
  }
  return normalised(c);
}

PlugFit fit_plug_profile(const std::vector<double>& y, const std::vector<double>& v, double Ly) {
  std::vector<double> ys, vs;
  for (std::size_t k = 0; k < y.size() && k < v.size(); ++k)
    if (std::isfinite(v[k])) { ys.push_back(y[k]); vs.push_back(v[k]); }
  PlugFit best;
  const Eigen::Index n = Eigen::Index(ys.size());
  if (n < 4) return best;
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) b(k) = vs[std::size_t(k)];
  const double ss_tot = (b.array() - b.mean()).square().sum();
  // Residual for a given l, with the best (V, A).
  auto solve = [&](double ell, double& V, double& A) {
    Eigen::MatrixXd M(n, 2);
    for (Eigen::Index k = 0; k < n; ++k) {
      const double yk = ys[std::size_t(k)];
      M(k, 0) = 1.0;
      M(k, 1) = -(std::exp(-yk / ell) + std::exp(-(Ly - yk) / ell));
    }
    const Eigen::Vector2d c = M.colPivHouseholderQr().solve(b);
    V = c(0);
    A = c(1);
    return (M * c - b).squaredNorm();
  };
  double V, A;
  double lbest = 0, rbest = 1e300;
  const double lmin = Ly * 1e-3, lmax = Ly * 10;
  for (int k = 0; k <= 200; ++k) {
    const double ell = lmin * std::pow(lmax / lmin, k / 200.0);
    const double r = solve(ell, V, A);
    if (r < rbest) { rbest = r; lbest = ell; }
  }
  // Golden-section refinement in log l around the best grid point.
  double a = std::log(lbest) - std::log(lmax / lmin) / 200.0, c = std::log(lbest) + std::log(lmax / lmin) / 200.0;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 60; ++it) {
    const double x1 = c - g * (c - a), x2 = a + g * (c - a);
    if (solve(std::exp(x1), V, A) < solve(std::exp(x2), V, A)) c = x2;
    else a = x1;
  }
  best.ell = std::exp(0.5 * (a + c));
  const double r = solve(best.ell, best.V, best.A);
  best.r2 = ss_tot > 0 ? 1.0 - r / ss_tot : 1.0;
  best.ok = true;
  return best;
}

double decay_time(const std::vector<double>& c, double dt) {
  const double e = std::exp(-1.0);
  for (std::size_t l = 1; l < c.size(); ++l) {
    if (c[l] < e) {
      const double f = (c[l - 1] - e) / (c[l - 1] - c[l]);
      return (double(l - 1) + f) * dt;
    }
  }
  return -1.0;
}

}  // namespace foamjam
