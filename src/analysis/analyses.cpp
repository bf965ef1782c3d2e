// The in-process analyses: velocity profile, centreline velocity and its
// fluctuation, area flux through cross-sections, energy spectrum. Each
// keeps only its own accumulators; none exists unless the scene names it.
// Sums run serially over bubbles in memory order at sample steps: the
// memory order is a function of the state only, so results do not depend
// on the thread count.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/signal.hpp"
#include "foamjam/analysis/triangulation.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/forces/terms.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "analysis/mobile_slots.hpp"

namespace foamjam {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string list(const std::vector<double>& v) {
  std::ostringstream s;
  s << "[";
  for (std::size_t k = 0; k < v.size(); ++k) s << (k ? ", " : "") << v[k];
  s << "]";
  return s.str();
}

// The bin of u in [0, 1) among n equal bins, values outside in the end bins.
std::size_t bin_of(double u, long n) {
  return std::size_t(std::min(std::max(long(std::floor(u * double(n))), 0L), n - 1));
}

// Histogram of a per-comparison count (non-negative integers): bins 0, 1,
// ..., max, as histogram_value and histogram_count.
void write_count_histogram(H5mdWriter& w, const std::string& group, const std::vector<double>& counts,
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

class VelocityProfile final : public Analysis {
 public:
  VelocityProfile(const VelocityProfileSpec& s, const AnalysisContext& c)
      : s_(s), ch_{c}, sum_(std::size_t(s.bins), 0.0), count_(std::size_t(s.bins), 0.0) {}
  std::string name() const override { return "velocity_profile"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const double Ly = ch_.c.Ly;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const double xp = ch_.xprime(sys.domain, p.x[i]);
      if (xp < s_.x_from || xp > s_.x_to) continue;
      const std::size_t b = bin_of(p.y[i] / Ly, s_.bins);
      sum_[b] += p.vx[i];
      count_[b] += 1;
    }
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t nb = std::size_t(s_.bins);
    std::vector<double> y(nb), vx(nb), scaled(nb);
    for (std::size_t b = 0; b < nb; ++b) {
      y[b] = (double(b) + 0.5) * ch_.c.Ly / double(nb);
      vx[b] = count_[b] > 0 ? sum_[b] / count_[b] : kNaN;
    }
    // Centreline value: the middle bin (odd bins) or the mean of the two.
    const double vc = nb % 2 ? vx[nb / 2] : 0.5 * (vx[nb / 2 - 1] + vx[nb / 2]);
    for (std::size_t b = 0; b < nb; ++b) scaled[b] = vx[b] / vc;
    w.write_analysis(name(), "y", y, {nb}, "<R>");
    w.write_analysis(name(), "vx", vx, {nb}, "<R>/tau");
    w.write_analysis(name(), "vx_scaled", scaled, {nb}, "1 (v_x / centreline v_x)");
    w.write_analysis(name(), "count", count_, {nb}, "bubble samples per bin");
    w.set_analysis_attr(name(), "centreline_vx", vc);
    w.set_analysis_attr(name(), "samples", double(samples_));
    if (s_.fit) {
      const PlugFit f = fit_plug_profile(y, vx, ch_.c.Ly);
      std::vector<double> curve(nb);
      for (std::size_t b = 0; b < nb; ++b)
        curve[b] = f.V - f.A * (std::exp(-y[b] / f.ell) + std::exp(-(ch_.c.Ly - y[b]) / f.ell));
      w.write_analysis(name(), "fit_vx", curve, {nb}, "<R>/tau");
      w.set_analysis_attr(name(), "fit_form", "V - A (exp(-y/l) + exp(-(Ly - y)/l))");
      w.set_analysis_attr(name(), "fit_V", f.V);
      w.set_analysis_attr(name(), "fit_A", f.A);
      w.set_analysis_attr(name(), "fit_l", f.ell);
      w.set_analysis_attr(name(), "fit_r2", f.r2);
    }
    std::ostringstream p;
    p << "{\"bins\": " << s_.bins << ", \"x_from\": " << s_.x_from << ", \"x_to\": " << s_.x_to
      << ", \"every\": " << s_.every << ", \"fit\": " << (s_.fit ? "true" : "false") << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }

 private:
  VelocityProfileSpec s_;
  Channel ch_;
  std::vector<double> sum_, count_;
  long samples_ = 0;

 public:
  void state(StateIO& a) override { a.io("sum", sum_); a.io("count", count_); a.io("samples", samples_); }
};

// Mean and standard deviation of the finite entries.
void mean_std(const std::vector<double>& v, double& mean, double& sd) {
  double s = 0, n = 0;
  for (double x : v) if (std::isfinite(x)) { s += x; n += 1; }
  mean = n > 0 ? s / n : kNaN;
  double q = 0;
  for (double x : v) if (std::isfinite(x)) q += (x - mean) * (x - mean);
  sd = n > 1 ? std::sqrt(q / (n - 1)) : kNaN;
}

// Time series of one value per x' position; shared by centreline and flux.
class PerSection : public Analysis {
 protected:
  PerSection(std::vector<double> xp, double hw, long every, const AnalysisContext& c)
      : xp_(std::move(xp)), hw_(hw), every_(every), ch_{c}, series_(xp_.size()) {}
  // The value at section k (it may keep per-sample statistics of its own).
  virtual double value(std::size_t k, const System& sys) = 0;
  virtual std::string units() const = 0;
  virtual std::string extra_parameters() const { return ""; }
  // Datasets beyond the series and its moments; means[k] the time means.
  virtual void write_extra(H5mdWriter&, const std::vector<double>&) const {}
  virtual void state_extra(StateIO&) {}

 public:
  long next_sample(long step) const override { return next_multiple(step, every_); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % every_) return;
    time_.push_back(t);
    for (std::size_t k = 0; k < xp_.size(); ++k) series_[k].push_back(value(k, sys));
  }
  void write(H5mdWriter& w) const override {
    const std::size_t nk = xp_.size(), nt = time_.size();
    std::vector<double> flat(nk * nt), mean(nk), sd(nk), fluct(nk);
    for (std::size_t k = 0; k < nk; ++k) {
      for (std::size_t t = 0; t < nt; ++t) flat[k * nt + t] = series_[k][t];
      mean_std(series_[k], mean[k], sd[k]);
      fluct[k] = sd[k] / mean[k];
    }
    w.write_analysis(name(), "x_prime", xp_, {nk}, "1 ((x - H)/(Lx - H))");
    w.write_analysis(name(), "time", time_, {nt}, "tau");
    w.write_analysis(name(), "value", flat, {nk, nt}, units());
    w.write_analysis(name(), "mean", mean, {nk}, units());
    w.write_analysis(name(), "std", sd, {nk}, units());
    w.write_analysis(name(), "fluctuation", fluct, {nk}, "1 (std/mean)");
    write_extra(w, mean);
    std::ostringstream p;
    p << "{\"x_prime\": " << list(xp_) << ", \"half_width\": " << hw_ << ", \"every\": " << every_
      << extra_parameters() << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }

 protected:
  std::vector<double> xp_;
  double hw_;
  long every_;
  Channel ch_;
  std::vector<double> time_;
  std::vector<std::vector<double>> series_;

 public:
  void state(StateIO& a) override {
    a.io("time", time_); a.io("series", series_);
    state_extra(a);
  }
};

