#pragma once
// The benchmark channel shared by bench_engine and lammps_packing: N mobile
// bubbles at phi = 0.95, w = 0.75, aspect 3, walls, the given force terms,
// dt = 0.01, m = 0.1, prepared by FIRE to 1e-4 <R> (looser than a run's
// 1e-10: benchmarks measure stepping, not preparation).
#include <string>

namespace foamjam::bench {

inline std::string scene_text(long N, const std::string& forces) {
  return R"({"seed": 1, "geometry": {"N": )" + std::to_string(N) +
         R"(, "phi": 0.95, "aspect": 3, "w": 0.75}, "forces": )" + forces +
         R"(, "dynamics": {"dt": 0.01, "mass": 0.1}, "prepare": {"tolerance": 1e-4}})";
}
// The paper's model: every term, hard attraction alpha = 1, F_d = 0.5.
inline const char* kPaper =
    R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.5}})";

}  // namespace foamjam::bench
