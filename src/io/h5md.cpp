// H5MD writer and a small reader, on the HDF5 C API. Every HDF5 call is made
// from the thread that owns the writer (the serial HDF5 library is not
// thread-safe). Object modification times are not stored, so two runs of
// the same scene produce the same data and metadata.
#include "foamjam/io/h5md.hpp"

#include <hdf5.h>

#include <cstdio>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>

#include <cerrno>
#include <cstring>

#include "foamjam/core/error.hpp"

namespace foamjam {
namespace {

std::recursive_mutex& h5_mutex() {
  static std::recursive_mutex m;
  return m;
}
#define FOAMJAM_H5_LOCK std::lock_guard<std::recursive_mutex> h5_guard_(h5_mutex())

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
std::string os_cause() {
  const int e = errno;
  if (e == ENOSPC || e == EFBIG || e == EIO || e == EDQUOT)
    return std::string(" (") + std::strerror(e) + ": the disk is full or the file may not grow; the file is incomplete)";
  return "";
}
void check(herr_t r, const char* what) {
  if (r < 0) throw RunError(std::string("HDF5 error: ") + what + os_cause());
}
hid_t checked(hid_t id, const char* what) {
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
hid_t untimed(hid_t cls) {
  hid_t q = H5Pcreate(cls);
  H5Pset_obj_track_times(q, false);
  return q;
}
hid_t untimed_gcpl() {
  static const hid_t p = untimed(H5P_GROUP_CREATE);
  return p;
}
hid_t untimed_dcpl() {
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
hid_t create_file(const std::string& path, unsigned flags, bool newest_format = true) {
  hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_istore_k(fcpl, 4);
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (newest_format) H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  const hid_t f = H5Fcreate(path.c_str(), flags, fcpl, fapl);
  H5Pclose(fapl);
  H5Pclose(fcpl);
  return f;
}

hid_t group(hid_t parent, const char* name) {
  return checked(H5Gcreate2(parent, name, H5P_DEFAULT, untimed_gcpl(), H5P_DEFAULT), name);
}

void attr_string(hid_t obj, const char* name, const std::string& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<size_t>(1, v.size()));
  H5Tset_strpad(t, H5T_STR_NULLTERM);
  hid_t sp = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  hid_t a = checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), name);
  check(H5Awrite(a, t, v.c_str()), name);
  H5Aclose(a); H5Sclose(sp); H5Tclose(t);
}

// A text as a scalar string dataset: unlike an attribute (64 KB in
// compact storage), a dataset has no size limit, so texts that grow with a
// sweep's job count (its summary table, its job list) go here.
void dataset_string(hid_t loc, const char* name, const std::string& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<size_t>(1, v.size()));
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t ds = checked(H5Dcreate2(loc, name, t, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), name);
  check(H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.c_str()), name);
  H5Dclose(ds); H5Sclose(sp); H5Tclose(t);
}

void attr_strings(hid_t obj, const char* name, const std::vector<std::string>& v) {
  size_t len = 1;
  for (auto& s : v) len = std::max(len, s.size() + 1);
  std::vector<char> buf(len * v.size(), 0);
  for (size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * len, v[i].data(), v[i].size());
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, len);
  hsize_t n = v.size();
  hid_t sp = H5Screate_simple(1, &n, nullptr);
  hid_t a = checked(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), name);
  check(H5Awrite(a, t, buf.data()), name);
  H5Aclose(a); H5Sclose(sp); H5Tclose(t);
}

void attr_ints(hid_t obj, const char* name, const std::vector<int>& v) {
  hsize_t n = v.size();
  hid_t sp = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  hid_t a = checked(H5Acreate2(obj, name, H5T_NATIVE_INT, sp, H5P_DEFAULT, H5P_DEFAULT), name);
  check(H5Awrite(a, H5T_NATIVE_INT, v.data()), name);
  H5Aclose(a); H5Sclose(sp);
}

void attr_double(hid_t obj, const char* name, double v) {
  hid_t sp = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  hid_t a = checked(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT), name);
  check(H5Awrite(a, H5T_NATIVE_DOUBLE, &v), name);
  H5Aclose(a); H5Sclose(sp);
}