// Mean v_x of mobile bubbles with |x' - x'_k| <= half_width and
// |y - Ly/2| <= band Ly (NaN at a sample with no such bubble). Each sample
// averages n bubbles, so its std/mean over time has a sampling floor: with
// s^2 the spread of the bubbles' v_x within a sample, the mean's own noise
// is s^2/n. Written next to the fluctuation: n per sample (its time mean)
// and noise_floor = sqrt(<s^2/n>) / |<v>|, the fluctuation a steady flow
// with independent bubbles would show.
class Centreline final : public PerSection {
 public:
  Centreline(const CentrelineSpec& s, const AnalysisContext& c)
      : PerSection(s.x_prime, s.half_width, s.every, c), band_(s.band), n_sum_(xp_.size(), 0.0),
        noise_sum_(xp_.size(), 0.0), samples_(xp_.size(), 0.0) {}
  std::string name() const override { return "centreline"; }

 private:
  double value(std::size_t k, const System& sys) override {
    const auto& p = sys.p;
    double s = 0, q = 0, n = 0;
    const double yc = 0.5 * ch_.c.Ly, dy = band_ * ch_.c.Ly;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      if (std::abs(p.y[i] - yc) > dy) continue;
      if (std::abs(ch_.xprime(sys.domain, p.x[i]) - xp_[k]) > hw_) continue;
      s += p.vx[i];
      q += p.vx[i] * p.vx[i];
      n += 1;
    }
    if (n == 0) return kNaN;
    const double m = s / n;
    n_sum_[k] += n;
    if (n > 1) noise_sum_[k] += std::max(0.0, q - n * m * m) / (n - 1) / n;  // s^2 / n
    samples_[k] += 1;
    return m;
  }
  void write_extra(H5mdWriter& w, const std::vector<double>& mean) const override {
    const std::size_t nk = xp_.size();
    std::vector<double> n(nk), floor(nk);
    for (std::size_t k = 0; k < nk; ++k) {
      n[k] = samples_[k] > 0 ? n_sum_[k] / samples_[k] : kNaN;
      floor[k] = samples_[k] > 0 ? std::sqrt(noise_sum_[k] / samples_[k]) / std::abs(mean[k]) : kNaN;
    }
    w.write_analysis(name(), "bubbles_per_sample", n, {nk}, "1 (time mean of n)");
    w.write_analysis(name(), "noise_floor", floor, {nk}, "1 (sqrt(<s^2/n>)/|mean|)");
  }
  void state_extra(StateIO& a) override { a.io("n_sum", n_sum_); a.io("noise_sum", noise_sum_); a.io("samples", samples_); }
  std::string units() const override { return "<R>/tau"; }
  std::string extra_parameters() const override {
    std::ostringstream p;
    p << ", \"band\": " << band_;
    return p.str();
  }
  double band_;
  std::vector<double> n_sum_, noise_sum_, samples_;
};

// Area flux through the slab |x' - x'_k| <= half_width:
// Q = sum_i pi R_i^2 v_x,i / (slab length in x). For a plug of speed U at
// area fraction phi across the channel, Q = phi Ly U.
class Flux final : public PerSection {
 public:
  Flux(const FluxSpec& s, const AnalysisContext& c) : PerSection(s.x_prime, s.half_width, s.every, c) {}
  std::string name() const override { return "flux"; }

 private:
  double value(std::size_t k, const System& sys) override {
    const auto& p = sys.p;
    double s = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i)
      if (std::abs(ch_.xprime(sys.domain, p.x[i]) - xp_[k]) <= hw_) s += M_PI * p.radius[i] * p.radius[i] * p.vx[i];
    return s / (2 * hw_ * (ch_.c.Lx - ch_.c.H));
  }
  std::string units() const override { return "<R>^2/tau"; }
};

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

// Contacts (overlapping pairs) by id, compared between consecutive
// samples: broken = in the previous set and not in this one, formed = the
// reverse. Each sample sorts the contact keys, O(C log C) per sample.
class ContactChanges final : public Analysis {
 public:
  ContactChanges(const ContactChangesSpec& s, const AnalysisContext&) : s_(s) {}
  std::string name() const override { return "contact_changes"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    cur_.clear();
    const auto& p = sys.p;
    // The threshold (0, or -eps for the band) and the hysteresis h: a pair
    // that was a contact at the previous sample stays one while delta >=
    // threshold - h, a pair that was not becomes one when delta >
    // threshold + h. Without either, a contact is delta > 0, as before.
    const bool band = s_.contact == "band";
    const double thr = band ? -sys.ff.params().attraction.eps : 0.0, h = s_.hysteresis;
    const bool plain = !band && h == 0;
    sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
      const std::uint64_t a = p.id[i], b = p.id[j];
      const std::uint64_t key = a < b ? (a << 32 | b) : (b << 32 | a);
      bool on;
      if (plain) {
        on = delta > 0;
      } else {
        const bool was = have_prev_ && std::binary_search(prev_.begin(), prev_.end(), key);
        on = was ? delta >= thr - h : delta > thr + h;
      }
      if (on) cur_.push_back(key);
    });
    std::sort(cur_.begin(), cur_.end());
    if (have_prev_) {
      const EdgeChanges c = compare_edges(prev_, cur_);
      time_.push_back(t);
      broken_.push_back(double(c.lost));
      formed_.push_back(double(c.formed));
      contacts_.push_back(double(cur_.size()));
    }
    prev_.swap(cur_);
    have_prev_ = true;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "time", time_, {n}, "tau");
    w.write_analysis(name(), "broken", broken_, {n}, "contacts per comparison");
    w.write_analysis(name(), "formed", formed_, {n}, "contacts per comparison");
    w.write_analysis(name(), "contacts", contacts_, {n}, "contacts");
    double mb, sb, mf, sf;
    mean_std(broken_, mb, sb);
    mean_std(formed_, mf, sf);
    w.set_analysis_attr(name(), "mean_broken", n ? mb : 0.0);
    w.set_analysis_attr(name(), "std_broken", n > 1 ? sb : 0.0);
    w.set_analysis_attr(name(), "mean_formed", n ? mf : 0.0);
    write_count_histogram(w, name(), broken_, "broken contacts per comparison");
    std::ostringstream par;
    par << "{\"every\": " << s_.every << ", \"contact\": \"" << s_.contact << "\", \"hysteresis\": " << s_.hysteresis << "}";
    w.set_analysis_attr(name(), "parameters", par.str());
  }

 private:
  ContactChangesSpec s_;
  std::vector<std::uint64_t> prev_, cur_;
  bool have_prev_ = false;
  std::vector<double> time_, broken_, formed_, contacts_;

 public:
  void state(StateIO& a) override {
    a.io("prev", prev_); a.io("have_prev", have_prev_);  // cur_ is per-sample scratch
    a.io("time", time_); a.io("broken", broken_); a.io("formed", formed_); a.io("contacts", contacts_);
  }
};

