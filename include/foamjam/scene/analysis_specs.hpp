#pragma once
// The parameters of each in-process analysis a scene may name (its
// "analysis" object; what each computes and writes: docs/analysis.md),
// with their field registries (core/fields.hpp). Scene data only: the
// analyses themselves live in analysis/.
#include <optional>
#include <string>
#include <vector>

#include "foamjam/core/fields.hpp"

namespace foamjam {

struct VelocityProfileSpec {  // time-averaged v_x(y), in y-bins across the channel
  long bins = 25;
  double x_from = 0.0, x_to = 1.0;
  long every = 10;
  bool fit = false;
  FOAMJAM_FIELDS(VelocityProfileSpec,
      {"bins", &S::bins, "", Range::of(1, 1e5, "[]"), {}, "y-bins across [0, Ly] (odd: one bin sits on the centreline)"},
      {"x_from", &S::x_from, "", Range::of(0, 1, "[]"), {}, "bubbles with x_from <= x' <= x_to are sampled (x_from < x_to)"},
      {"x_to", &S::x_to, "", Range::of(0, 1, "[]"), {}, "see x_from"},
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples"},
      {"fit", &S::fit, "", {}, {}, "fit the plug form V - A (e^{-y/l} + e^{-(Ly-y)/l})"})
};

struct CentrelineSpec {       // v_x on the centreline at several x', and its fluctuation
  std::vector<double> x_prime = {0.25, 0.5, 0.75};
  double half_width = 0.05;
  double band = 0.1;
  long every = 10;
  FOAMJAM_FIELDS(CentrelineSpec,
      {"x_prime", &S::x_prime, "", Range::of(0, 1, "[]"), {}, "positions x' along the channel (at least one)"},
      {"half_width", &S::half_width, "", Range::of(0, 0.5, "(]"), {}, "bubbles with |x' - x'_k| <= half_width"},
      {"band", &S::band, "Ly", Range::of(0, 0.5, "(]"), {}, "and |y - Ly/2| <= band Ly"},
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples"})
};

struct FluxSpec {             // area flux through cross-sections at several x'
  std::vector<double> x_prime = {0.25, 0.5, 0.75};
  double half_width = 0.05;
  long every = 10;
  FOAMJAM_FIELDS(FluxSpec,
      {"x_prime", &S::x_prime, "", Range::of(0, 1, "[]"), {}, "sections x' along the channel (at least one)"},
      {"half_width", &S::half_width, "", Range::of(0, 0.5, "(]"), {}, "the slab |x' - x'_k| <= half_width"},
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples"})
};

struct SpectrumSpec {         // power spectrum of an energy's fluctuations
  std::string of = "elastic_energy";
  std::string window = "hann";
  std::string method = "periodogram";
  double segment = 100.0;
  double overlap = 0.5;
  std::string detrend = "mean";
  bool welch() const { return method == "welch"; }
  FOAMJAM_FIELDS(SpectrumSpec,
      {"of", &S::of, "", {}, {"elastic_energy", "kinetic_energy", "attractive_energy"}, "the energy whose fluctuations are analysed (attractive_energy needs forces.attraction)"},
      {"window", &S::window, "", {}, {"hann", "none"}, "window of the periodogram (of each segment with welch)"},
      {"method", &S::method, "", {}, {"periodogram", "welch"}, "one periodogram of the whole measured window (each bin scatters by ~100 %), or Welch's average over overlapping segments, with errors"},
      {"segment", &S::segment, "tau", Range::above(0), {}, "with welch: segment length (the frequency resolution is 1/segment)", "100", [](const S& s) { return s.welch(); }, "method is \"welch\""},
      {"overlap", &S::overlap, "", Range::of(0, 1, "[)"), {}, "with welch: overlap of consecutive segments, a fraction of segment", "0.5", [](const S& s) { return s.welch(); }, "method is \"welch\""},
      {"detrend", &S::detrend, "", {}, {"mean", "linear"}, "with welch: what each segment has removed before its window", "mean", [](const S& s) { return s.welch(); }, "method is \"welch\""})
};

struct ContactChangesSpec {   // contacts broken and formed per step
  long every = 1;
  std::string contact = "overlap";
  double hysteresis = 0.0;
  FOAMJAM_FIELDS(ContactChangesSpec,
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between comparisons (1: per time step, as the paper)"},
      {"contact", &S::contact, "", {}, {"overlap", "band"}, "what a contact is: an overlap, delta > 0 (the paper's), or a pair in the attraction band or overlapping, delta >= -eps (needs forces.attraction)"},
      {"hysteresis", &S::hysteresis, "<R>", Range::of(0, 1, "[)"), {}, "a pair becomes a contact when delta passes the threshold (0 or -eps) by more than this, and stops being one when it falls below the threshold by more than this, so a pair jittering at the threshold is not counted; 0: no hysteresis"})
};

struct NeighbourChangesSpec { // topological neighbour changes (T1s) of the radical (power) triangulation
  long every = 10;
  FOAMJAM_FIELDS(NeighbourChangesSpec,
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between triangulations; the pairs that stopped or started being neighbours are counted between consecutive ones (a flip and its undoing within one interval are not seen)"})
};

// The jam criteria (JamSpec::criterion), in the order of their names.
enum class JamCriterion : unsigned { first, persistent };
inline constexpr const char* kJamCriteria[] = {"first", "persistent"};

struct JamSpec {              // jam detection on the mean v_x of mobile bubbles
  double window = 20.0;
  double threshold = 2.5e-3;
  // "first": jammed at the first stuck window (first passage; the run may
  // stop there). "persistent": jammed only when every window from a stuck
  // one to the end of the run stays stuck, so the stick phase of a
  // stick-slip flow that slips again is not a jam; it never stops a run
  // early. `foamjam unjam` probes use "persistent" unless told otherwise.
  Choice criterion{kJamCriteria};
  bool stop = true;
  long every = 10;
  FOAMJAM_FIELDS(JamSpec,
      {"window", &S::window, "tau", Range::of(0, 1e9, "()"), {}, "trailing window"},
      {"threshold", &S::threshold, "<R>/tau", Range::above(0), {}, "a window is stuck when its mean v_x is below this (default: the foam advances less than 0.05 <R> in 20 tau)"},
      {"criterion", &S::criterion, "", {}, {}, "\"first\": jammed at the first stuck window; \"persistent\": only when every window from a stuck one to the end stays stuck"},
      {"stop", &S::stop, "", {}, {}, "end the run once jammed (\"first\" only)"},
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples of mean v_x"})
};

struct AutocorrelationSpec {  // velocity autocorrelation of the bubbles' fluctuations
  long every = 10;
  double max_lag = 50.0;
  std::string fluctuation = "instantaneous_mean";
  FOAMJAM_FIELDS(AutocorrelationSpec,
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples"},
      {"max_lag", &S::max_lag, "tau", Range::above(0), {}, "longest lag"},
      {"fluctuation", &S::fluctuation, "", {}, {"instantaneous_mean", "per_bubble"}, "what is correlated: v_i - <v>(t), the mean of all mobile bubbles at each sample removed (removes the collective stick-slip motion), or v_i with only each bubble's own time mean removed (keeps it); both remove each bubble's time mean"})
};

struct ContactNetworkSpec {   // snapshots of the strongly compressed contacts
  std::vector<double> times = {};
  double min_overlap = 0.05;
  FOAMJAM_FIELDS(ContactNetworkSpec,
      {"times", &S::times, "tau", Range::at_least(0), {}, "a snapshot at the first step with t >= each, in increasing order", "[] (the end of the run)"},
      {"min_overlap", &S::min_overlap, "R_i + R_j", Range::of(0, 1, "[)"), {}, "pairs with delta > min_overlap (R_i + R_j)"})
};

struct StressSpec {           // virial stress: totals, profiles across (y) and along (x), wall stresses
  long bins = 25;
  long x_bins = 20;
  long every = 10;
  FOAMJAM_FIELDS(StressSpec,
      {"bins", &S::bins, "", Range::of(1, 1e5, "[]"), {}, "y-bins across the channel (Irving-Kirkwood: each pair split along its segment)"},
      {"x_bins", &S::x_bins, "", Range::of(1, 1e5, "[]"), {}, "x-bins along the box (each pair at its midpoint)"},
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples"})
};

struct FieldSpec {            // Eulerian velocity and density on a grid, vorticity, flux through sections
  long nx = 40;                  // cells along x
  long ny = 0;                   // cells along y (0: cells as close to square as the box allows)
  long every = 10;
  std::vector<double> sections;  // x0, y0, x1, y1 per section, fractions of Lx and Ly
  double half_width = 1.0;       // of each section's band [<R>]
  FOAMJAM_FIELDS(FieldSpec,
      {"nx", &S::nx, "", Range::of(1, 1e4, "[]"), {}, "grid cells along x"},
      {"ny", &S::ny, "", Range::of(0, 1e4, "[]"), {}, "grid cells along y (0: round(nx Ly / Lx), at least 1)"},
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples"},
      {"sections", &S::sections, "", Range::of(0, 1, "[]"), {}, "sections for the area flux, four numbers each: x0, y0, x1, y1 as fractions of Lx and Ly (x periodic); the flux counts along the normal (y1 - y0, -(x1 - x0)), to the right of the direction from the first point to the second (a section drawn upwards counts the flow along +x)"},
      {"half_width", &S::half_width, "<R>", Range::of(0, 1e3, "(]"), {}, "half width of the band about each section whose bubbles carry its flux"})
};

struct ContactNumberSpec {    // contact number Z, and Z of the non-rattlers
  long every = 10;
  double min_overlap = 1e-9;
  FOAMJAM_FIELDS(ContactNumberSpec,
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples (a run that ends before the first is sampled at its end)"},
      {"min_overlap", &S::min_overlap, "R_i + R_j", Range::of(0, 1, "[)"), {}, "a contact is a pair with delta > min_overlap (R_i + R_j): above the overlaps FIRE leaves at its default tolerance (1e-10 <R>), below those of a packing at p = 1e-7 F0/<R>; raise it with prepare.tolerance"})
};

struct MsdSpec {              // mean-square displacement of the mobile bubbles against lag
  long every = 10;
  double max_lag = 50.0;
  std::string drift = "removed";
  FOAMJAM_FIELDS(MsdSpec,
      {"every", &S::every, "steps", Range::at_least(1), {}, "steps between samples of the unwrapped positions"},
      {"max_lag", &S::max_lag, "tau", Range::above(0), {}, "longest lag (the positions of the last max_lag are kept: 16 bytes per bubble per sample)"},
      {"drift", &S::drift, "", {}, {"removed", "kept"}, "\"removed\": the mean displacement of the mobile bubbles over each interval is taken off each (a driven flow's advection); \"kept\": raw displacements"})
};

struct OutflowSpec {          // a hopper's outflow: exits, flow rate, the clog and its arch
  double clog_time = 200.0;
  bool stop = true;
  std::string contact = "overlap";
  FOAMJAM_FIELDS(OutflowSpec,
      {"clog_time", &S::clog_time, "tau", Range::above(0), {}, "a clog: no bubble has passed the outlet line (domain.outlet_distance, checked every domain.outlet_every steps) for this long while bubbles are left upstream of the exit; it must exceed the pauses of an intermittent flow (docs/geometries.md)"},
      {"stop", &S::stop, "", {}, {}, "end the run at a clog, or when a sink has drained the hopper (each trial of a study then costs only its flow)"},
      {"contact", &S::contact, "", {}, {"overlap", "band"}, "what joins two bubbles of the clogging arch: an overlap (delta > 0), or the attraction band too (delta >= -eps)"})
};

struct AnalysisSpec {
  std::optional<VelocityProfileSpec> velocity_profile;
  std::optional<CentrelineSpec> centreline;
  std::optional<FluxSpec> flux;
  std::optional<SpectrumSpec> spectrum;
  std::optional<ContactChangesSpec> contact_changes;
  std::optional<NeighbourChangesSpec> neighbour_changes;
  std::optional<JamSpec> jam;
  std::optional<AutocorrelationSpec> autocorrelation;
  std::optional<ContactNetworkSpec> contact_network;
  std::optional<StressSpec> stress;
  std::optional<FieldSpec> field;
  std::optional<ContactNumberSpec> contact_number;
  std::optional<MsdSpec> msd;
  std::optional<OutflowSpec> outflow;
  bool empty() const {
    bool none = true;
    visit(*this, [&](const char*, const auto& spec, const char*) { none = none && !spec; });
    return none;
  }
  // Every analysis with its key (visit_sections in scene.hpp).
  template <class A, class V>
  static void visit(A& a, V&& v) {
    v("velocity_profile", a.velocity_profile, "time-averaged v_x(y) across the channel");
    v("centreline", a.centreline, "v_x on the centreline at several x', and its fluctuation");
    v("flux", a.flux, "area flux through cross-sections at several x'");
    v("spectrum", a.spectrum, "power spectrum of an energy's fluctuations");
    v("contact_changes", a.contact_changes, "contacts broken and formed per comparison");
    v("neighbour_changes", a.neighbour_changes, "topological neighbour changes (T1s) of the radical triangulation");
    v("jam", a.jam, "jam detection on the mean v_x of mobile bubbles");
    v("autocorrelation", a.autocorrelation, "velocity autocorrelation of the bubbles' fluctuations");
    v("contact_network", a.contact_network, "snapshots of the strongly compressed contacts");
    v("stress", a.stress, "virial stress: totals, profiles, wall stresses");
    v("field", a.field, "Eulerian velocity and density on a grid, its vorticity, and the area flux through sections");
    v("contact_number", a.contact_number, "contact number Z and Z of the non-rattlers (rattlers removed iteratively)");
    v("msd", a.msd, "mean-square displacement of the mobile bubbles against lag, from unwrapped positions");
    v("outflow", a.outflow, "a hopper's outflow: every exit (time, id, radius), the flow rate, the clog and its arch");
  }
};

}  // namespace foamjam
