// The power spectrum of an energy's fluctuations (FFTW; analysis/signal.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/signal.hpp"
#include "foamjam/analysis/stored.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "analysis/common.hpp"
#include "analysis/factories.hpp"

namespace foamjam {
namespace {

using namespace analysis_detail;

class EnergySpectrum final : public Analysis {
 public:
  EnergySpectrum(const SpectrumSpec& s, const AnalysisContext& c) : s_(s), c_(c) {}
  std::string name() const override { return "spectrum"; }
  // Samples only where the run sampled energies.
  long next_sample(long step) const override { return next_multiple(step, c_.observables_every); }
  void sample(long, double, const System&, const Energies* e) override {
    if (!e) return;
    if (s_.of == "elastic_energy") x_.push_back(e->pair.elastic);
    else if (s_.of == "kinetic_energy") x_.push_back(e->kinetic);
    else x_.push_back(e->pair.attractive);
  }
  void write(H5mdWriter& w) const override {
    const double dts = c_.dt * double(c_.observables_every);
    const Window win = s_.window == "hann" ? Window::hann : Window::none;
    const char* unit = "F0^2 <R>^2 tau (energy^2 per unit frequency)";
    std::string params = "{\"of\": \"" + s_.of + "\", \"window\": \"" + s_.window + "\", \"method\": \"" + s_.method;
    if (s_.welch()) {
      const std::size_t seg = std::size_t(std::max(2L, std::lround(s_.segment / dts)));
      const WelchSpectrum ws = welch_spectrum(x_, dts, seg, s_.overlap, win, s_.detrend == "linear");
      w.write_analysis(name(), "frequency", ws.frequency, {ws.frequency.size()}, "1/tau");
      w.write_analysis(name(), "power", ws.power, {ws.power.size()}, unit);
      w.write_analysis(name(), "power_err", ws.power_err, {ws.power_err.size()}, unit);
      w.set_analysis_attr(name(), "segments", double(ws.segments));
      w.set_analysis_attr(name(), "centroid", ws.centroid);
      w.set_analysis_attr(name(), "centroid_err", ws.centroid_err);
      w.set_analysis_attr(name(), "peak_frequency", ws.peak);
      w.set_analysis_attr(name(), "peak_frequency_err", ws.peak_err);
      std::ostringstream p;
      p << "\", \"segment\": " << s_.segment << ", \"segment_samples\": " << seg << ", \"overlap\": " << s_.overlap
        << ", \"detrend\": \"" << s_.detrend << "\", \"sides\": \"one\"}";
      params += p.str();
    } else {
      const Spectrum sp = power_spectrum(x_, dts, win);
      w.write_analysis(name(), "frequency", sp.frequency, {sp.frequency.size()}, "1/tau");
      w.write_analysis(name(), "power", sp.power, {sp.power.size()}, unit);
      w.set_analysis_attr(name(), "centroid", spectral_centroid(sp));
      params += "\", \"mean\": \"removed\", \"sides\": \"one\"}";
    }
    w.set_analysis_attr(name(), "samples", double(x_.size()));
    w.set_analysis_attr(name(), "sample_interval", dts);
    w.set_analysis_attr(name(), "parameters", params);
  }

 private:
  SpectrumSpec s_;
  AnalysisContext c_;
  std::vector<double> x_;

 public:
  void state(StateIO& a) override { a.io("x", x_); }
};

}  // namespace

std::unique_ptr<Analysis> make_spectrum(const SpectrumSpec& s, const AnalysisContext& c) {
  return std::make_unique<EnergySpectrum>(s, c);
}

extern const StoredForm kSpectrumForm{"/analysis/spectrum", [](const StoredGroup& g, const Scene&) {
  const auto f = g.doubles("frequency");
  const auto p = g.doubles("power");
  std::size_t kmax = 1;
  for (std::size_t k = 1; k < p.size(); ++k) if (p[k] > p[kmax]) kmax = k;
  if (p.size() > 1) std::printf("    peak at f = %.4g /tau (%s samples)\n", f[kmax], g.attr("samples").c_str());
  const std::string segs = g.attr("segments");
  if (!segs.empty())
    std::printf("    welch over %s segments: peak %s +- %s /tau, centroid %s +- %s /tau\n", segs.c_str(),
                g.attr("peak_frequency").c_str(), g.attr("peak_frequency_err").c_str(), g.attr("centroid").c_str(),
                g.attr("centroid_err").c_str());
  else if (const std::string c = g.attr("centroid"); !c.empty())
    std::printf("    centroid %s /tau (one periodogram: no error)\n", c.c_str());
}, {}};

}  // namespace foamjam