// Topological neighbour changes: the power triangulation of all bubbles
// (fixed ones bound it) every `every` steps, its edges between two mobile
// bubbles by id, compared with the previous triangulation's. A T1 is one
// flip: one pair lost, one formed; `changes` = (lost + formed) / 2, which
// counts flips exactly when the number of edges does not change.
class NeighbourChanges final : public Analysis {
 public:
  NeighbourChanges(const NeighbourChangesSpec& s, const AnalysisContext& c) : s_(s), c_(c) {}
  std::string name() const override { return "neighbour_changes"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    NeighbourInput in;
    in.x = p.x.data(); in.y = p.y.data(); in.r = p.radius.data(); in.id = p.id.data();
    in.n = p.size(); in.n_counted = p.n_mobile;
    in.Lx = sys.domain.Lx; in.Ly = sys.domain.Ly; in.periodic_y = sys.domain.periodic_y;
    NeighbourEdges e = power_neighbours(in);
    n_mobile_ = double(p.n_mobile);
    hidden_ = std::max(hidden_, double(e.hidden));
    if (have_prev_) {
      const EdgeChanges c = compare_edges(prev_, e.keys);
      time_.push_back(t);
      lost_.push_back(double(c.lost));
      formed_.push_back(double(c.formed));
      changes_.push_back(0.5 * double(c.lost + c.formed));
      neighbours_.push_back(double(e.keys.size()));
    }
    prev_.swap(e.keys);
    have_prev_ = true;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = time_.size();
    w.write_analysis(name(), "time", time_, {n}, "tau");
    w.write_analysis(name(), "lost", lost_, {n}, "neighbour pairs per comparison");
    w.write_analysis(name(), "formed", formed_, {n}, "neighbour pairs per comparison");
    w.write_analysis(name(), "changes", changes_, {n}, "(lost + formed) / 2 per comparison (flips)");
    w.write_analysis(name(), "neighbour_pairs", neighbours_, {n}, "pairs of mobile neighbours");
    std::vector<double> whole(changes_.size());
    for (std::size_t k = 0; k < whole.size(); ++k) whole[k] = std::round(changes_[k]);
    write_count_histogram(w, name(), whole, "changes per comparison (rounded)");
    double m, sd, mp, sp;
    mean_std(changes_, m, sd);
    mean_std(neighbours_, mp, sp);
    const double interval = double(s_.every) * c_.dt;
    w.set_analysis_attr(name(), "mean_changes", n ? m : 0.0);
    w.set_analysis_attr(name(), "std_changes", n > 1 ? sd : 0.0);
    w.set_analysis_attr(name(), "rate_per_step", n ? m / double(s_.every) : 0.0);
    w.set_analysis_attr(name(), "rate_per_bubble_per_tau", n && n_mobile_ > 0 ? m / (n_mobile_ * interval) : 0.0);
    w.set_analysis_attr(name(), "mean_neighbours", n && n_mobile_ > 0 ? 2.0 * mp / n_mobile_ : 0.0);
    w.set_analysis_attr(name(), "hidden_max", hidden_);
    w.set_analysis_attr(name(), "comparisons", double(n));
    std::ostringstream par;
    par << "{\"every\": " << s_.every << "}";
    w.set_analysis_attr(name(), "parameters", par.str());
  }

 private:
  NeighbourChangesSpec s_;
  AnalysisContext c_;
  std::vector<std::uint64_t> prev_;
  bool have_prev_ = false;
  double n_mobile_ = 0, hidden_ = 0;
  std::vector<double> time_, lost_, formed_, changes_, neighbours_;

 public:
  void state(StateIO& a) override {
    a.io("prev", prev_); a.io("have_prev", have_prev_); a.io("n_mobile", n_mobile_); a.io("hidden", hidden_);
    a.io("time", time_); a.io("lost", lost_); a.io("formed", formed_); a.io("changes", changes_);
    a.io("neighbour_pairs", neighbours_);
  }
};

// Jam detection: the mean v_x of mobile bubbles is sampled every `every`
// steps, to the end of the run; once t >= transient + window, each sample
// closes a trailing window, "stuck" when its mean is below the threshold.
// "first": jammed at the first stuck window. "persistent": jammed while the
// windows have stayed stuck since the last one that was not; a stuck
// stretch that ends counts as a slip.
class Jam final : public Analysis {
 public:
  Jam(const JamSpec& s, const AnalysisContext& c) : s_(s), c_(c), persistent_(s.criterion == "persistent") {}
  std::string name() const override { return "jam"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double t, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    double sum = 0, flux = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      sum += sys.p.vx[i];
      flux += M_PI * sys.p.radius[i] * sys.p.radius[i] * sys.p.vx[i];
    }
    const double m = sys.p.n_mobile ? sum / double(sys.p.n_mobile) : 0.0;
    time_.push_back(t);
    mean_vx_.push_back(m);
    flux_.push_back(flux / c_.Lx);
    const std::size_t w = std::max<std::size_t>(1, std::size_t(std::lround(s_.window / (c_.dt * double(s_.every)))));
    if (t + 1e-9 < c_.transient + s_.window || mean_vx_.size() < w) return;
    double acc = 0, accf = 0;
    for (std::size_t k = mean_vx_.size() - w; k < mean_vx_.size(); ++k) { acc += mean_vx_[k]; accf += flux_[k]; }
    v_.last_mean_vx = acc / double(w);
    v_.last_mean_flux = accf / double(w);
    const bool stuck = v_.last_mean_vx < s_.threshold;
    if (v_.t_first_stuck >= 0) v_.max_mean_vx = std::max(v_.max_mean_vx, v_.last_mean_vx);
    if (stuck && v_.t_first_stuck < 0) v_.t_first_stuck = t;
    if (stuck && !v_.jammed) {
      v_.jammed = true;
      v_.t_jam = t;
    } else if (persistent_ && !stuck && v_.jammed) {
      v_.jammed = false;
      v_.t_jam = -1;
      ++v_.slips;
    }
  }
  bool stop_requested() const override { return s_.stop && !persistent_ && v_.jammed; }
  void write(H5mdWriter& w) const override {
    w.write_analysis(name(), "time", time_, {time_.size()}, "tau");
    w.write_analysis(name(), "mean_vx", mean_vx_, {mean_vx_.size()}, "<R>/tau");
    w.write_analysis(name(), "flux", flux_, {flux_.size()}, "<R>^2/tau (sum pi R^2 v_x / Lx)");
    w.set_analysis_attr(name(), "jammed", v_.jammed ? 1.0 : 0.0);
    w.set_analysis_attr(name(), "t_jam", v_.t_jam);
    w.set_analysis_attr(name(), "t_first_stuck", v_.t_first_stuck);
    w.set_analysis_attr(name(), "slips", double(v_.slips));
    w.set_analysis_attr(name(), "last_window_mean_vx", v_.last_mean_vx);
    w.set_analysis_attr(name(), "max_window_mean_vx", v_.max_mean_vx);
    std::ostringstream p;
    p << "{\"window\": " << s_.window << ", \"threshold\": " << s_.threshold << ", \"criterion\": \"" << s_.criterion
      << "\", \"stop\": " << (s_.stop ? "true" : "false") << ", \"every\": " << s_.every << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }
  const JamVerdict& verdict() const { return v_; }

 private:
  JamSpec s_;
  AnalysisContext c_;
  bool persistent_;
  std::vector<double> time_, mean_vx_, flux_;
  JamVerdict v_;

 public:
  void state(StateIO& a) override {
    a.io("time", time_); a.io("mean_vx", mean_vx_); a.io("flux", flux_);
    a.io("jammed", v_.jammed); a.io("t_jam", v_.t_jam); a.io("last_mean_vx", v_.last_mean_vx);
    a.io("last_mean_flux", v_.last_mean_flux); a.io("t_first_stuck", v_.t_first_stuck);
    a.io("slips", v_.slips); a.io("max_mean_vx", v_.max_mean_vx);
  }
};

