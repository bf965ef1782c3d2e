#pragma once
// H5MD 1.1 output (dimension 2) for one realisation. hdf5.h stays in
// src/io/h5md.cpp. Layout:
//   /h5md                      version, author, creator
//   /particles/bubbles/box     dimension=2, boundary=[periodic, none], edges=[Lx, Ly]
//   /particles/bubbles/{position,velocity,force}/{step,time,value[T][N][2]}
//   /particles/bubbles/radius[N], fixed[N] (int8)
//   /observables/<name>/{step,time,value[T]}
//   /parameters/scene          the resolved scene JSON (string), attrs: derived values
//   /analysis/<name>/...       results of the analyses the scene asked for
//   /run_info                  wall time, threads (varies run to run; not part of results)
// Rows are bubble ids (files do not depend on memory order). The root
// attribute foamjam_status is "running", "complete" or "failed" (with
// foamjam_error); a reader trusts a file only when it is "complete".
// Every HDF5 call of foamjam goes through one lock (h5md.cpp): the serial
// HDF5 library is not thread-safe, and sweeps run jobs concurrently.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "foamjam/core/particles.hpp"
#include "foamjam/core/state_io.hpp"

namespace foamjam {

class H5mdWriter {
 public:
  // Creates the file (truncating only when overwrite is true). Throws
  // InputError when the file cannot be created.
  H5mdWriter(const std::string& path, bool overwrite, double Lx, double Ly, const Particles& p,
             const std::string& scene_json);
  // Reopens a file written by this class (a restored checkpoint) to
  // append to it.
  struct Reopen {};
  H5mdWriter(const std::string& path, Reopen);
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  void write_frame(long step, double time, const Particles& p);
  // Observables: declare names once, then append rows of values.
  // expected_rows: the samples the run will write (sizes the chunks).
  void declare_observables(const std::vector<std::string>& names, std::size_t expected_rows = 4096);
  void append_observables(long step, double time, const std::vector<double>& values);
  void set_parameter(const std::string& name, double value);
  void set_parameter(const std::string& name, const std::string& value);
  void set_run_info(const std::string& name, double value);
  // An attribute of a group under the root (created when missing): run
  // summaries that are neither parameters nor a named analysis (/drive).
  void set_group_attr(const std::string& group, const std::string& name, double value);
  // /analysis/<analysis>/<dataset>: a double array of shape dims with a
  // "units" attribute; attributes on the analysis group.
  void write_analysis(const std::string& analysis, const std::string& dataset, const std::vector<double>& data,
                      const std::vector<std::size_t>& dims, const std::string& units);
  void set_analysis_attr(const std::string& analysis, const std::string& name, const std::string& value);
  void set_analysis_attr(const std::string& analysis, const std::string& name, double value);
  void flush();
  // Checkpoint: flush, copy the file to dst.tmp, add /checkpoint (what
  // `save` writes), rename to dst. The output itself is not changed.
  void snapshot(const std::string& dst, const std::function<void(StateIO&)>& save);
  // In a reopened checkpoint copy: read /checkpoint through `load`, then
  // remove the group.
  void load_checkpoint(const std::function<void(StateIO&)>& load);
  const std::string& path() const;
  void finish(const std::string& status, const std::string& error = "");

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A job that failed before it could write a run file: root attributes
// foamjam_status = "failed", foamjam_error, and /parameters/scene.
void h5_write_failed(const std::string& path, const std::string& scene_json, const std::string& error);

// One job's headline values, read from its file while it is merged (""
// when the file lacks them; status "missing" when it is not finished).
struct JobDigest {
  bool finished = false;  // status complete or failed
  std::string status = "missing", error, centreline_vx, fluctuation, jammed, F_u, runtime_s, F_d_realised, F_d_wall,
              depleted, pressure, mu_wall;
};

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

// Minimal reader used by tests and tools: a dataset as doubles (any numeric
// type, flattened), a string dataset, a root attribute.
std::vector<double> h5_read_doubles(const std::string& path, const std::string& dataset);
std::string h5_read_string(const std::string& path, const std::string& dataset);
std::string h5_read_root_attr(const std::string& path, const std::string& name);
// A foamjam file's foamjam_status; "" when the file is missing, unreadable
// or has none (a reader's "is this finished?" without exceptions).
std::string h5_status(const std::string& path);
bool h5_exists(const std::string& path, const std::string& object);
std::string h5_read_attr(const std::string& path, const std::string& object, const std::string& name);
// Names of the members of a group (empty if it does not exist).
std::vector<std::string> h5_list(const std::string& path, const std::string& group);

}  // namespace foamjam
