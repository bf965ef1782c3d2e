#pragma once
// What an output file says about the box the bubbles live in: its edges,
// which of x and y are periodic, and a sentence on the walls. The domain
// owns these facts (Domain::label()); the writers (H5MD box, extended XYZ
// pbc) only copy them, so a periodic box cannot be labelled walled.
#include <string>

namespace foamjam {

struct BoxLabel {
  double Lx = 0, Ly = 0;
  bool periodic_x = true, periodic_y = false;
  // The fixed boundaries in words ("none" in a periodic box), with their
  // motion where they move.
  std::string walls;
  // Plane Couette: the walls' relative speed U (rows at -U/2 and +U/2); 0
  // for fixed walls or none.
  double wall_speed = 0;
  // Lees-Edwards boundaries: the shear rate (0: none).
  double lees_edwards_rate = 0;
};

}  // namespace foamjam