// Velocity autocorrelation: for every mobile bubble, its velocity
// fluctuation dv_i(t), sampled every `every` steps (memory: 16 bytes x
// bubbles x samples): fluctuation "instantaneous_mean" takes v_i(t) - <v>(t),
// the mean of all mobile bubbles at that sample removed; "per_bubble" takes
// v_i(t) as it is, so a motion all bubbles share (the stick-slip of the
// whole foam) stays in. At the end each bubble's autocovariance (its own
// time mean removed, in both forms; FFT, zero padded) is summed over
// bubbles, per component and for both, and normalised:
// C(lag) = sum_i <dv_i(t) . dv_i(t + lag)> / sum_i <|dv_i|^2>, C_x and C_y
// likewise with one component; a 1/e decay time for each.
class VelocityAutocorrelation final : public Analysis {
 public:
  VelocityAutocorrelation(const AutocorrelationSpec& s, const AnalysisContext& c) : s_(s), c_(c) {}
  std::string name() const override { return "autocorrelation"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const std::size_t nm = p.n_mobile;
    if (slot_.empty()) {  // fixed at the first sample
      slot_ = mobile_slots(p);
      n_ = nm;
    }
    double mx = 0, my = 0;
    if (s_.fluctuation == "instantaneous_mean") {
      for (std::size_t i = 0; i < nm; ++i) { mx += p.vx[i]; my += p.vy[i]; }
      mx /= double(nm); my /= double(nm);
    }
    const std::size_t base = vx_.size();
    vx_.resize(base + nm);
    vy_.resize(base + nm);
    for (std::size_t i = 0; i < nm; ++i) {
      vx_[base + slot_[p.id[i]]] = p.vx[i] - mx;
      vy_[base + slot_[p.id[i]]] = p.vy[i] - my;
    }
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const double dts = c_.dt * double(s_.every);
    const std::size_t L = std::min<std::size_t>(std::size_t(std::lround(s_.max_lag / dts)),
                                                samples_ > 0 ? samples_ - 1 : 0);
    // Per component: the sum over bubbles of each bubble's autocovariance.
    std::vector<double> sum[2], series(samples_);
    int k = 0;
    for (const auto* comp : {&vx_, &vy_}) {
      sum[k].assign(L + 1, 0.0);
      for (std::size_t i = 0; i < n_ && samples_ > 1; ++i) {
        for (std::size_t t = 0; t < samples_; ++t) series[t] = (*comp)[t * n_ + i];
        const auto c = autocovariance(series, L);
        for (std::size_t l = 0; l <= L && l < c.size(); ++l) sum[k][l] += c[l];
      }
      ++k;
    }
    std::vector<double> C(L + 1), Cx(L + 1), Cy(L + 1), lag(L + 1);
    const double s0 = sum[0][0] + sum[1][0];
    for (std::size_t l = 0; l <= L; ++l) {
      lag[l] = double(l) * dts;
      C[l] = s0 > 0 ? (sum[0][l] + sum[1][l]) / s0 : 0.0;
      Cx[l] = sum[0][0] > 0 ? sum[0][l] / sum[0][0] : 0.0;
      Cy[l] = sum[1][0] > 0 ? sum[1][l] / sum[1][0] : 0.0;
    }
    w.write_analysis(name(), "lag", lag, {L + 1}, "tau");
    w.write_analysis(name(), "C", C, {L + 1}, "1 (normalised)");
    w.write_analysis(name(), "C_x", Cx, {L + 1}, "1 (normalised)");
    w.write_analysis(name(), "C_y", Cy, {L + 1}, "1 (normalised)");
    w.set_analysis_attr(name(), "decay_time", decay_time(C, dts));
    w.set_analysis_attr(name(), "decay_time_x", decay_time(Cx, dts));
    w.set_analysis_attr(name(), "decay_time_y", decay_time(Cy, dts));
    w.set_analysis_attr(name(), "samples", double(samples_));
    w.set_analysis_attr(name(), "bubbles", double(n_));
    std::ostringstream p;
    p << "{\"every\": " << s_.every << ", \"max_lag\": " << s_.max_lag << ", \"fluctuation\": \"" << s_.fluctuation
      << "\", \"meaning\": \""
      << (s_.fluctuation == "per_bubble" ? "v_i, each bubble's time mean removed"
                                         : "v_i - instantaneous mean of mobile bubbles, each bubble's time mean removed")
      << "\"}";
    w.set_analysis_attr(name(), "parameters", p.str());
    w.set_analysis_attr(name(), "fluctuation", s_.fluctuation);
  }

 private:
  AutocorrelationSpec s_;
  AnalysisContext c_;
  std::vector<std::uint32_t> slot_;
  std::size_t n_ = 0, samples_ = 0;
  std::vector<double> vx_, vy_;  // [sample][bubble]

 public:
  void state(StateIO& a) override {
    a.io("slot", slot_); a.io("n", n_); a.io("samples", samples_); a.io("vx", vx_); a.io("vy", vy_);
  }
};

// Contact-network snapshots: pairs with delta > min_overlap (R_i + R_j), by
// id, with their overlaps and the segment between the centres (minimum
// image, so a segment may stick out of the box across x = 0 or Lx).
class ContactNetwork final : public Analysis {
 public:
  ContactNetwork(const ContactNetworkSpec& s, const AnalysisContext& c) : s_(s), c_(c) {
    if (s_.times.empty()) s_.times.push_back(c_.t_end);
  }
  std::string name() const override { return "contact_network"; }
  // Two steps early, so that rounding in t = step dt cannot skip one.
  long next_sample(long step) const override {
    if (next_ >= s_.times.size()) return std::numeric_limits<long>::max();
    return std::max(step, long(std::floor((s_.times[next_] - 1e-9) / c_.dt)) - 2);
  }
  void sample(long, double t, const System& sys, const Energies*) override {
    while (next_ < s_.times.size() && t + 1e-9 >= s_.times[next_]) {
      snap(t, sys);
      ++next_;
    }
  }
  void finish(long, double t, const System& sys) override {
    // A run that ended early (jammed) still gets its remaining snapshots.
    if (next_ < s_.times.size()) { snap(t, sys); next_ = s_.times.size(); }
  }
  void write(H5mdWriter& w) const override {
    const std::size_t np = i_.size(), ns = time_.size();
    w.write_analysis(name(), "time", time_, {ns}, "tau");
    w.write_analysis(name(), "offset", offset_, {offset_.size()}, "index of each snapshot's first pair (last: total)");
    w.write_analysis(name(), "i", i_, {np}, "bubble id");
    w.write_analysis(name(), "j", j_, {np}, "bubble id");
    w.write_analysis(name(), "delta", delta_, {np}, "<R>");
    w.write_analysis(name(), "relative_delta", rel_, {np}, "1 (delta / (R_i + R_j))");
    w.write_analysis(name(), "segment", seg_, {np, 4}, "<R> (x_i, y_i, x_j, y_j)");
    std::ostringstream p;
    p << "{\"times\": " << list(s_.times) << ", \"min_overlap\": " << s_.min_overlap << "}";
    w.set_analysis_attr(name(), "parameters", p.str());
  }

 private:
  void snap(double t, const System& sys) {
    const auto& p = sys.p;
    if (offset_.empty()) offset_.push_back(0);
    time_.push_back(t);
    struct Row { std::uint32_t a, b; double d, r, s[4]; };
    std::vector<Row> rows;
    sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double dx, double dy, double, double delta, double Rs) {
      if (!(delta > s_.min_overlap * Rs)) return;
      // The lower id first, at its position in the box; the other end by
      // the minimum image from it.
      const bool flip = p.id[i] > p.id[j];
      const std::uint32_t a = flip ? j : i;
      const double sx = flip ? -dx : dx, sy = flip ? -dy : dy;
      const double xa = sys.domain.wrap_x(p.x[a]);
      rows.push_back(Row{p.id[a], p.id[flip ? i : j], delta, delta / Rs, {xa, p.y[a], xa - sx, p.y[a] - sy}});
    });
    // Ordered by id pair: the file does not depend on memory order.
    std::sort(rows.begin(), rows.end(), [](const Row& u, const Row& v) { return u.a != v.a ? u.a < v.a : u.b < v.b; });
    for (const Row& r : rows) {
      i_.push_back(r.a); j_.push_back(r.b); delta_.push_back(r.d); rel_.push_back(r.r);
      for (double v : r.s) seg_.push_back(v);
    }
    offset_.push_back(double(i_.size()));
  }
  ContactNetworkSpec s_;
  AnalysisContext c_;
  std::size_t next_ = 0;
  std::vector<double> time_, offset_, i_, j_, delta_, rel_, seg_;

 public:
  void state(StateIO& a) override {
    a.io("next", next_); a.io("time", time_); a.io("offset", offset_); a.io("i", i_); a.io("j", j_);
    a.io("delta", delta_); a.io("rel", rel_); a.io("seg", seg_);
  }
};

}  // namespace

