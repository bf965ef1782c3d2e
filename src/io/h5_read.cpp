// The small reader of foamjam files (tests, tools, `foamjam analyze`).
#include "foamjam/io/h5_read.hpp"

#include "io/h5_util.hpp"

namespace foamjam {

using namespace h5;

std::vector<double> h5_read_doubles(const std::string& path, const std::string& dataset) {
  FOAMJAM_H5_LOCK;
  File f(path);
  return doubles_in(f.id, dataset, path);
}

std::string h5_read_string(const std::string& path, const std::string& dataset) {
  FOAMJAM_H5_LOCK;
  File f(path);
  Handle ds(H5Dopen2(f.id, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw InputError("dataset", dataset, "not found in " + path);
  Handle t(H5Dget_type(ds), H5Tclose);
  std::string s(H5Tget_size(t), '\0');
  H5Dread(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data());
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
  Handle g(H5Gopen2(f.id, group_path.c_str(), H5P_DEFAULT), H5Gclose);
  if (g < 0) return out;
  H5G_info_t info;
  H5Gget_info(g, &info);
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char name[256] = {0};
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
    out.emplace_back(name);
  }
  return out;
}

std::string h5_read_attr(const std::string& path, const std::string& object, const std::string& name) {
  FOAMJAM_H5_LOCK;
  File f(path);
  return attr_in(f.id, object, name);
}

std::vector<std::string> h5_read_attr_strings(const std::string& path, const std::string& object, const std::string& name) {
  FOAMJAM_H5_LOCK;
  File f(path);
  return attr_strings_in(f.id, object, name);
}

}  // namespace foamjam
