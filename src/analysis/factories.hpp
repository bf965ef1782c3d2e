#pragma once
// One factory per analysis kind, each defined in the analysis's own file
// (src/analysis/<kind>.cpp); build_analyses (analyses.cpp) calls the ones a
// scene names.
#include <memory>

#include "foamjam/analysis/analysis.hpp"

namespace foamjam {

std::unique_ptr<Analysis> make_velocity_profile(const VelocityProfileSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_centreline(const CentrelineSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_flux(const FluxSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_spectrum(const SpectrumSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_contact_changes(const ContactChangesSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_neighbour_changes(const NeighbourChangesSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_jam(const JamSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_autocorrelation(const AutocorrelationSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_contact_network(const ContactNetworkSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_stress(const StressSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_field(const FieldSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_contact_number(const ContactNumberSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_msd(const MsdSpec& s, const AnalysisContext& c);
std::unique_ptr<Analysis> make_outflow(const OutflowSpec& s, const AnalysisContext& c);

}  // namespace foamjam