hid_t dcpl_chunked(int rank, const hsize_t* chunk) {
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
    hid_t sp = H5Screate_simple(r, dims, maxd);
    hid_t p = dcpl_chunked(r, chunk);
    ds = checked(H5Dcreate2(parent, name, t, sp, H5P_DEFAULT, p, H5P_DEFAULT), name);
    H5Pclose(p);
    H5Sclose(sp);
  }
  void append(const void* data, hsize_t rows) {
    if (rows == 0) return;
    hsize_t dims[3] = {n + rows, row[1], row[2]};
    check(H5Dset_extent(ds, dims), "extend dataset");
    hid_t fs = H5Dget_space(ds);
    hsize_t start[3] = {n, 0, 0}, count[3] = {rows, row[1], row[2]};
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
    hid_t ms = H5Screate_simple(rank, count, nullptr);
    check(H5Dwrite(ds, type, ms, fs, H5P_DEFAULT, data), "write dataset");
    H5Sclose(ms);
    H5Sclose(fs);
    n += rows;
  }
  void close() { if (ds >= 0) H5Dclose(ds); ds = -1; }
  // An existing series (a reopened file): its type, row shape and length.
  void open(hid_t parent, const char* name, hid_t t) {
    type = t;
    ds = checked(H5Dopen2(parent, name, H5P_DEFAULT), name);
    hid_t sp = H5Dget_space(ds);
    rank = H5Sget_simple_extent_ndims(sp);
    hsize_t dims[3] = {0, 0, 0};
    H5Sget_simple_extent_dims(sp, dims, nullptr);
    H5Sclose(sp);
    n = dims[0];
    row[0] = 1; row[1] = dims[1]; row[2] = dims[2];
  }
};

// An H5MD time-dependent element: step, time, value.
struct Element {
  hid_t g = -1;
  Series step, time, value;
  void create(hid_t parent, const char* name, int value_rank, const hsize_t* row_shape, hsize_t chunk_rows) {
    g = group(parent, name);
    hsize_t one[1] = {1};
    step.create(g, "step", H5T_NATIVE_LLONG, 1, one, chunk_rows);
    time.create(g, "time", H5T_NATIVE_DOUBLE, 1, one, chunk_rows);
    value.create(g, "value", H5T_NATIVE_DOUBLE, value_rank, row_shape, chunk_rows);
  }
  void close() { step.close(); time.close(); value.close(); if (g >= 0) H5Gclose(g); g = -1; }
  void open(hid_t parent, const char* name) {
    g = checked(H5Gopen2(parent, name, H5P_DEFAULT), name);
    step.open(g, "step", H5T_NATIVE_LLONG);
    time.open(g, "time", H5T_NATIVE_DOUBLE);
    value.open(g, "value", H5T_NATIVE_DOUBLE);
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
      hid_t sp = H5Screate_simple(1, &n, nullptr);
      hid_t ds = checked(H5Dcreate2(g_, name.c_str(), type, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), name.c_str());
      if (n) check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name.c_str());
      H5Dclose(ds);
      H5Sclose(sp);
      return;
    }
    hid_t ds = H5Dopen2(g_, name.c_str(), H5P_DEFAULT);
    if (ds < 0) throw InputError("checkpoint", "\"" + name + "\"", "is missing from the checkpoint (written by another version?)");
    hid_t sp = H5Dget_space(ds);
    hsize_t n = 0;
    H5Sget_simple_extent_dims(sp, &n, nullptr);
    v.resize(n);
    if (n) check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name.c_str());
    H5Sclose(sp);
    H5Dclose(ds);
  }
  hid_t g_;
  bool loading_;
};

}  // namespace

struct H5mdWriter::Impl {
  std::string path;
  hid_t file = -1, particles = -1, bubbles = -1, observables = -1, parameters = -1, run_info = -1;
  std::size_t n = 0;
  Element position, velocity, force;
  std::vector<std::string> obs_names;
  std::vector<Element> obs;
  std::vector<long long> obs_step;
  std::vector<double> obs_time;
  std::vector<std::vector<double>> obs_values;
  std::vector<double> buf;

  void flush_observables() {
    if (obs_step.empty()) return;
    for (std::size_t k = 0; k < obs.size(); ++k) {
      obs[k].step.append(obs_step.data(), obs_step.size());
      obs[k].time.append(obs_time.data(), obs_time.size());
      obs[k].value.append(obs_values[k].data(), obs_values[k].size());
      obs_values[k].clear();
    }
    obs_step.clear();
    obs_time.clear();
  }
};

