#pragma once
// The HDF5 building blocks of foamjam's files (internal to src/io): the
// one lock every HDF5 call takes (the serial library is not thread-safe,
// and sweeps run jobs concurrently), RAII handles, checked calls with the
// OS cause of a failed write, creation property lists without timestamps,
// attributes and string datasets, growing series, H5MD elements, StateIO
// on a group, and the readers on an open file.
#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/core/state_io.hpp"

namespace foamjam::h5 {


inline std::recursive_mutex& h5_mutex() {
  static std::recursive_mutex m;
  return m;
}

// An HDF5 handle closed (by its close function) when it leaves scope.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Handle() {
    if (id >= 0) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id; }
};

// A failed write names the cause when the system reported one that
// matters to the user (no space, file size limit, I/O error, quota).
inline std::string os_cause() {
  const int e = errno;
  if (e == ENOSPC || e == EFBIG || e == EIO || e == EDQUOT)
    return std::string(" (") + std::strerror(e) + ": the disk is full or the file may not grow; the file is incomplete)";
  return "";
}
inline void check(herr_t r, const char* what) {
  if (r < 0) throw RunError(std::string("HDF5 error: ") + what + os_cause());
}
inline hid_t checked(hid_t id, const char* what) {
  if (id < 0) throw RunError(std::string("HDF5 error: ") + what);
  return id;
}

// No HDF5 error stack on stderr (foamjam reports its own message), and no
// library shutdown at exit: every file is closed by its owner, and after a
// failed write (disk full) HDF5 1.10's exit handler crashes closing the
// file a second time.
struct Quiet {
  Quiet() {
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
};
const Quiet quiet_hdf5;

// Creation property lists without object modification times: an object
// header with a time stamp makes two writes of the same data differ in
// bytes (a re-merged sweep, a rerun). Created once, never closed.
inline hid_t untimed(hid_t cls) {
  hid_t q = H5Pcreate(cls);
  H5Pset_obj_track_times(q, false);
  return q;
}
inline hid_t untimed_gcpl() {
  static const hid_t p = untimed(H5P_GROUP_CREATE);
  return p;
}
inline hid_t untimed_dcpl() {
  static const hid_t p = untimed(H5P_DATASET_CREATE);
  return p;
}

// Every file foamjam writes has small chunk-index B-tree nodes (istore_k
// 4, not 32): a chunk index node then takes ~0.3 KB instead of ~2 KB per
// dataset, which made a short run's file, and each job of a sweep, mostly
// index. Run files use the 1.8 format (`newest_format`); the merged sweep
// file keeps the earliest, whose root group header holds no timestamps,
// so a merge writes the same bytes every time. Never the 1.10 format: its
// superblock's write flag makes a file left by a killed run, or one
// byte-copied while open for a checkpoint, unreadable without h5clear.
inline hid_t create_file(const std::string& path, unsigned flags, bool newest_format = true) {
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_istore_k(fcpl, 4);
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (newest_format) H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  const hid_t f = H5Fcreate(path.c_str(), flags, fcpl, fapl);
  return f;
}

inline hid_t group(hid_t parent, const char* name) {
  return checked(H5Gcreate2(parent, name, H5P_DEFAULT, untimed_gcpl(), H5P_DEFAULT), name);
}

inline void attr_string(hid_t obj, const char* name, const std::string& v) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, std::max<size_t>(1, v.size()));
  H5Tset_strpad(t, H5T_STR_NULLTERM);
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  Handle a(checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, t, v.c_str()), name);
}

// A text as a scalar string dataset: unlike an attribute (64 KB in
// compact storage), a dataset has no size limit, so texts that grow with a
// sweep's job count (its summary table, its job list) go here.
inline void dataset_string(hid_t loc, const char* name, const std::string& v) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, std::max<size_t>(1, v.size()));
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  Handle ds(checked(H5Dcreate2(loc, name, t, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), name), H5Dclose);
  check(H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.c_str()), name);
}

inline void attr_strings(hid_t obj, const char* name, const std::vector<std::string>& v) {
  size_t len = 1;
  for (auto& s : v) len = std::max(len, s.size() + 1);
  std::vector<char> buf(len * v.size(), 0);
  for (size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * len, v[i].data(), v[i].size());
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, len);
  hsize_t n = v.size();
  Handle sp(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle a(checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, t, buf.data()), name);
}

