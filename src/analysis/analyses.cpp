// The registry of the in-process analyses: the ones a scene names, in a
// fixed order (each kind lives in its own file, src/analysis/<kind>.cpp;
// none exists unless the scene names it). Every analysis sums serially
// over bubbles in memory order at its sample steps: the memory order is a
// function of the state only, so results do not depend on the thread count.
#include "foamjam/analysis/analysis.hpp"
#include "analysis/factories.hpp"

namespace foamjam {

std::vector<std::unique_ptr<Analysis>> build_analyses(const AnalysisSpec& spec, const AnalysisContext& ctx) {
  std::vector<std::unique_ptr<Analysis>> out;
  if (spec.velocity_profile) out.push_back(make_velocity_profile(*spec.velocity_profile, ctx));
  if (spec.centreline) out.push_back(make_centreline(*spec.centreline, ctx));
  if (spec.flux) out.push_back(make_flux(*spec.flux, ctx));
  if (spec.spectrum) out.push_back(make_spectrum(*spec.spectrum, ctx));
  if (spec.contact_changes) out.push_back(make_contact_changes(*spec.contact_changes, ctx));
  if (spec.neighbour_changes) out.push_back(make_neighbour_changes(*spec.neighbour_changes, ctx));
  if (spec.jam) out.push_back(make_jam(*spec.jam, ctx));
  if (spec.autocorrelation) out.push_back(make_autocorrelation(*spec.autocorrelation, ctx));
  if (spec.contact_network) out.push_back(make_contact_network(*spec.contact_network, ctx));
  if (spec.stress) out.push_back(make_stress(*spec.stress, ctx));
  if (spec.field) out.push_back(make_field(*spec.field, ctx));
  if (spec.contact_number) out.push_back(make_contact_number(*spec.contact_number, ctx));
  if (spec.msd) out.push_back(make_msd(*spec.msd, ctx));
  if (spec.outflow) out.push_back(make_outflow(*spec.outflow, ctx));
  return out;
}

}  // namespace foamjam
