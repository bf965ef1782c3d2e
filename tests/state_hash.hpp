#pragma once
// FNV-1a over positions and velocities in id order: the state hash the
// tests (helpers.hpp) and the ThreadSanitizer driver compare across thread
// counts. No doctest here, so tests/tsan/tsan_engine.cpp can use it.
#include <cstdint>
#include <vector>

#include "foamjam/model/system.hpp"

namespace fjt {

inline std::uint64_t state_hash(const foamjam::System& sys) {
  std::vector<double> v(4 * sys.p.size());
  for (std::size_t k = 0; k < sys.p.size(); ++k) {
    const std::size_t i = sys.p.id[k];
    v[4 * i] = sys.p.x[k]; v[4 * i + 1] = sys.p.y[k]; v[4 * i + 2] = sys.p.vx[k]; v[4 * i + 3] = sys.p.vy[k];
  }
  std::uint64_t h = 1469598103934665603ULL;
  const auto* c = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t k = 0; k < v.size() * sizeof(double); ++k) { h ^= c[k]; h *= 1099511628211ULL; }
  return h;
}

}  // namespace fjt
