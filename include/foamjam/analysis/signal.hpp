#pragma once
// Signal analysis on sampled time series (FFTW stays in src/analysis).
#include <string>
#include <vector>

namespace foamjam {

enum class Window { none, hann };

struct Spectrum {
  std::vector<double> frequency;  // [1/tau], k / (n dt), k = 0 .. n/2
  std::vector<double> power;      // one-sided power spectral density [signal^2 tau]
};

// One-sided power spectral density of x (sampling interval dt) with its
// mean removed and the window applied, normalised so that
// sum_k power[k] * df equals the mean square of the windowed, mean-free
// signal divided by the mean square of the window (Parseval; df = 1/(n dt)).
Spectrum power_spectrum(const std::vector<double>& x, double dt, Window w);

// Welch's estimate: the mean of the periodograms (power_spectrum's
// normalisation) of segments of `segment` samples overlapping by the
// fraction `overlap` (0 <= overlap < 1), each detrended (its mean, or its
// least-squares line, removed) and windowed. power_err is the standard
// error of that mean from the segments' scatter (overlapping segments are
// correlated: with 50 % overlap it understates the error by up to ~1.2x).
// The centroid sum f P / sum P (above DC) and the frequency of the largest
// bin above DC (the low-frequency peak), each with the standard error of
// the same quantity over the segments.
struct WelchSpectrum {
  std::vector<double> frequency, power, power_err;
  std::size_t segments = 0;
  double centroid = 0, centroid_err = 0, peak = 0, peak_err = 0;
};
WelchSpectrum welch_spectrum(const std::vector<double>& x, double dt, std::size_t segment, double overlap, Window w,
                             bool linear_detrend);

// Spectral centroid sum_k f_k P_k / sum_k P_k over k >= 1 (0 when empty).
double spectral_centroid(const Spectrum& s);

// Autocorrelation C(lag) / C(0) of the mean-free signal for lags
// 0 .. max_lag, by FFT with zero padding to avoid wrap-around (Wiener-
// Khinchin), with the unbiased normalisation 1/(n - lag).
std::vector<double> autocorrelation(const std::vector<double>& x, std::size_t max_lag);

// Autocovariance of the mean-free signal, C(lag) = sum_k y_k y_{k+lag} /
// (n - lag) for lags 0 .. max_lag, by the same FFT (not normalised).
std::vector<double> autocovariance(const std::vector<double>& x, std::size_t max_lag);

// Autocorrelation by the direct O(n max_lag) sum, for tests.
std::vector<double> autocorrelation_direct(const std::vector<double>& x, std::size_t max_lag);

// First lag (in units of dt, linearly interpolated) where c falls below
// 1/e; negative when it never does.
double decay_time(const std::vector<double>& c, double dt);

// Plug flow with exponential wall layers, the form used for foams in
// channels: v(y) = V - A (exp(-y/l) + exp(-(Ly - y)/l))
// (= V - 2 A exp(-Ly/(2l)) cosh((y - Ly/2)/l)). Least squares over the
// finite points: linear in (V, A) for each l, l by a log scan refined by
// golden-section search.
struct PlugFit { double V = 0, A = 0, ell = 0, r2 = 0; bool ok = false; };
PlugFit fit_plug_profile(const std::vector<double>& y, const std::vector<double>& v, double Ly);

}  // namespace foamjam
