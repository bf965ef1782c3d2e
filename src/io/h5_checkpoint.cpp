// Checkpoints of a run: a consistent byte copy of the output plus the
// restart state under /checkpoint, and reopening such a copy to go on.
#include "io/h5md_impl.hpp"

namespace foamjam {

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
  m.image.open(m.bubbles, "image", H5T_NATIVE_INT32);
  if (H5Lexists(m.bubbles, "contacts", H5P_DEFAULT) > 0) m.contacts.open(m.bubbles, "contacts", H5T_NATIVE_INT32);
  if (H5Lexists(m.bubbles, "stress", H5P_DEFAULT) > 0) {
    m.stress.open(m.bubbles, "stress");
    m.pressure.open(m.bubbles, "pressure");
  }
  if (H5Lexists(m.bubbles, "lees_edwards_offset", H5P_DEFAULT) > 0) m.le_offset.open(m.bubbles, "lees_edwards_offset");
  m.n = m.position.value.row[1];
  // Observables in the declared row order.
  if (H5Aexists(m.observables, "foamjam_order") > 0) {
    Handle a(H5Aopen(m.observables, "foamjam_order", H5P_DEFAULT), H5Aclose);
    Handle t(H5Aget_type(a), H5Tclose);
    const std::size_t len = H5Tget_size(t);
    Handle sp(H5Aget_space(a), H5Sclose);
    hsize_t cnt = 0;
    H5Sget_simple_extent_dims(sp, &cnt, nullptr);
    std::vector<char> buf(len * cnt + 1, 0);
    check(H5Aread(a, t, buf.data()), "observable order");
    for (hsize_t k = 0; k < cnt; ++k) m.obs_names.emplace_back(std::string(buf.data() + k * len, strnlen(buf.data() + k * len, len)));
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
  {
    // Closed before the file, whose close reports a full disk.
    Handle g(group(f, "checkpoint"), H5Gclose);
    H5State st(g, false);
    save(st);
  }
  if (H5Fclose(f) < 0) throw RunError("checkpoint: cannot close " + tmp + os_cause());
  std::filesystem::rename(tmp, dst, ec);  // atomic: a reader sees the old or the new checkpoint
  if (ec) throw RunError("checkpoint: cannot rename " + tmp + " to " + dst + ": " + ec.message());
}

void H5mdWriter::load_checkpoint(const std::function<void(StateIO&)>& load) {
  FOAMJAM_H5_LOCK;
  auto& m = *impl_;
  Handle g(H5Gopen2(m.file, "checkpoint", H5P_DEFAULT), H5Gclose);
  if (g < 0) throw InputError("checkpoint", "\"" + m.path + "\"", "holds no /checkpoint group");
  {
    H5State st(g, true);
    load(st);
  }
  check(H5Ldelete(m.file, "checkpoint", H5P_DEFAULT), "remove /checkpoint");
}

const std::string& H5mdWriter::path() const { return impl_->path; }

}  // namespace foamjam