H5mdWriter::H5mdWriter(const std::string& path, bool overwrite, double Lx, double Ly, const Particles& p,
                       const std::string& scene_json)
    : impl_(std::make_unique<Impl>()) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.path = path;
  m.file = create_file(path, overwrite ? H5F_ACC_TRUNC : H5F_ACC_EXCL);
  if (m.file < 0)
    throw InputError("output", "\"" + path + "\"",
                     "cannot be created (does the directory exist and is it writable? is the file open elsewhere?)");
  attr_string(m.file, "foamjam_status", "running");
  hid_t h5md = group(m.file, "h5md");
  attr_ints(h5md, "version", {1, 1});
  hid_t author = group(h5md, "author");
  attr_string(author, "name", "foamjam user");
  H5Gclose(author);
  hid_t creator = group(h5md, "creator");
  attr_string(creator, "name", "foamjam");
  attr_string(creator, "version", FOAMJAM_VERSION);
  H5Gclose(creator);
  H5Gclose(h5md);

  m.particles = group(m.file, "particles");
  m.bubbles = group(m.particles, "bubbles");
  hid_t box = group(m.bubbles, "box");
  attr_ints(box, "dimension", {2});
  attr_strings(box, "boundary", {"periodic", "none"});
  attr_string(box, "walls", "y = 0 and y = Ly are lined with fixed bubbles (see fixed)");
  {
    hsize_t two = 2;
    hid_t sp = H5Screate_simple(1, &two, nullptr);
    hid_t ds = checked(H5Dcreate2(box, "edges", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), "edges");
    const double e[2] = {Lx, Ly};
    check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, e), "edges");
    H5Dclose(ds);
    H5Sclose(sp);
  }
  H5Gclose(box);
  m.n = p.size();
  const hsize_t N = m.n;
  {
    std::vector<double> r(N);
    std::vector<signed char> f(N);
    for (std::size_t k = 0; k < N; ++k) { r[p.id[k]] = p.radius[k]; f[p.id[k]] = p.is_fixed(k) ? 1 : 0; }
    hid_t sp = H5Screate_simple(1, &N, nullptr);
    hid_t ds = checked(H5Dcreate2(m.bubbles, "radius", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), "radius");
    check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.data()), "radius");
    H5Dclose(ds);
    ds = checked(H5Dcreate2(m.bubbles, "fixed", H5T_NATIVE_SCHAR, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), "fixed");
    check(H5Dwrite(ds, H5T_NATIVE_SCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, f.data()), "fixed");
    H5Dclose(ds);
    H5Sclose(sp);
  }
  const hsize_t row[3] = {1, N, 2};
  m.position.create(m.bubbles, "position", 3, row, 1);
  m.velocity.create(m.bubbles, "velocity", 3, row, 1);
  m.force.create(m.bubbles, "force", 3, row, 1);
  m.observables = group(m.file, "observables");
  m.parameters = group(m.file, "parameters");
  dataset_string(m.parameters, "scene", scene_json);
  m.run_info = group(m.file, "run_info");
}

H5mdWriter::~H5mdWriter() {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  if (m.file < 0) return;
  try { m.flush_observables(); } catch (...) {}
  m.position.close(); m.velocity.close(); m.force.close();
  for (auto& e : m.obs) e.close();
  for (hid_t g : {m.bubbles, m.particles, m.observables, m.parameters, m.run_info}) if (g >= 0) H5Gclose(g);
  H5Fclose(m.file);
}

void H5mdWriter::write_frame(long step, double time, const Particles& p) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.buf.assign(2 * m.n, 0.0);
  const long long st = step;
  auto put = [&](Element& e, const std::vector<double>& a, const std::vector<double>& b) {
    for (std::size_t k = 0; k < m.n; ++k) { m.buf[2 * p.id[k]] = a[k]; m.buf[2 * p.id[k] + 1] = b[k]; }
    e.step.append(&st, 1);
    e.time.append(&time, 1);
    e.value.append(m.buf.data(), 1);
  };
  put(m.position, p.x, p.y);
  put(m.velocity, p.vx, p.vy);
  put(m.force, p.fx, p.fy);
}

