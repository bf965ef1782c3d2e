#pragma once
// Bubbles as structure-of-arrays. Mobile bubbles occupy [0, n_mobile), fixed
// ones (walls, obstacles) [n_mobile, size()). Memory order is a spatial
// (cell) order that changes at neighbour-list rebuilds; `id` is the stable
// identity and every file is written in id order.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace foamjam {

struct Particles {
  std::vector<double> x, y;     // position [<R>]
  std::vector<double> vx, vy;   // velocity [<R>/tau]
  std::vector<double> fx, fy;   // total force at the current state [F0]
  std::vector<double> radius;   // [<R>]
  std::vector<std::uint32_t> id;
  // Periods crossed along x and y since the run started (H5MD's image):
  // the unwrapped position is (x + image_x Lx, y + image_y Ly). Counted
  // where a position is wrapped (Domain::wrap_counted).
  std::vector<std::int32_t> image_x, image_y;
  std::size_t n_mobile = 0;

  std::size_t size() const { return x.size(); }
  bool is_fixed(std::size_t i) const { return i >= n_mobile; }

  // The one list of per-bubble fields, with their names: resize,
  // permutation and checkpoints use it, so a new field cannot be forgotten
  // by one of them.
  template <class F>
  void for_each_named_field(F&& f) {
    f("x", x); f("y", y); f("vx", vx); f("vy", vy); f("fx", fx); f("fy", fy); f("radius", radius); f("id", id);
    f("image_x", image_x); f("image_y", image_y);
  }
  template <class F>
  void for_each_field(F&& f) {
    for_each_named_field([&](const char*, auto& v) { f(v); });
  }
  void resize(std::size_t n) {
    for_each_field([n](auto& v) { v.resize(n); });
  }
};

}  // namespace foamjam
