#include "foamjam/analysis/stored.hpp"

#include "foamjam/io/h5_read.hpp"

namespace foamjam {

std::string StoredGroup::attr(const char* key) const { return h5_read_attr(path_, group_, key); }

bool StoredGroup::has(const char* dataset) const { return h5_exists(path_, group_ + "/" + dataset); }

std::vector<double> StoredGroup::doubles(const char* dataset) const {
  return has(dataset) ? h5_read_doubles(path_, group_ + "/" + dataset) : std::vector<double>{};
}

const std::vector<const StoredForm*>& stored_forms() {
  // The drive and the boundaries first, then the flow, the jam and
  // unjamming verdicts, the stress and contact measures, the cost: the
  // order of the summary's columns.
  static const std::vector<const StoredForm*> forms = {
      &kDriveForm,          &kObstacleForm,       &kShearForm,          &kBulkShearForm,      &kCentrelineForm,
      &kJamForm,            &kUnjammingForm,      &kRampForm,           &kCompressionForm,    &kStressForm,
      &kContactNumberForm,  &kContactChangesForm, &kNeighbourChangesForm, &kRunInfoForm,
      &kFluxForm,           &kVelocityProfileForm, &kSpectrumForm,      &kContactNetworkForm,
      &kAutocorrelationForm, &kFieldForm,          &kMsdForm,            &kOutflowForm,
  };
  return forms;
}

const StoredForm* stored_form(const std::string& group) {
  for (const StoredForm* f : stored_forms())
    if (group == f->group) return f;
  return nullptr;
}

}  // namespace foamjam