void H5mdWriter::declare_observables(const std::vector<std::string>& names, std::size_t expected_rows) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.obs_names = names;
  m.obs.resize(names.size());
  m.obs_values.assign(names.size(), {});
  const hsize_t one[1] = {1};
  // Chunks of at most 4096 rows, no larger than the run needs: a chunk is
  // allocated whole, so a short run with 4096-row chunks wrote ~1 MB of
  // padding (and a sweep of 10^5 short jobs ~100 GB).
  const hsize_t rows = hsize_t(std::clamp<std::size_t>(expected_rows, 1, 4096));
  for (std::size_t k = 0; k < names.size(); ++k) m.obs[k].create(m.observables, names[k].c_str(), 1, one, rows);
  attr_strings(m.observables, "foamjam_order", names);  // the row order, for a reopened file
}

void H5mdWriter::append_observables(long step, double time, const std::vector<double>& values) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.obs_step.push_back(step);
  m.obs_time.push_back(time);
  for (std::size_t k = 0; k < m.obs.size(); ++k) m.obs_values[k].push_back(values[k]);
  if (m.obs_step.size() >= 4096) m.flush_observables();
}

void H5mdWriter::set_parameter(const std::string& name, double value) {
  FOAMJAM_H5_LOCK;
  attr_double(impl_->parameters, name.c_str(), value);
}
void H5mdWriter::set_parameter(const std::string& name, const std::string& value) {
  FOAMJAM_H5_LOCK;
  attr_string(impl_->parameters, name.c_str(), value);
}
void H5mdWriter::set_run_info(const std::string& name, double value) {
  FOAMJAM_H5_LOCK;
  attr_double(impl_->run_info, name.c_str(), value);
}
void H5mdWriter::set_group_attr(const std::string& name, const std::string& attr, double value) {
  FOAMJAM_H5_LOCK;
  hid_t g = H5Lexists(impl_->file, name.c_str(), H5P_DEFAULT) > 0 ? checked(H5Gopen2(impl_->file, name.c_str(), H5P_DEFAULT), name.c_str())
                                                                  : group(impl_->file, name.c_str());
  attr_double(g, attr.c_str(), value);
  H5Gclose(g);
}

namespace {
hid_t analysis_group(hid_t file, const std::string& analysis) {
  if (H5Lexists(file, "analysis", H5P_DEFAULT) <= 0) H5Gclose(group(file, "analysis"));
  const std::string path = "analysis/" + analysis;
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) return group(file, path.c_str());
  return checked(H5Gopen2(file, path.c_str(), H5P_DEFAULT), path.c_str());
}
}  // namespace

void H5mdWriter::write_analysis(const std::string& analysis, const std::string& dataset,
                                const std::vector<double>& data, const std::vector<std::size_t>& dims,
                                const std::string& units) {
  FOAMJAM_H5_LOCK;
  hid_t g = analysis_group(impl_->file, analysis);
  std::vector<hsize_t> d(dims.begin(), dims.end());
  hid_t sp = H5Screate_simple(int(d.size()), d.data(), nullptr);
  hid_t ds = checked(H5Dcreate2(g, dataset.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT),
                     dataset.c_str());
  if (!data.empty()) check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), dataset.c_str());
  attr_string(ds, "units", units);
  H5Dclose(ds);
  H5Sclose(sp);
  H5Gclose(g);
}

void H5mdWriter::set_analysis_attr(const std::string& analysis, const std::string& name, const std::string& value) {
  FOAMJAM_H5_LOCK;
  hid_t g = analysis_group(impl_->file, analysis);
  attr_string(g, name.c_str(), value);
  if (name == "parameters") {
    // The parameters also go on every dataset of the analysis, beside its units.
    H5G_info_t info;
    H5Gget_info(g, &info);
    for (hsize_t k = 0; k < info.nlinks; ++k) {
      char ds[256] = {0};
      H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, ds, sizeof ds, H5P_DEFAULT);
      hid_t d = H5Dopen2(g, ds, H5P_DEFAULT);
      if (d < 0) continue;
      attr_string(d, "parameters", value);
      H5Dclose(d);
    }
  }
  H5Gclose(g);
}

void H5mdWriter::set_analysis_attr(const std::string& analysis, const std::string& name, double value) {
  FOAMJAM_H5_LOCK;
  hid_t g = analysis_group(impl_->file, analysis);
  attr_double(g, name.c_str(), value);
  H5Gclose(g);
}

void H5mdWriter::flush() {
  FOAMJAM_H5_LOCK;
  impl_->flush_observables();
  check(H5Fflush(impl_->file, H5F_SCOPE_GLOBAL), "flush");
}

