// The H5MD writer of one realisation (layout: include/foamjam/io/h5md.hpp).
// Object modification times are not stored, so two runs of the same scene
// produce the same data and metadata.
#include <limits>

#include "io/h5md_impl.hpp"

namespace foamjam {

H5mdWriter::H5mdWriter(const std::string& path, bool overwrite, const BoxLabel& bl, const Particles& p,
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
  Handle h5md(group(m.file, "h5md"), H5Gclose);
  attr_ints(h5md, "version", {1, 1});
  Handle author(group(h5md, "author"), H5Gclose);
  attr_string(author, "name", "foamjam user");
  Handle creator(group(h5md, "creator"), H5Gclose);
  attr_string(creator, "name", "foamjam");
  attr_string(creator, "version", FOAMJAM_VERSION);

  m.particles = group(m.file, "particles");
  m.bubbles = group(m.particles, "bubbles");
  Handle box(group(m.bubbles, "box"), H5Gclose);
  attr_ints(box, "dimension", {2});
  attr_strings(box, "boundary", {bl.periodic_x ? "periodic" : "none", bl.periodic_y ? "periodic" : "none"});
  attr_string(box, "walls", bl.walls);
  if (bl.wall_speed != 0) attr_double(box, "wall_speed", bl.wall_speed);
  if (bl.lees_edwards_rate != 0) attr_double(box, "lees_edwards_shear_rate", bl.lees_edwards_rate);
  {
    hsize_t two = 2;
    Handle sp(H5Screate_simple(1, &two, nullptr), H5Sclose);
    Handle ds(checked(H5Dcreate2(box, "edges", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), "edges"), H5Dclose);
    const double e[2] = {bl.Lx, bl.Ly};
    check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, e), "edges");
    attr_string(ds, "unit", "<R>");
  }
  m.n = p.size();
  const hsize_t N = m.n;
  {
    std::vector<double> r(N);
    std::vector<signed char> f(N);
    for (std::size_t k = 0; k < N; ++k) { r[p.id[k]] = p.radius[k]; f[p.id[k]] = p.is_fixed(k) ? 1 : 0; }
    Handle sp(H5Screate_simple(1, &N, nullptr), H5Sclose);
    hid_t ds = checked(H5Dcreate2(m.bubbles, "radius", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), "radius");
    check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.data()), "radius");
    attr_string(ds, "unit", "<R>");
    H5Dclose(ds);
    ds = checked(H5Dcreate2(m.bubbles, "fixed", H5T_NATIVE_SCHAR, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT), "fixed");
    check(H5Dwrite(ds, H5T_NATIVE_SCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, f.data()), "fixed");
    attr_string(ds, "unit", "1 (1: a fixed bubble, 0: mobile)");
    H5Dclose(ds);
  }
  const hsize_t row[3] = {1, N, 2};
  m.position.create(m.bubbles, "position", 3, row, 1, "<R>");
  m.velocity.create(m.bubbles, "velocity", 3, row, 1, "<R>/tau");
  m.force.create(m.bubbles, "force", 3, row, 1, "F0");
  // H5MD's image: the periods crossed, so that position + image * edges is
  // the unwrapped position (rows as position's).
  m.image.create(m.bubbles, "image", 3, row, 1, "1 (periods of the box edges crossed)", H5T_NATIVE_INT32);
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
  m.position.close(); m.velocity.close(); m.force.close(); m.image.close();
  m.contacts.close(); m.stress.close(); m.pressure.close(); m.le_offset.close();
  for (auto& e : m.obs) e.close();
  for (hid_t g : {m.bubbles, m.particles, m.observables, m.parameters, m.run_info}) if (g >= 0) H5Gclose(g);
  H5Fclose(m.file);
}

void H5mdWriter::write_frame(long step, double time, const Particles& p) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  // A bubble a hopper's sink has removed (fewer bubbles than the file's
  // rows) is written NaN, its image 0.
  const std::size_t n = p.size();
  const long long st = step;
  auto put = [&](Element& e, const std::vector<double>& a, const std::vector<double>& b) {
    m.buf.assign(2 * m.n, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t k = 0; k < n; ++k) { m.buf[2 * p.id[k]] = a[k]; m.buf[2 * p.id[k] + 1] = b[k]; }
    e.step.append(&st, 1);
    e.time.append(&time, 1);
    e.value.append(m.buf.data(), 1);
  };
  put(m.position, p.x, p.y);
  put(m.velocity, p.vx, p.vy);
  put(m.force, p.fx, p.fy);
  m.ibuf.assign(2 * m.n, 0);
  for (std::size_t k = 0; k < n; ++k) { m.ibuf[2 * p.id[k]] = p.image_x[k]; m.ibuf[2 * p.id[k] + 1] = p.image_y[k]; }
  m.image.step.append(&st, 1);
  m.image.time.append(&time, 1);
  m.image.value.append(m.ibuf.data(), 1);
}

void H5mdWriter::declare_frame_fields(bool contacts, bool stress) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  const hsize_t N = m.n;
  const hsize_t one[2] = {1, N}, three[3] = {1, N, 3};
  if (contacts) m.contacts.create(m.bubbles, "contacts", 2, one, 1, "1 (pairs with delta > 1e-9 (R_i + R_j))", H5T_NATIVE_INT32);
  if (stress) {
    m.stress.create(m.bubbles, "stress", 3, three, 1, "F0/<R> (xx, xy, yy over pi R^2; compressive positive)");
    m.pressure.create(m.bubbles, "pressure", 2, one, 1, "F0/<R> ((xx + yy)/2)");
  }
}

