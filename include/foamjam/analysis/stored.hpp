#pragma once
// An analysis's results as an output file holds them, described by the
// code that writes them: what `foamjam analyze` prints of them and which
// columns of a sweep's summary CSV they fill. Each form is defined in the
// file of its analysis, beside its write(), so a dataset or attribute name
// is spelled in one file; stored_forms() lists them in the order analyze
// prints them and the CSV columns follow.
#include <string>
#include <vector>

namespace foamjam {

struct Scene;

// One group of a file, read by name: the stored values a summary prints.
class StoredGroup {
 public:
  StoredGroup(const std::string& path, std::string group) : path_(path), group_(std::move(group)) {}
  const std::string& path() const { return path_; }
  const std::string& group() const { return group_; }
  // An attribute of the group as text ("" when absent).
  std::string attr(const char* key) const;
  // A dataset of the group ({} when absent).
  std::vector<double> doubles(const char* dataset) const;
  bool has(const char* dataset) const;

 private:
  const std::string& path_;
  std::string group_;
};

// One column of the sweep summary: the group's attribute `attribute`, or,
// with attribute nullptr, the middle entry of its dataset `dataset`.
struct StoredColumn {
  const char* name;
  const char* attribute;
  const char* dataset = nullptr;
};

struct StoredForm {
  const char* group;  // its path in a job's file, e.g. "/analysis/jam"
  // The lines `analyze` prints under its heading (the scene is the file's).
  void (*summary)(const StoredGroup& g, const Scene& s) = nullptr;
  // Its columns of the sweep summary. Two forms may fill one column (an
  // unjam's F_u, a ramp's F_ramp): the first that has a value gives it.
  std::vector<StoredColumn> columns;
};

// /run_info's wall time attribute: written by every job kind's runner, read
// by kRunInfoForm's summary column.
inline constexpr const char* kWallSecondsAttr = "wall_seconds";

// Every form, in the order `analyze` prints them; the summary's columns
// are theirs in this order, each name once (src/analysis/stored.cpp).
const std::vector<const StoredForm*>& stored_forms();
// The form of the group at `group` (nullptr: none).
const StoredForm* stored_form(const std::string& group);

// Each defined in the file that writes its group.
extern const StoredForm kDriveForm, kObstacleForm, kShearForm, kCentrelineForm, kFluxForm, kVelocityProfileForm,
    kSpectrumForm, kContactChangesForm, kContactNetworkForm, kNeighbourChangesForm, kAutocorrelationForm,
    kStressForm, kFieldForm, kContactNumberForm, kMsdForm, kJamForm, kRampForm, kUnjammingForm, kCompressionForm, kBulkShearForm, kOutflowForm, kRunInfoForm;

}  // namespace foamjam
