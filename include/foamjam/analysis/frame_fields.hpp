#pragma once
// Per-bubble fields a frame holds when the scene asks (output.frame_contacts,
// output.frame_stress), so that a viewer can colour the bubbles by them.
// Computed from the state at the frame's step; nothing when not asked.
#include <cstdint>
#include <vector>

namespace foamjam {

class System;

struct FrameFields {
  // Indexed like the particles (memory order); the writer stores them by id.
  std::vector<std::int32_t> contacts;  // pairs with delta > kContactOverlap (R_i + R_j), fixed bubbles counted
  std::vector<double> stress;          // 3 per bubble: sigma_xx, sigma_xy, sigma_yy [F0/<R>]
  std::vector<double> pressure;        // (sigma_xx + sigma_yy) / 2 [F0/<R>]
};

// The contact threshold of the frames' contact number: analysis.contact_number's default.
inline constexpr double kContactOverlap = 1e-9;

// Bubble i's virial stress is sigma_i = (1/(pi R_i^2)) sum_j (1/2) f_ij (x) r_ij
// (f_ij the pair force on i from j by every term, r_ij = r_i - r_j,
// compressive positive as the stress analysis), half of each pair to each
// bubble, plus the walls' backstop on i with the segment from the wall line
// to its centre: so sum_i pi R_i^2 sigma_i is the box's pair and backstop
// virial. Symmetric (xy = yx) for central forces; the viscous force is not
// central, and xy is the mean of xy and yx.
FrameFields frame_fields(const System& sys, bool contacts, bool stress);

}  // namespace foamjam
