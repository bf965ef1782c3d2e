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