inline void attr_ints(hid_t obj, const char* name, const std::vector<int>& v) {
  hsize_t n = v.size();
  Handle sp(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle a(checked(H5Acreate2(obj, name, H5T_NATIVE_INT, sp, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, H5T_NATIVE_INT, v.data()), name);
}

inline void attr_double(hid_t obj, const char* name, double v) {
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  Handle a(checked(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, H5T_NATIVE_DOUBLE, &v), name);
}

inline hid_t dcpl_chunked(int rank, const hsize_t* chunk) {
  hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(p, rank, chunk);
  H5Pset_obj_track_times(p, false);
  return p;
}

// A dataset growing along its first dimension.
struct Series {
  hid_t ds = -1;
  hid_t type = -1;
  int rank = 1;
  hsize_t row[3] = {0, 0, 0};  // shape of one row: [1, N, 2] or [1]
  hsize_t n = 0;

  void create(hid_t parent, const char* name, hid_t t, int r, const hsize_t* row_shape, hsize_t chunk_rows) {
    type = t;
    rank = r;
    hsize_t dims[3] = {0, 0, 0}, maxd[3] = {H5S_UNLIMITED, 0, 0}, chunk[3] = {chunk_rows, 0, 0};
    for (int k = 1; k < r; ++k) dims[k] = maxd[k] = chunk[k] = row[k] = row_shape[k];
    row[0] = 1;
    Handle sp(H5Screate_simple(r, dims, maxd), H5Sclose);
    Handle p(dcpl_chunked(r, chunk), H5Pclose);
    ds = checked(H5Dcreate2(parent, name, t, sp, H5P_DEFAULT, p, H5P_DEFAULT), name);
  }
  void append(const void* data, hsize_t rows) {
    if (rows == 0) return;
    hsize_t dims[3] = {n + rows, row[1], row[2]};
    check(H5Dset_extent(ds, dims), "extend dataset");
    Handle fs(H5Dget_space(ds), H5Sclose);
    hsize_t start[3] = {n, 0, 0}, count[3] = {rows, row[1], row[2]};
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
    Handle ms(H5Screate_simple(rank, count, nullptr), H5Sclose);
    check(H5Dwrite(ds, type, ms, fs, H5P_DEFAULT, data), "write dataset");
    n += rows;
  }
  void close() { if (ds >= 0) H5Dclose(ds); ds = -1; }
  // An existing series (a reopened file): its type, row shape and length.
  void open(hid_t parent, const char* name, hid_t t) {
    type = t;
    ds = checked(H5Dopen2(parent, name, H5P_DEFAULT), name);
    Handle sp(H5Dget_space(ds), H5Sclose);
    rank = H5Sget_simple_extent_ndims(sp);
    hsize_t dims[3] = {0, 0, 0};
    H5Sget_simple_extent_dims(sp, dims, nullptr);
    n = dims[0];
    row[0] = 1; row[1] = dims[1]; row[2] = dims[2];
  }
};

// An H5MD time-dependent element: step, time, value.
struct Element {
  hid_t g = -1;
  Series step, time, value;
  // H5MD's unit attributes: `unit` on value, "tau" on time (step has none).
  void create(hid_t parent, const char* name, int value_rank, const hsize_t* row_shape, hsize_t chunk_rows,
              const std::string& unit, hid_t value_type = H5T_NATIVE_DOUBLE) {
    g = group(parent, name);
    hsize_t one[1] = {1};
    step.create(g, "step", H5T_NATIVE_LLONG, 1, one, chunk_rows);
    time.create(g, "time", H5T_NATIVE_DOUBLE, 1, one, chunk_rows);
    value.create(g, "value", value_type, value_rank, row_shape, chunk_rows);
    attr_string(time.ds, "unit", "tau");
    attr_string(value.ds, "unit", unit);
  }
  void close() { step.close(); time.close(); value.close(); if (g >= 0) H5Gclose(g); g = -1; }
  void open(hid_t parent, const char* name, hid_t value_type = H5T_NATIVE_DOUBLE) {
    g = checked(H5Gopen2(parent, name, H5P_DEFAULT), name);
    step.open(g, "step", H5T_NATIVE_LLONG);
    time.open(g, "time", H5T_NATIVE_DOUBLE);
    value.open(g, "value", value_type);
  }
};

// StateIO on an HDF5 group: one 1-D dataset per name (doubles, or 64-bit
// unsigned integers).
class H5State final : public StateIO {
 public:
  H5State(hid_t g, bool loading) : g_(g), loading_(loading) {}
  bool loading() const override { return loading_; }
  void io(const std::string& name, std::vector<double>& v) override { rw(name, H5T_NATIVE_DOUBLE, v); }
  void io(const std::string& name, std::vector<std::uint64_t>& v) override { rw(name, H5T_NATIVE_UINT64, v); }

 private:
  template <class T>
  void rw(const std::string& name, hid_t type, std::vector<T>& v) {
    if (!loading_) {
      hsize_t n = v.size();
      Handle sp(H5Screate_simple(1, &n, nullptr), H5Sclose);
      Handle ds(checked(H5Dcreate2(g_, name.c_str(), type, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), name.c_str()), H5Dclose);
      if (n) check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name.c_str());
      return;
    }
    Handle ds(H5Dopen2(g_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (ds < 0) throw InputError("checkpoint", "\"" + name + "\"", "is missing from the checkpoint (written by another version?)");
    Handle sp(H5Dget_space(ds), H5Sclose);
    hsize_t n = 0;
    H5Sget_simple_extent_dims(sp, &n, nullptr);
    v.resize(n);
    if (n) check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name.c_str());
  }
  hid_t g_;
  bool loading_;
};


struct File {
  hid_t id;
  explicit File(const std::string& path) {
    id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) throw InputError("file", "\"" + path + "\"", "is not a readable HDF5 file");
  }
  ~File() { H5Fclose(id); }
};

// Readers on an open file (each public reader opens its file once and
// calls these; the sweep merge reads many values of one job file this way).
inline bool exists_in(hid_t f, const std::string& object) {
  // Check each prefix: H5Lexists fails on a missing intermediate group.
  std::size_t pos = 0;
  while (pos < object.size()) {
    std::size_t next = object.find('/', pos + 1);
    if (next == std::string::npos) next = object.size();
    const std::string cur = object.substr(0, next);
    if (cur != "/" && H5Lexists(f, cur.c_str(), H5P_DEFAULT) <= 0) return false;
    pos = next;
  }
  return true;
}

inline std::vector<double> doubles_in(hid_t f, const std::string& dataset, const std::string& path) {
  Handle ds(H5Dopen2(f, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw InputError("dataset", dataset, "not found in " + path);
  Handle sp(H5Dget_space(ds), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  std::vector<double> out(std::size_t(std::max<hssize_t>(0, n)));
  if (n > 0) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  return out;
}

// An attribute as text ("" when the object or the attribute is missing);
// numbers with 10 significant digits.
inline std::string attr_in(hid_t f, const std::string& object, const std::string& name) {
  if (object != "/" && !exists_in(f, object)) return "";
  hid_t o = H5Oopen(f, object.c_str(), H5P_DEFAULT);
  if (o < 0) return "";
  if (H5Aexists(o, name.c_str()) <= 0) { H5Oclose(o); return ""; }
  Handle a(H5Aopen(o, name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle t(H5Aget_type(a), H5Tclose);
  std::string s;
  if (H5Tget_class(t) == H5T_FLOAT) {
    double v = 0;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    s = buf;
  } else {
    // Fixed-length strings; of an array, the first (the buffer holds all).
    Handle sp(H5Aget_space(a), H5Sclose);
    const hssize_t n = std::max<hssize_t>(1, H5Sget_simple_extent_npoints(sp));
    std::vector<char> buf(H5Tget_size(t) * std::size_t(n) + 1, '\0');
    H5Aread(a, t, buf.data());
    s.assign(buf.data(), strnlen(buf.data(), H5Tget_size(t)));
  }
  H5Oclose(o);
  return s;
}

// A fixed-length string array attribute, every element ({} when absent).
inline std::vector<std::string> attr_strings_in(hid_t f, const std::string& object, const std::string& name) {
  std::vector<std::string> out;
  if (object != "/" && !exists_in(f, object)) return out;
  Handle o(H5Oopen(f, object.c_str(), H5P_DEFAULT), H5Oclose);
  if (o < 0 || H5Aexists(o, name.c_str()) <= 0) return out;
  Handle a(H5Aopen(o, name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle t(H5Aget_type(a), H5Tclose);
  if (H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) > 0) return out;
  Handle sp(H5Aget_space(a), H5Sclose);
  const std::size_t n = std::size_t(std::max<hssize_t>(1, H5Sget_simple_extent_npoints(sp))), len = H5Tget_size(t);
  std::vector<char> buf(len * n, '\0');
  H5Aread(a, t, buf.data());
  for (std::size_t k = 0; k < n; ++k) out.emplace_back(buf.data() + k * len, strnlen(buf.data() + k * len, len));
  return out;
}

}  // namespace foamjam::h5

#define FOAMJAM_H5_LOCK std::lock_guard<std::recursive_mutex> h5_guard_(::foamjam::h5::h5_mutex())