void H5mdWriter::declare_frame_offset() {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  const hsize_t one[1] = {1};
  m.le_offset.create(m.bubbles, "lees_edwards_offset", 1, one, 1, "<R> (the copy of the box above is shifted by it along x)");
}

void H5mdWriter::write_frame_offset(long step, double time, double offset) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  if (m.le_offset.g < 0) return;
  const long long st = step;
  m.le_offset.step.append(&st, 1);
  m.le_offset.time.append(&time, 1);
  m.le_offset.value.append(&offset, 1);
}

void H5mdWriter::write_frame_fields(long step, double time, const Particles& p, const FrameFields& f) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  const long long st = step;
  auto stamp = [&](Element& e) { e.step.append(&st, 1); e.time.append(&time, 1); };
  const std::size_t n = p.size();  // < m.n once a sink removed bubbles: theirs written -1 (contacts) or NaN
  if (m.contacts.g >= 0 && f.contacts.size() == n) {
    std::vector<std::int32_t> c(m.n, -1);
    for (std::size_t k = 0; k < n; ++k) c[p.id[k]] = f.contacts[k];
    stamp(m.contacts);
    m.contacts.value.append(c.data(), 1);
  }
  if (m.stress.g >= 0 && f.pressure.size() == n) {
    std::vector<double> sg(3 * m.n, std::numeric_limits<double>::quiet_NaN()), pr(m.n, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t k = 0; k < n; ++k) {
      for (int c = 0; c < 3; ++c) sg[3 * p.id[k] + c] = f.stress[3 * k + c];
      pr[p.id[k]] = f.pressure[k];
    }
    stamp(m.stress);
    m.stress.value.append(sg.data(), 1);
    stamp(m.pressure);
    m.pressure.value.append(pr.data(), 1);
  }
}

void H5mdWriter::declare_observables(const std::vector<std::string>& names, const std::vector<std::string>& units,
                                     std::size_t expected_rows) {
  if (units.size() != names.size()) throw RunError("declare_observables: " + std::to_string(names.size()) + " names, " +
                                                   std::to_string(units.size()) + " units");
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
  for (std::size_t k = 0; k < names.size(); ++k) m.obs[k].create(m.observables, names[k].c_str(), 1, one, rows, units[k]);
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
namespace {
hid_t open_or_create(hid_t file, const std::string& name) {
  return H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0 ? checked(H5Gopen2(file, name.c_str(), H5P_DEFAULT), name.c_str())
                                                       : group(file, name.c_str());
}
}  // namespace

void H5mdWriter::set_group_attr(const std::string& name, const std::string& attr, double value) {
  FOAMJAM_H5_LOCK;
  Handle g(open_or_create(impl_->file, name), H5Gclose);
  attr_double(g, attr.c_str(), value);
}
void H5mdWriter::set_group_attr(const std::string& name, const std::string& attr, const std::string& value) {
  FOAMJAM_H5_LOCK;
  Handle g(open_or_create(impl_->file, name), H5Gclose);
  attr_string(g, attr.c_str(), value);
}

namespace {
hid_t analysis_group(hid_t file, const std::string& analysis) {
  H5Gclose(open_or_create(file, "analysis"));
  return open_or_create(file, "analysis/" + analysis);
}
}  // namespace

void H5mdWriter::write_analysis(const std::string& analysis, const std::string& dataset,
                                const std::vector<double>& data, const std::vector<std::size_t>& dims,
                                const std::string& units) {
  FOAMJAM_H5_LOCK;
  Handle g(analysis_group(impl_->file, analysis), H5Gclose);
  std::vector<hsize_t> d(dims.begin(), dims.end());
  Handle sp(H5Screate_simple(int(d.size()), d.data(), nullptr), H5Sclose);
  hid_t ds = checked(H5Dcreate2(g, dataset.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, untimed_dcpl(), H5P_DEFAULT),
                     dataset.c_str());
  if (!data.empty()) check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), dataset.c_str());
  attr_string(ds, "unit", units);  // H5MD's name, as on the particles and observables
  H5Dclose(ds);
}

void H5mdWriter::set_analysis_attr(const std::string& analysis, const std::string& name, const std::string& value) {
  FOAMJAM_H5_LOCK;
  Handle g(analysis_group(impl_->file, analysis), H5Gclose);
  attr_string(g, name.c_str(), value);
  if (name == "parameters") {
    // The parameters also go on every dataset of the analysis, beside its units.
    H5G_info_t info;
    H5Gget_info(g, &info);
    for (hsize_t k = 0; k < info.nlinks; ++k) {
      char ds[256] = {0};
      H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, ds, sizeof ds, H5P_DEFAULT);
      Handle d(H5Dopen2(g, ds, H5P_DEFAULT), H5Dclose);
      if (d < 0) continue;
      attr_string(d, "parameters", value);
    }
  }
}

void H5mdWriter::set_analysis_attr(const std::string& analysis, const std::string& name, double value) {
  FOAMJAM_H5_LOCK;
  Handle g(analysis_group(impl_->file, analysis), H5Gclose);
  attr_double(g, name.c_str(), value);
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

}  // namespace foamjam