void H5mdWriter::finish(const std::string& status, const std::string& error) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.flush_observables();
  attr_string(m.file, "foamjam_status", status);
  if (!error.empty()) attr_string(m.file, "foamjam_error", error);
  check(H5Fflush(m.file, H5F_SCOPE_GLOBAL), "flush");
}

H5mdWriter::H5mdWriter(const std::string& path, Reopen) : impl_(std::make_unique<Impl>()) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.path = path;
  m.file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (m.file < 0) throw InputError("checkpoint", "\"" + path + "\"", "cannot be reopened for writing (not an HDF5 file, or open elsewhere)");
  m.particles = checked(H5Gopen2(m.file, "particles", H5P_DEFAULT), "particles");
  m.bubbles = checked(H5Gopen2(m.particles, "bubbles", H5P_DEFAULT), "particles/bubbles");
  m.observables = checked(H5Gopen2(m.file, "observables", H5P_DEFAULT), "observables");
  m.parameters = checked(H5Gopen2(m.file, "parameters", H5P_DEFAULT), "parameters");
  m.run_info = checked(H5Gopen2(m.file, "run_info", H5P_DEFAULT), "run_info");
  m.position.open(m.bubbles, "position");
  m.velocity.open(m.bubbles, "velocity");
  m.force.open(m.bubbles, "force");
  m.n = m.position.value.row[1];
  // Observables in the declared row order.
  if (H5Aexists(m.observables, "foamjam_order") > 0) {
    hid_t a = H5Aopen(m.observables, "foamjam_order", H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    const std::size_t len = H5Tget_size(t);
    hid_t sp = H5Aget_space(a);
    hsize_t cnt = 0;
    H5Sget_simple_extent_dims(sp, &cnt, nullptr);
    std::vector<char> buf(len * cnt + 1, 0);
    check(H5Aread(a, t, buf.data()), "observable order");
    for (hsize_t k = 0; k < cnt; ++k) m.obs_names.emplace_back(std::string(buf.data() + k * len, strnlen(buf.data() + k * len, len)));
    H5Sclose(sp); H5Tclose(t); H5Aclose(a);
  }
  m.obs.resize(m.obs_names.size());
  m.obs_values.assign(m.obs_names.size(), {});
  for (std::size_t k = 0; k < m.obs_names.size(); ++k) m.obs[k].open(m.observables, m.obs_names[k].c_str());
}

void H5mdWriter::snapshot(const std::string& dst, const std::function<void(StateIO&)>& save) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  m.flush_observables();
  check(H5Fflush(m.file, H5F_SCOPE_GLOBAL), "flush");
  // After the flush the file on disk is complete and nothing writes to it
  // until this returns: a byte copy is a consistent file.
  const std::string tmp = dst + ".tmp";
  std::error_code ec;
  std::filesystem::copy_file(m.path, tmp, std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) throw RunError("checkpoint: cannot copy " + m.path + " to " + tmp + ": " + ec.message());
  hid_t f = H5Fopen(tmp.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) throw RunError("checkpoint: cannot reopen " + tmp);
  hid_t g = group(f, "checkpoint");
  {
    H5State st(g, false);
    save(st);
  }
  H5Gclose(g);
  if (H5Fclose(f) < 0) throw RunError("checkpoint: cannot close " + tmp + os_cause());
  std::filesystem::rename(tmp, dst, ec);  // atomic: a reader sees the old or the new checkpoint
  if (ec) throw RunError("checkpoint: cannot rename " + tmp + " to " + dst + ": " + ec.message());
}

void H5mdWriter::load_checkpoint(const std::function<void(StateIO&)>& load) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  hid_t g = H5Gopen2(m.file, "checkpoint", H5P_DEFAULT);
  if (g < 0) throw InputError("checkpoint", "\"" + m.path + "\"", "holds no /checkpoint group");
  {
    H5State st(g, true);
    load(st);
  }
  H5Gclose(g);
  check(H5Ldelete(m.file, "checkpoint", H5P_DEFAULT), "remove /checkpoint");
}

const std::string& H5mdWriter::path() const { return impl_->path; }

