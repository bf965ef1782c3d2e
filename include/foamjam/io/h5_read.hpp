#pragma once
// Reading foamjam's HDF5 files (src/io/h5_read.cpp).
#include <string>
#include <vector>

namespace foamjam {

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
// A string array attribute, every element ({} when absent).
std::vector<std::string> h5_read_attr_strings(const std::string& path, const std::string& object, const std::string& name);
// Names of the members of a group (empty if it does not exist).
std::vector<std::string> h5_list(const std::string& path, const std::string& group);

}  // namespace foamjam
