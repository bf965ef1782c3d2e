#pragma once
// A table by bubble id of each mobile bubble's compact index 0 ..
// n_mobile - 1 in id order: analyses that keep per-bubble series index
// them so, since the memory order changes at every sorted rebuild.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "foamjam/core/particles.hpp"

namespace foamjam {

inline std::vector<std::uint32_t> mobile_slots(const Particles& p) {
  std::vector<std::uint32_t> ids(p.id.begin(), p.id.begin() + std::ptrdiff_t(p.n_mobile));
  std::sort(ids.begin(), ids.end());
  std::uint32_t mx = 0;
  for (auto v : p.id) mx = std::max(mx, v);
  std::vector<std::uint32_t> slot(std::size_t(mx) + 1, 0);
  for (std::size_t k = 0; k < ids.size(); ++k) slot[ids[k]] = std::uint32_t(k);
  return slot;
}

}  // namespace foamjam