JamVerdict jam_verdict(const std::vector<std::unique_ptr<Analysis>>& analyses) {
  for (const auto& a : analyses)
    if (const auto* j = dynamic_cast<const Jam*>(a.get())) return j->verdict();
  return {};
}

namespace {

// Virial stress sigma_ab = (1/A) sum_pairs f_a r_b (f the force on i from
// j, r = r_i - r_j; compressive positive, so the pressure of repelling
// bubbles is > 0) in four parts: contact (repulsion, and the wall
// backstop), attraction, viscous, and kinetic (m v_a v_b per mobile
// bubble, lab frame). Pair forces come from the evaluators the pair loop
// calls (forces/terms.hpp). Across the channel each pair is split over
// the y-bins its segment crosses (Irving-Kirkwood), so sigma_xy of a bin is
// the mean over its planes y = Y of the x-force the material below Y
// exerts on the material above, per length Lx: the bins next to the walls
// give the wall stresses. Along the box each pair sits at its midpoint.
// Wall stresses also from the forces on the fixed bubbles: bottom wall
// (y < Ly/2) tau = sum f_x / Lx, sigma_n = -sum f_y / Lx; top wall tau =
// sum f_x / Lx, sigma_n = sum f_y / Lx (both > 0 for a foam pressed on the
// walls and flowing along +x); mu_wall = tau / sigma_n.
class Stress final : public Analysis {
 public:
  static constexpr int kParts = 4, kComps = 4;  // parts: contact, attraction, viscous, kinetic; xx, xy, yx, yy
  Stress(const StressSpec& s, const AnalysisContext& c)
      : s_(s), ch_{c}, y_(std::size_t(kParts * kComps * s.bins), 0.0), x_(std::size_t(kParts * kComps * s.x_bins), 0.0),
        total_(kParts * kComps, 0.0), wall_(4, 0.0) {}
  std::string name() const override { return "stress"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& fp = sys.ff.params();
    const auto& p = sys.p;
    const unsigned m = fp.mask;
    const double Ly = ch_.c.Ly;
    periodic_ = sys.domain.periodic_y;
    sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double dx, double dy, double d, double delta, double Rs) {
      if (!(d > 0) || delta < -fp.range) return;  // coincident centres carry no virial (r = 0)
      const double inv_Rs = 1 / Rs, nx = dx / d, ny = dy / d;
      const double fc = (m & kRepulsion) && fp.repulsion.active(delta) ? fp.repulsion.force(delta, inv_Rs) : 0.0;
      const double fa = normal_force(fp, m & (kAttraction | kAttractionSmooth), delta, inv_Rs);
      const double g = viscous_coefficient(fp, m, delta);
      const double f[3][2] = {{fc * nx, fc * ny}, {fa * nx, fa * ny}, {-g * (p.vx[i] - p.vx[j]), -g * (p.vy[i] - p.vy[j])}};
      for (int q = 0; q < 3; ++q) {
        if (f[q][0] == 0 && f[q][1] == 0) continue;
        add(q, f[q][0], f[q][1], dx, dy, p.y[j], sys.domain.wrap_x(p.x[j] + 0.5 * dx));
      }
    });
    // The backstop pushes a bubble from the wall line (y = 0 or Ly) below
    // or above it: a contact segment from the line to the centre.
    if (fp.backstop > 0) {
      const ForceStart st = sys.ff.start(sys.domain, false);
      for (std::size_t i = 0; i < p.n_mobile; ++i) {
        const double fy = st.fy0(p.y[i], p.radius[i]);
        if (fy == 0) continue;
        const double line = fy > 0 ? sys.domain.wall_lo() : sys.domain.wall_hi();
        add(0, 0.0, fy, 0.0, p.y[i] - line, line, sys.domain.wrap_x(p.x[i]));
        wall_[fy > 0 ? 1 : 3] += fy > 0 ? fy : -fy;  // the reaction on that wall
      }
    }
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const double mv[4] = {sys.mass * p.vx[i] * p.vx[i], sys.mass * p.vx[i] * p.vy[i], sys.mass * p.vy[i] * p.vx[i],
                            sys.mass * p.vy[i] * p.vy[i]};
      const std::size_t by = bin_of(sys.domain.wrap_y(p.y[i]) / Ly, s_.bins), bx = bin_of(sys.domain.wrap_x(p.x[i]) / ch_.c.Lx, s_.x_bins);
      for (int c = 0; c < kComps; ++c) {
        total_[std::size_t(3 * kComps + c)] += mv[c];
        y_[idx(3, by, c, s_.bins)] += mv[c];
        x_[idx(3, bx, c, s_.x_bins)] += mv[c];
      }
    }
    for (std::size_t i = p.n_mobile; i < p.size(); ++i) {
      const bool bottom = p.y[i] < sys.domain.mid_y();
      wall_[bottom ? 0 : 2] += p.fx[i];
      wall_[bottom ? 1 : 3] += bottom ? -p.fy[i] : p.fy[i];
    }
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const double Lx = ch_.c.Lx, Ly = ch_.c.Ly, n = samples_ > 0 ? double(samples_) : kNaN;
    const std::size_t nb = std::size_t(s_.bins), nxb = std::size_t(s_.x_bins);
    std::vector<double> yc(nb), xc(nxb), sy(y_.size()), sx(x_.size()), tot(total_.size());
    for (std::size_t b = 0; b < nb; ++b) yc[b] = (double(b) + 0.5) * Ly / double(nb);
    for (std::size_t b = 0; b < nxb; ++b) xc[b] = (double(b) + 0.5) * Lx / double(nxb);
    const double ay = Lx * Ly / double(nb), ax = Lx * Ly / double(nxb);
    for (std::size_t k = 0; k < y_.size(); ++k) sy[k] = y_[k] / (n * ay);
    for (std::size_t k = 0; k < x_.size(); ++k) sx[k] = x_[k] / (n * ax);
    for (std::size_t k = 0; k < total_.size(); ++k) tot[k] = total_[k] / (n * Lx * Ly);
    const std::string parts = "parts: contact, attraction, viscous, kinetic; components: xx, xy, yx, yy";
    w.write_analysis(name(), "y", yc, {nb}, "<R>");
    w.write_analysis(name(), "x", xc, {nxb}, "<R>");
    w.write_analysis(name(), "sigma_y", sy, {std::size_t(kParts), nb, std::size_t(kComps)}, "F0/<R>");
    w.write_analysis(name(), "sigma_x", sx, {std::size_t(kParts), nxb, std::size_t(kComps)}, "F0/<R>");
    w.write_analysis(name(), "sigma", tot, {std::size_t(kParts), std::size_t(kComps)}, "F0/<R>");
    w.set_analysis_attr(name(), "layout", parts);
    auto sum = [&](int c) { double s = 0; for (int q = 0; q < kParts; ++q) s += tot[std::size_t(q * kComps + c)]; return s; };
    w.set_analysis_attr(name(), "pressure", 0.5 * (sum(0) + sum(3)));
    w.set_analysis_attr(name(), "sigma_xy", sum(1));
    // The walls' stresses (a periodic box has none).
    if (!periodic_) {
      const double tb = wall_[0] / (n * Lx), nb_ = wall_[1] / (n * Lx), tt = wall_[2] / (n * Lx), nt = wall_[3] / (n * Lx);
      w.set_analysis_attr(name(), "wall_shear_bottom", tb);
      w.set_analysis_attr(name(), "wall_shear_top", tt);
      w.set_analysis_attr(name(), "wall_normal_bottom", nb_);
      w.set_analysis_attr(name(), "wall_normal_top", nt);
      w.set_analysis_attr(name(), "mu_wall", (tb + tt) / (nb_ + nt));
      w.set_analysis_attr(name(), "wall_force_x", (tb + tt) * Lx);  // = 2 Lx <tau_wall>
      // The same from the stress next to each wall (the outermost y-bins).
      double sb = 0, st = 0;
      for (int q = 0; q < kParts; ++q) {
        sb += sy[idx(q, 0, 1, s_.bins)];
        st += sy[idx(q, nb - 1, 1, s_.bins)];
      }
      w.set_analysis_attr(name(), "sigma_xy_bottom_bin", sb);
      w.set_analysis_attr(name(), "sigma_xy_top_bin", st);
    }
    w.set_analysis_attr(name(), "samples", double(samples_));
    w.set_analysis_attr(name(), "parameters", "{\"bins\": " + std::to_string(s_.bins) + ", \"x_bins\": " +
                                                  std::to_string(s_.x_bins) + ", \"every\": " + std::to_string(s_.every) + "}");
  }
  void state(StateIO& a) override {
    a.io("y", y_);
    a.io("x", x_);
    a.io("total", total_);
    a.io("wall", wall_);
    a.io("samples", samples_);
  }

 private:
  static std::size_t idx(int part, std::size_t b, int c, long n) {
    return (std::size_t(part) * std::size_t(n) + b) * kComps + std::size_t(c);
  }
  // Part q of a pair: force (fx, fy) on i, r_i - r_j = (dx, dy), y_j the
  // y of the j end, xm the x of the midpoint.
  void add(int q, double fx, double fy, double dx, double dy, double yj, double xm) {
    const double w4[4] = {fx * dx, fx * dy, fy * dx, fy * dy};
    for (int c = 0; c < kComps; ++c) total_[std::size_t(q * kComps + c)] += w4[c];
    const std::size_t bx = bin_of(xm / ch_.c.Lx, s_.x_bins);
    for (int c = 0; c < kComps; ++c) x_[idx(q, bx, c, s_.x_bins)] += w4[c];
    const double Ly = ch_.c.Ly;
    if (!periodic_) {
      spread(q, std::min(yj, yj + dy), std::max(yj, yj + dy), 0.0, w4);
      return;
    }
    // Periodic in y: from the j end in [0, Ly), a segment crossing y = 0
    // or Ly is split there, each piece weighted by its share.
    const double y0 = yj - Ly * std::floor(yj / Ly);
    const double lo = std::min(y0, y0 + dy), hi = std::max(y0, y0 + dy), len = hi - lo;
    if (lo < 0) { spread(q, lo + Ly, Ly, len, w4); spread(q, 0.0, hi, len, w4); }
    else if (hi > Ly) { spread(q, lo, Ly, len, w4); spread(q, 0.0, hi - Ly, len, w4); }
    else spread(q, lo, hi, 0.0, w4);
  }
  // Irving-Kirkwood in y: the fraction of the segment [lo, hi] in each
  // bin; for a piece of a segment of length len, its share of it (len = 0:
  // the whole segment).
  void spread(int q, double lo, double hi, double len, const double* w4) {
    const double h = ch_.c.Ly / double(s_.bins);
    const std::size_t b0 = bin_of(lo / ch_.c.Ly, s_.bins), b1 = bin_of(hi / ch_.c.Ly, s_.bins);
    const std::size_t last = std::size_t(s_.bins) - 1;
    const double whole = len > 0 ? len : hi - lo;
    for (std::size_t b = b0; b <= b1; ++b) {
      // The end bins reach past 0 and Ly (a wall bubble's centre sits on them).
      const double a = b == 0 ? lo : std::max(lo, double(b) * h), z = b == last ? hi : std::min(hi, double(b + 1) * h);
      const double frac = b1 > b0 ? (z - a) / whole : (len > 0 ? (hi - lo) / len : 1.0);
      for (int c = 0; c < kComps; ++c) y_[idx(q, b, c, s_.bins)] += frac * w4[c];
    }
  }

  StressSpec s_;
  Channel ch_;
  bool periodic_ = false;  // the domain is periodic in y (no walls)
  std::vector<double> y_, x_, total_, wall_;  // wall_: bottom tau, bottom normal, top tau, top normal (sums of forces)
  long samples_ = 0;
};

