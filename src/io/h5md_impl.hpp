#pragma once
// H5mdWriter's state, shared by its writer (h5md_writer.cpp) and its
// checkpoint half (h5_checkpoint.cpp).
#include "foamjam/io/h5md.hpp"
#include "io/h5_util.hpp"

namespace foamjam {

using namespace h5;

struct H5mdWriter::Impl {
  std::string path;
  hid_t file = -1, particles = -1, bubbles = -1, observables = -1, parameters = -1, run_info = -1;
  std::size_t n = 0;
  Element position, velocity, force, image;
  Element contacts, stress, pressure;  // the frames' per-bubble fields, when the scene asks (g < 0: not written)
  Element le_offset;                   // Lees-Edwards: the images' offset at each frame (g < 0: not written)
  std::vector<std::string> obs_names;
  std::vector<Element> obs;
  std::vector<long long> obs_step;
  std::vector<double> obs_time;
  std::vector<std::vector<double>> obs_values;
  std::vector<double> buf;
  std::vector<std::int32_t> ibuf;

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

}  // namespace foamjam
