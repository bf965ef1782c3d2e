#pragma once
// H5MD 1.1 output (dimension 2) for one realisation. hdf5.h stays in
// src/io/. Layout:
//   /h5md                      version, author, creator
//   /particles/bubbles/box     dimension=2, boundary=[periodic, none] (a channel) or
//                              [periodic, periodic] (a periodic box), walls (text), edges=[Lx, Ly]
//   /particles/bubbles/{position,velocity,force}/{step,time,value[T][N][2]}
//   /particles/bubbles/image/{step,time,value[T][N][2] (int32)}: periods crossed;
//                              the unwrapped position is position + image * edges
// Every value dataset has a `unit` attribute (H5MD's), every time dataset
// unit "tau"; radius, fixed and the box's edges have theirs.
//   /particles/bubbles/radius[N], fixed[N] (int8)
//   /observables/<name>/{step,time,value[T]}
//   /parameters/scene          the resolved scene JSON (string), attrs: derived values
//   /analysis/<name>/...       results of the analyses the scene asked for
//   /run_info                  wall time, threads (varies run to run; not part of results)
// Rows are bubble ids (files do not depend on memory order). The root
// attribute foamjam_status is "running", "complete" or "failed" (with
// foamjam_error); a reader trusts a file only when it is "complete".
// Every HDF5 call of foamjam goes through one lock (src/io/h5_util.hpp):
// the serial HDF5 library is not thread-safe, and sweeps run jobs
// concurrently. Reading files: io/h5_read.hpp; a sweep's merged file:
// io/sweep_merge.hpp.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "foamjam/core/box_label.hpp"
#include "foamjam/analysis/frame_fields.hpp"
#include "foamjam/core/particles.hpp"
#include "foamjam/core/state_io.hpp"
#include "foamjam/io/h5_read.hpp"

namespace foamjam {

class H5mdWriter {
 public:
  // Creates the file (truncating only when overwrite is true). Throws
  // InputError when the file cannot be created.
  // The box group is written from `box` (Domain::label()).
  H5mdWriter(const std::string& path, bool overwrite, const BoxLabel& box, const Particles& p,
             const std::string& scene_json);
  // Reopens a file written by this class (a restored checkpoint) to
  // append to it.
  struct Reopen {};
  H5mdWriter(const std::string& path, Reopen);
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  void write_frame(long step, double time, const Particles& p);
  // The per-bubble fields of the frames (/particles/bubbles/contacts,
  // stress, pressure): declared once before the first frame, then each
  // frame's values right after its write_frame.
  void declare_frame_fields(bool contacts, bool stress);
  void write_frame_fields(long step, double time, const Particles& p, const FrameFields& f);
  // Lees-Edwards: the images' offset along x at each frame
  // (/particles/bubbles/lees_edwards_offset, a time series beside the
  // positions; a run continued from a frame takes it from there): declared
  // once, then a value right after each write_frame.
  void declare_frame_offset();
  void write_frame_offset(long step, double time, double offset);
  // Observables: declare names and their units once, then append rows of
  // values. expected_rows: the samples the run will write (sizes the chunks).
  void declare_observables(const std::vector<std::string>& names, const std::vector<std::string>& units,
                           std::size_t expected_rows = 4096);
  void append_observables(long step, double time, const std::vector<double>& values);
  void set_parameter(const std::string& name, double value);
  void set_parameter(const std::string& name, const std::string& value);
  void set_run_info(const std::string& name, double value);
  // An attribute of a group under the root (created when missing): run
  // summaries that are neither parameters nor a named analysis (/drive).
  void set_group_attr(const std::string& group, const std::string& name, double value);
  void set_group_attr(const std::string& group, const std::string& name, const std::string& value);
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

}  // namespace foamjam