// Sums at the observables cadence over the measured window; the run's
// observables hold the time series (driven_bubbles, drive_force, drive_F_d,
// wall_force_x).
class DriveBalanceAnalysis final : public Analysis {
 public:
  DriveBalanceAnalysis(const AnalysisContext& c, double nominal, double unit, bool obstacle) : c_(c), unit_(unit) {
    b_.nominal = nominal;
    b_.obstacle = obstacle;
  }
  std::string name() const override { return "drive"; }
  long next_sample(long step) const override { return next_multiple(step, c_.observables_every); }
  void sample(long, double, const System&, const Energies* e) override {
    if (!e) return;
    force_ += e->drive.force;
    wall_ += e->drive.wall_fx;
    driven_ += double(e->drive.driven);
    drag_ += e->drive.obstacle_fx;
    lift_ += e->drive.obstacle_fy;
    n_ += 1;
  }
  void finish(long, double, const System&) override {
    b_.samples = long(n_);
    if (n_ > 0) {
      b_.realised = force_ / n_ / unit_;
      b_.wall = wall_ / n_ / unit_;
      b_.driven = driven_ / n_;
      if (b_.obstacle) {
        b_.drag = drag_ / n_;
        b_.lift = lift_ / n_;
        b_.drag_share = drag_ / force_;
      }
    }
  }
  // Under /drive and /obstacle (not /analysis: the scene did not name them).
  void write(H5mdWriter& w) const override {
    w.set_group_attr("drive", "F_d_nominal", b_.nominal);
    w.set_group_attr("drive", "F_d_realised", b_.realised);
    w.set_group_attr("drive", "F_d_wall", b_.wall);
    w.set_group_attr("drive", "realised_fraction", b_.ratio());
    w.set_group_attr("drive", "driven_mean", b_.driven);
    w.set_group_attr("drive", "samples", double(b_.samples));
    w.set_group_attr("drive", "depleted", b_.depleted() ? 1.0 : 0.0);
    w.set_group_attr("drive", "unit", unit_);  // F0 Ly: a force of F_d = 1
    // The obstacle's force in F0, as its observables (one normalisation
    // for the same quantity), with its share of the drive beside it.
    if (b_.obstacle) {
      w.set_group_attr("obstacle", "drag", b_.drag);
      w.set_group_attr("obstacle", "lift", b_.lift);
      w.set_group_attr("obstacle", "drag_share", b_.drag_share);
      w.set_group_attr("obstacle", "samples", double(b_.samples));
      w.set_group_attr("obstacle", "unit", "F0");
    }
  }
  const DriveBalance& balance() const { return b_; }
  void state(StateIO& a) override {
    a.io("force", force_); a.io("wall", wall_); a.io("driven", driven_); a.io("n", n_);
    if (b_.obstacle) { a.io("drag", drag_); a.io("lift", lift_); }
  }

 private:
  AnalysisContext c_;
  double unit_;
  double force_ = 0, wall_ = 0, driven_ = 0, n_ = 0, drag_ = 0, lift_ = 0;
  DriveBalance b_;
};

