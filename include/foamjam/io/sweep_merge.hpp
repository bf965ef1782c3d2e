#pragma once
// A sweep's files (src/io/sweep_merge.cpp): the merged file of its jobs,
// and the file a job leaves when it fails before it could write a run file.
#include <functional>
#include <string>
#include <vector>

namespace foamjam {

// A job that failed before it could write a run file: root attributes
// foamjam_status = "failed", foamjam_error, and /parameters/scene.
void h5_write_failed(const std::string& path, const std::string& scene_json, const std::string& error);

// One job's headline values, read from its file while it is merged, in
// the order of digest_columns() ("" when the file lacks one; status
// "missing" when the job is not finished).
struct JobDigest {
  bool finished = false;  // status complete or failed
  std::string status = "missing", error;
  std::vector<std::string> values;
  // The value of a column by name ("" when absent or unknown).
  const std::string& operator[](const std::string& column) const;
};

// The summary CSV's result columns: each one's name and where a job file
// holds it. The one list the header, the rows and the digest come from.
struct DigestColumn {
  std::string name;
  // Where it is read, first found first: an HDF5 group's attribute, or
  // (attribute nullptr) the middle entry of a dataset.
  struct Source { std::string object; const char* attribute; };
  std::vector<Source> from;
};
// The columns of the stored forms (analysis/stored.hpp), in their order.
const std::vector<DigestColumn>& digest_columns();

// Merges job files into one sweep file, streaming: job(k) for k < count
// names job k's file, which is opened once (its digest read and passed to
// digest(k, d), its groups copied to /jobs/<name>/ with its status, error
// and axes as attributes), one at a time, in id order; unfinished ones are
// skipped (digest status "missing"). Then /sweep/sweep and
// /sweep/summary_csv (string datasets: an attribute is limited to 64 KB)
// get the sweep text and `table` as it stands after the last digest (the
// caller grows it row by row), and foamjam_status "complete" when every
// job was finished, else "incomplete".
struct MergeJob { std::string name, file, axes_json; };
void h5_merge_jobs(const std::string& out, const std::string& sweep_text, long count,
                   const std::function<MergeJob(long)>& job,
                   const std::function<void(long, const JobDigest&)>& digest, const std::string& table);

}  // namespace foamjam
