// A sweep's merged file: every finished job file copied under /jobs, with
// the sweep text and its summary table; and the file of a job that failed
// before it could write one.
#include "foamjam/io/sweep_merge.hpp"

#include <algorithm>

#include "foamjam/analysis/stored.hpp"
#include "io/h5_util.hpp"

namespace foamjam {

using namespace h5;

void h5_write_failed(const std::string& path, const std::string& scene_json, const std::string& error) {
  FOAMJAM_H5_LOCK;
  Handle f(create_file(path, H5F_ACC_TRUNC), H5Fclose);
  if (f < 0) throw RunError("cannot create " + path);
  attr_string(f, "foamjam_status", "failed");
  attr_string(f, "foamjam_error", error);
  Handle g(group(f, "parameters"), H5Gclose);
  dataset_string(g, "scene", scene_json);
}

const std::vector<DigestColumn>& digest_columns() {
  static const std::vector<DigestColumn> cols = [] {
    std::vector<DigestColumn> c;
    for (const StoredForm* f : stored_forms())
      for (const StoredColumn& sc : f->columns) {
        DigestColumn::Source src{sc.attribute ? f->group : std::string(f->group) + "/" + sc.dataset, sc.attribute};
        auto it = std::find_if(c.begin(), c.end(), [&](const DigestColumn& d) { return d.name == sc.name; });
        if (it == c.end()) c.push_back(DigestColumn{sc.name, {src}});
        else it->from.push_back(src);
      }
    return c;
  }();
  return cols;
}

const std::string& JobDigest::operator[](const std::string& column) const {
  static const std::string none;
  const auto& cols = digest_columns();
  for (std::size_t k = 0; k < cols.size() && k < values.size(); ++k)
    if (column == cols[k].name) return values[k];
  return none;
}

namespace {

std::string middle_of(hid_t f, const std::string& dataset, const std::string& path) {
  if (!exists_in(f, dataset)) return "";
  const auto v = doubles_in(f, dataset, path);
  if (v.empty()) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.8g", v[v.size() / 2]);
  return b;
}

JobDigest digest_of(hid_t f, const std::string& path) {
  JobDigest d;
  d.status = attr_in(f, "/", "foamjam_status");
  d.finished = d.status == "complete" || d.status == "failed";
  d.error = attr_in(f, "/", "foamjam_error");
  for (const DigestColumn& c : digest_columns()) {
    std::string v;
    for (const auto& src : c.from) {
      v = src.attribute ? attr_in(f, src.object, src.attribute) : middle_of(f, src.object, path);
      if (!v.empty()) break;
    }
    d.values.push_back(v);
  }
  return d;
}

}  // namespace

void h5_merge_jobs(const std::string& out, const std::string& sweep_text, long count,
                   const std::function<MergeJob(long)>& job,
                   const std::function<void(long, const JobDigest&)>& digest, const std::string& table) {
  FOAMJAM_H5_LOCK;
  // Every handle closes when it leaves scope, also when an error
  // propagates (the output .tmp file must not stay open in the process).
  Handle f(create_file(out, H5F_ACC_TRUNC, false), H5Fclose);
  if (f.id < 0) throw InputError("output", "\"" + out + "\"", "cannot be created");
  attr_string(f, "foamjam_kind", "sweep");
  // /jobs holds one group per job: the new-style (dense) link storage, a
  // fractal heap and a B-tree of names, grows without rewriting its name
  // heap (the old-style group's local heap is one block).
  Handle jobs_gcpl(untimed(H5P_GROUP_CREATE), H5Pclose);
  H5Pset_link_creation_order(jobs_gcpl, H5P_CRT_ORDER_TRACKED);
  Handle js(checked(H5Gcreate2(f, "jobs", H5P_DEFAULT, jobs_gcpl, H5P_DEFAULT), "jobs"), H5Gclose);
  bool all = true;
  for (long k = 0; k < count; ++k) {
    const MergeJob j = job(k);
    Handle src(std::filesystem::exists(j.file) ? H5Fopen(j.file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT) : -1, H5Fclose);
    JobDigest d;
    if (src.id >= 0) d = digest_of(src, j.file);
    if (!d.finished) {
      digest(k, JobDigest{});
      all = false;
      continue;
    }
    Handle dst(group(js, j.name.c_str()), H5Gclose);
    H5G_info_t info;
    H5Gget_info(src, &info);
    for (hsize_t q = 0; q < info.nlinks; ++q) {
      char name[256] = {0};
      H5Lget_name_by_idx(src, ".", H5_INDEX_NAME, H5_ITER_INC, q, name, sizeof name, H5P_DEFAULT);
      check(H5Ocopy(src, name, dst, name, H5P_DEFAULT, H5P_DEFAULT), name);
    }
    attr_string(dst, "foamjam_status", d.status);
    if (!d.error.empty()) attr_string(dst, "foamjam_error", d.error);
    attr_string(dst, "axes", j.axes_json);
    digest(k, d);
  }
  {
    Handle sw(group(f, "sweep"), H5Gclose);
    dataset_string(sw, "sweep", sweep_text);
    dataset_string(sw, "summary_csv", table);
  }
  attr_string(f, "foamjam_status", all ? "complete" : "incomplete");
}

}  // namespace foamjam