// The Eulerian field: over the measured window, every `every` steps, the
// mobile bubbles' velocities summed in the grid cell of their centre
// (cells of Lx/nx by Ly/ny; a centre outside [0, Ly) in a channel counts in
// the edge row), with their number and area. Written: the cell centres,
// the mean v_x, v_y and speed |<v>| per cell (NaN where no bubble came),
// the number density and area fraction (per cell area and sample), and the
// vorticity dv_y/dx - dv_x/dy of the mean field by central differences
// (periodic in x, and in y in a periodic box; one-sided at a channel's
// edge rows). Sections: the area flux through each segment, per sample
// sum_i pi R_i^2 (v_i . n) / (2 h) over the bubbles whose centre lies
// within h of the segment (along its normal n, between its end points),
// its mean and standard deviation over the samples; n = (y1 - y0, -(x1 -
// x0)) / length, to the right of the direction from (x0, y0) to (x1, y1)
// (a section drawn upwards counts the flow along +x).
class EulerianField final : public Analysis {
 public:
  EulerianField(const FieldSpec& s, const AnalysisContext& c)
      : s_(s), c_(c), nx_(std::size_t(s.nx)),
        ny_(std::size_t(s.ny > 0 ? s.ny : std::max(1L, std::lround(double(s.nx) * c.Ly / c.Lx)))),
        sum_(4 * nx_ * ny_, 0.0), q_(s.sections.size() / 4) {}
  std::string name() const override { return "field"; }
  long next_sample(long step) const override { return next_multiple(step, s_.every); }
  void sample(long step, double, const System& sys, const Energies*) override {
    if (step % s_.every) return;
    const auto& p = sys.p;
    const Domain& d = sys.domain;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const std::size_t cx = bin_of(d.wrap_x(p.x[i]) / c_.Lx, long(nx_)), cy = bin_of(d.wrap_y(p.y[i]) / c_.Ly, long(ny_));
      double* cell = sum_.data() + 4 * (cy * nx_ + cx);
      cell[0] += p.vx[i];
      cell[1] += p.vy[i];
      cell[2] += 1;
      cell[3] += M_PI * p.radius[i] * p.radius[i];
    }
    const double h = s_.half_width;
    for (std::size_t k = 0; k < q_.size(); ++k) {
      const double x0 = s_.sections[4 * k] * c_.Lx, y0 = s_.sections[4 * k + 1] * c_.Ly;
      const double ex = s_.sections[4 * k + 2] * c_.Lx - x0, ey = s_.sections[4 * k + 3] * c_.Ly - y0;
      const double len = std::sqrt(ex * ex + ey * ey), nx = ey / len, ny = -ex / len;
      double q = 0;
      for (std::size_t i = 0; i < p.n_mobile; ++i) {
        const double px = d.wrap_dx(p.x[i] - x0 - 0.5 * ex) + 0.5 * ex, py = d.wrap_dy(p.y[i] - y0 - 0.5 * ey) + 0.5 * ey;
        const double along = (px * ex + py * ey) / len, across = px * nx + py * ny;
        if (along < 0 || along > len || std::abs(across) > h) continue;
        q += M_PI * p.radius[i] * p.radius[i] * (p.vx[i] * nx + p.vy[i] * ny);
      }
      q_[k].push_back(q / (2 * h));
    }
    periodic_ = d.periodic_y;
    ++samples_;
  }
  void write(H5mdWriter& w) const override {
    const std::size_t n = nx_ * ny_;
    const double hx = c_.Lx / double(nx_), hy = c_.Ly / double(ny_), ns = samples_ > 0 ? double(samples_) : kNaN;
    std::vector<double> xc(nx_), yc(ny_), vx(n), vy(n), speed(n), density(n), area(n), vort(n, kNaN);
    for (std::size_t a = 0; a < nx_; ++a) xc[a] = (double(a) + 0.5) * hx;
    for (std::size_t b = 0; b < ny_; ++b) yc[b] = (double(b) + 0.5) * hy;
    for (std::size_t k = 0; k < n; ++k) {
      const double* cell = sum_.data() + 4 * k;
      vx[k] = cell[2] > 0 ? cell[0] / cell[2] : kNaN;
      vy[k] = cell[2] > 0 ? cell[1] / cell[2] : kNaN;
      speed[k] = std::hypot(vx[k], vy[k]);
      density[k] = cell[2] / (ns * hx * hy);
      area[k] = cell[3] / (ns * hx * hy);
    }
    auto at = [&](const std::vector<double>& f, long a, long b) {
      a = (a % long(nx_) + long(nx_)) % long(nx_);
      if (periodic_) b = (b % long(ny_) + long(ny_)) % long(ny_);
      return f[std::size_t(b) * nx_ + std::size_t(a)];
    };
    for (long b = 0; b < long(ny_); ++b)
      for (long a = 0; a < long(nx_); ++a) {
        // d/dy: central, or one-sided in a channel's edge rows (and none
        // with a single row).
        const bool lo = !periodic_ && b == 0, hi = !periodic_ && b == long(ny_) - 1;
        if (ny_ < 2 || nx_ < 3) continue;
        const double dvy_dx = (at(vy, a + 1, b) - at(vy, a - 1, b)) / (2 * hx);
        const double dvx_dy = lo ? (at(vx, a, b + 1) - at(vx, a, b)) / hy
                                 : hi ? (at(vx, a, b) - at(vx, a, b - 1)) / hy : (at(vx, a, b + 1) - at(vx, a, b - 1)) / (2 * hy);
        vort[std::size_t(b) * nx_ + std::size_t(a)] = dvy_dx - dvx_dy;
      }
    const std::vector<std::size_t> shape = {ny_, nx_};
    w.write_analysis(name(), "x", xc, {nx_}, "<R>");
    w.write_analysis(name(), "y", yc, {ny_}, "<R>");
    w.write_analysis(name(), "vx", vx, shape, "<R>/tau");
    w.write_analysis(name(), "vy", vy, shape, "<R>/tau");
    w.write_analysis(name(), "speed", speed, shape, "<R>/tau");
    w.write_analysis(name(), "number_density", density, shape, "1/<R>^2");
    w.write_analysis(name(), "area_fraction", area, shape, "");
    w.write_analysis(name(), "vorticity", vort, shape, "1/tau");
    if (!q_.empty()) {
      std::vector<double> m(q_.size()), sd(q_.size());
      for (std::size_t k = 0; k < q_.size(); ++k) {
        double a = 0, b = 0;
        for (double v : q_[k]) a += v;
        a /= double(std::max<std::size_t>(1, q_[k].size()));
        for (double v : q_[k]) b += (v - a) * (v - a);
        m[k] = q_[k].empty() ? kNaN : a;
        sd[k] = q_[k].size() > 1 ? std::sqrt(b / double(q_[k].size() - 1)) : kNaN;
      }
      w.write_analysis(name(), "section_flux", m, {m.size()}, "<R>^2/tau");
      w.write_analysis(name(), "section_flux_std", sd, {sd.size()}, "<R>^2/tau");
      w.write_analysis(name(), "sections", s_.sections, {q_.size(), 4}, "");
    }
    w.set_analysis_attr(name(), "samples", double(samples_));
    w.set_analysis_attr(name(), "parameters", "{\"nx\": " + std::to_string(nx_) + ", \"ny\": " + std::to_string(ny_) +
                                                  ", \"every\": " + std::to_string(s_.every) + ", \"half_width\": " +
                                                  fmt_num(s_.half_width, 6) + "}");
  }
  void state(StateIO& a) override {
    a.io("sum", sum_);
    a.io("q", q_);
    a.io("samples", samples_);
  }

 private:
  FieldSpec s_;
  AnalysisContext c_;
  std::size_t nx_, ny_;
  std::vector<double> sum_;              // per cell: sum v_x, sum v_y, count, area
  std::vector<std::vector<double>> q_;   // per section: the flux at each sample
  bool periodic_ = false;
  long samples_ = 0;
};