// ---- reader ----
namespace {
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
bool exists_in(hid_t f, const std::string& object) {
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

std::vector<double> doubles_in(hid_t f, const std::string& dataset, const std::string& path) {
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) throw InputError("dataset", dataset, "not found in " + path);
  hid_t sp = H5Dget_space(ds);
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  std::vector<double> out(std::size_t(std::max<hssize_t>(0, n)));
  if (n > 0) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Sclose(sp);
  H5Dclose(ds);
  return out;
}

// An attribute as text ("" when the object or the attribute is missing);
// numbers with 10 significant digits.
std::string attr_in(hid_t f, const std::string& object, const std::string& name) {
  if (object != "/" && !exists_in(f, object)) return "";
  hid_t o = H5Oopen(f, object.c_str(), H5P_DEFAULT);
  if (o < 0) return "";
  if (H5Aexists(o, name.c_str()) <= 0) { H5Oclose(o); return ""; }
  hid_t a = H5Aopen(o, name.c_str(), H5P_DEFAULT);
  hid_t t = H5Aget_type(a);
  std::string s;
  if (H5Tget_class(t) == H5T_FLOAT) {
    double v = 0;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    s = buf;
  } else {
    s.assign(H5Tget_size(t), '\0');
    H5Aread(a, t, s.data());
    s.resize(std::strlen(s.c_str()));
  }
  H5Tclose(t);
  H5Aclose(a);
  H5Oclose(o);
  return s;
}
}  // namespace

std::vector<double> h5_read_doubles(const std::string& path, const std::string& dataset) {
  FOAMJAM_H5_LOCK;
  File f(path);
  return doubles_in(f.id, dataset, path);
}

std::string h5_read_string(const std::string& path, const std::string& dataset) {
  FOAMJAM_H5_LOCK;
  File f(path);
  hid_t ds = H5Dopen2(f.id, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) throw InputError("dataset", dataset, "not found in " + path);
  hid_t t = H5Dget_type(ds);
  std::string s(H5Tget_size(t), '\0');
  H5Dread(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data());
  H5Tclose(t);
  H5Dclose(ds);
  s.resize(std::strlen(s.c_str()));
  return s;
}

std::string h5_read_root_attr(const std::string& path, const std::string& name) {
  FOAMJAM_H5_LOCK;
  return h5_read_attr(path, "/", name);
}

std::string h5_status(const std::string& path) {
  if (!std::filesystem::exists(path)) return "";
  try {
    return h5_read_root_attr(path, "foamjam_status");
  } catch (const std::exception&) {
    return "";
  }
}

bool h5_exists(const std::string& path, const std::string& object) {
  FOAMJAM_H5_LOCK;
  File f(path);
  return exists_in(f.id, object);
}

std::vector<std::string> h5_list(const std::string& path, const std::string& group_path) {
  FOAMJAM_H5_LOCK;
  std::vector<std::string> out;
  if (!h5_exists(path, group_path)) return out;
  File f(path);
  hid_t g = H5Gopen2(f.id, group_path.c_str(), H5P_DEFAULT);
  if (g < 0) return out;
  H5G_info_t info;
  H5Gget_info(g, &info);
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char name[256] = {0};
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
    out.emplace_back(name);
  }
  H5Gclose(g);
  return out;
}

std::string h5_read_attr(const std::string& path, const std::string& object, const std::string& name) {
  FOAMJAM_H5_LOCK;
  File f(path);
  return attr_in(f.id, object, name);
}


void h5_write_failed(const std::string& path, const std::string& scene_json, const std::string& error) {
  FOAMJAM_H5_LOCK;
  hid_t f = create_file(path, H5F_ACC_TRUNC);
  if (f < 0) throw RunError("cannot create " + path);
  attr_string(f, "foamjam_status", "failed");
  attr_string(f, "foamjam_error", error);
  hid_t g = group(f, "parameters");
  dataset_string(g, "scene", scene_json);
  H5Gclose(g);
  H5Fclose(f);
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
  d.centreline_vx = middle_of(f, "/analysis/centreline/mean", path);
  d.fluctuation = middle_of(f, "/analysis/centreline/fluctuation", path);
  d.jammed = attr_in(f, "/analysis/jam", "jammed");
  d.F_u = attr_in(f, "/analysis/unjamming", "F_u");
  if (d.F_u.empty()) d.F_u = attr_in(f, "/analysis/ramp", "F_ramp");
  d.runtime_s = attr_in(f, "/run_info", "wall_seconds");
  d.F_d_realised = attr_in(f, "/drive", "F_d_realised");
  d.F_d_wall = attr_in(f, "/drive", "F_d_wall");
  d.depleted = attr_in(f, "/drive", "depleted");
  d.pressure = attr_in(f, "/analysis/stress", "pressure");
  d.mu_wall = attr_in(f, "/analysis/stress", "mu_wall");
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