// Sheared walls (make_shear_balance in analysis.hpp). The stress error is
// the standard error of the mean of sigma over 10 equal blocks of the
// window (the samples themselves are correlated).
class ShearBalanceAnalysis final : public Analysis {
 public:
  static constexpr int kBins = 20, kBlocks = 10;
  ShearBalanceAnalysis(const AnalysisContext& c, double U) : c_(c), vx_(kBins, 0.0), n_(kBins, 0.0) { b_.U = U; }
  std::string name() const override { return "shear"; }
  long next_sample(long step) const override { return next_multiple(step, c_.observables_every); }
  void sample(long, double, const System& sys, const Energies* e) override {
    if (!e) return;
    const double Lx = c_.Lx;
    const double top = -e->drive.top_fx / Lx, bottom = e->drive.bottom_fx / Lx;
    top_ += top;
    bottom_ += bottom;
    series_.push_back(0.5 * (top + bottom));
    power_ += 0.5 * b_.U * (e->drive.bottom_fx - e->drive.top_fx);
    dissipation_ += e->pair.dissipation;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      const std::size_t k = bin_of(sys.p.y[i] / c_.Ly, kBins);
      vx_[k] += sys.p.vx[i];
      n_[k] += 1;
    }
    count_ += 1;
  }
  void finish(long, double, const System&) override {
    b_.samples = long(count_);
    b_.shear_rate_nominal = b_.U / c_.Ly;
    if (count_ == 0) return;
    b_.stress_top = top_ / count_;
    b_.stress_bottom = bottom_ / count_;
    b_.stress = 0.5 * (b_.stress_top + b_.stress_bottom);
    b_.power_in = power_ / count_;
    b_.dissipation = dissipation_ / count_;
    // Block means of sigma: the spread of 10 block means over sqrt(10).
    const std::size_t nb = series_.size() / kBlocks;
    if (nb > 0) {
      std::vector<double> m(kBlocks, 0.0);
      for (int k = 0; k < kBlocks; ++k)
        for (std::size_t q = 0; q < nb; ++q) m[std::size_t(k)] += series_[std::size_t(k) * nb + q] / double(nb);
      double mean = 0, var = 0;
      for (double v : m) mean += v / kBlocks;
      for (double v : m) var += (v - mean) * (v - mean) / (kBlocks - 1);
      b_.stress_err = std::sqrt(var / kBlocks);
    }
    // The bulk shear rate: least squares of the bins' mean v_x against y
    // over the central half (y in [Ly/4, 3 Ly/4]).
    double sy = 0, sv = 0, syy = 0, syv = 0, w = 0;
    for (int k = 0; k < kBins; ++k) {
      const double y = (k + 0.5) * c_.Ly / kBins;
      if (n_[std::size_t(k)] == 0 || y < 0.25 * c_.Ly || y > 0.75 * c_.Ly) continue;
      const double v = vx_[std::size_t(k)] / n_[std::size_t(k)];
      sy += y; sv += v; syy += y * y; syv += y * v; w += 1;
    }
    b_.shear_rate = w >= 2 ? (w * syv - sy * sv) / (w * syy - sy * sy) : kNaN;
  }
  void write(H5mdWriter& w) const override {
    std::vector<double> y(kBins), v(kBins);
    for (int k = 0; k < kBins; ++k) {
      y[std::size_t(k)] = (k + 0.5) * c_.Ly / kBins;
      v[std::size_t(k)] = n_[std::size_t(k)] > 0 ? vx_[std::size_t(k)] / n_[std::size_t(k)] : kNaN;
    }
    w.write_analysis(name(), "y", y, {std::size_t(kBins)}, "<R>");
    w.write_analysis(name(), "vx", v, {std::size_t(kBins)}, "<R>/tau");
    w.set_analysis_attr(name(), "wall_speed", b_.U);
    w.set_analysis_attr(name(), "shear_stress", b_.stress);
    w.set_analysis_attr(name(), "shear_stress_err", b_.stress_err);
    w.set_analysis_attr(name(), "shear_stress_top", b_.stress_top);
    w.set_analysis_attr(name(), "shear_stress_bottom", b_.stress_bottom);
    w.set_analysis_attr(name(), "power_in", b_.power_in);
    w.set_analysis_attr(name(), "dissipation_rate", b_.dissipation);
    w.set_analysis_attr(name(), "shear_rate", b_.shear_rate);
    w.set_analysis_attr(name(), "shear_rate_nominal", b_.shear_rate_nominal);
    w.set_analysis_attr(name(), "samples", double(b_.samples));
  }
  const ShearBalance& balance() const { return b_; }
  void state(StateIO& a) override {
    a.io("top", top_); a.io("bottom", bottom_); a.io("power", power_); a.io("dissipation", dissipation_);
    a.io("count", count_); a.io("vx", vx_); a.io("n", n_); a.io("series", series_);
  }

 private:
  AnalysisContext c_;
  double top_ = 0, bottom_ = 0, power_ = 0, dissipation_ = 0, count_ = 0;
  std::vector<double> vx_, n_, series_;
  ShearBalance b_;
};

}  // namespace

std::unique_ptr<Analysis> make_shear_balance(const AnalysisContext& ctx, double wall_speed) {
  return std::make_unique<ShearBalanceAnalysis>(ctx, wall_speed);
}

ShearBalance shear_balance(const std::vector<std::unique_ptr<Analysis>>& analyses) {
  for (const auto& a : analyses)
    if (const auto* d = dynamic_cast<const ShearBalanceAnalysis*>(a.get())) return d->balance();
  return {};
}

std::unique_ptr<Analysis> make_drive_balance(const AnalysisContext& ctx, double F_d_nominal, double drive_unit,
                                             bool obstacle) {
  return std::make_unique<DriveBalanceAnalysis>(ctx, F_d_nominal, drive_unit, obstacle);
}

DriveBalance drive_balance(const std::vector<std::unique_ptr<Analysis>>& analyses) {
  for (const auto& a : analyses)
    if (const auto* d = dynamic_cast<const DriveBalanceAnalysis*>(a.get())) return d->balance();
  return {};
}

std::vector<std::unique_ptr<Analysis>> build_analyses(const AnalysisSpec& spec, const AnalysisContext& ctx) {
  std::vector<std::unique_ptr<Analysis>> out;
  if (spec.velocity_profile) out.push_back(std::make_unique<VelocityProfile>(*spec.velocity_profile, ctx));
  if (spec.centreline) out.push_back(std::make_unique<Centreline>(*spec.centreline, ctx));
  if (spec.flux) out.push_back(std::make_unique<Flux>(*spec.flux, ctx));
  if (spec.spectrum) out.push_back(std::make_unique<EnergySpectrum>(*spec.spectrum, ctx));
  if (spec.contact_changes) out.push_back(std::make_unique<ContactChanges>(*spec.contact_changes, ctx));
  if (spec.neighbour_changes) out.push_back(std::make_unique<NeighbourChanges>(*spec.neighbour_changes, ctx));
  if (spec.jam) out.push_back(std::make_unique<Jam>(*spec.jam, ctx));
  if (spec.autocorrelation) out.push_back(std::make_unique<VelocityAutocorrelation>(*spec.autocorrelation, ctx));
  if (spec.contact_network) out.push_back(std::make_unique<ContactNetwork>(*spec.contact_network, ctx));
  if (spec.stress) out.push_back(std::make_unique<Stress>(*spec.stress, ctx));
  if (spec.field) out.push_back(std::make_unique<EulerianField>(*spec.field, ctx));
  if (spec.contact_number) out.push_back(make_contact_number(*spec.contact_number, ctx));
  if (spec.msd) out.push_back(make_msd(*spec.msd, ctx));
  return out;
}

}  // namespace foamjam
