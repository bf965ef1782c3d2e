// A run started from another run's frame (foamjam run --from FILE[:FRAME]).
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/sim/run.hpp"

namespace foamjam {
namespace {

// The frame's bubbles in the engine's layout: mobile ones first, then the
// fixed ones, each in id order (ids are the file's indices).
Particles frame_bubbles(const std::string& path, long k, const std::vector<double>& radius) {
  const std::string b = "/particles/bubbles";
  const std::size_t n = radius.size();
  const std::vector<double> pos = h5_read_doubles(path, b + "/position/value");
  const std::vector<double> vel = h5_read_doubles(path, b + "/velocity/value");
  const std::vector<double> img = h5_read_doubles(path, b + "/image/value");
  const std::vector<double> fixed = h5_read_doubles(path, b + "/fixed");
  const std::size_t row = std::size_t(k) * n * 2;
  if (pos.size() < row + 2 * n || vel.size() < row + 2 * n || img.size() < row + 2 * n || fixed.size() != n)
    throw InputError("--from", "\"" + path + "\"", "its frame " + std::to_string(k) + " is incomplete (positions, velocities, images and fixed flags of " +
                                                       std::to_string(n) + " bubbles expected)");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(pos[row + 2 * i]))
      throw InputError("--from", path + ":" + std::to_string(k),
                       "bubble " + std::to_string(i) + " has left the simulation by then (a hopper's sink or reinsert queue: "
                       "NaN position); continue that run with --resume, or start from its frame 0");
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < n; ++i) if (fixed[i] == 0) order.push_back(i);
  Particles p;
  p.n_mobile = order.size();
  for (std::size_t i = 0; i < n; ++i) if (fixed[i] != 0) order.push_back(i);
  p.resize(n);
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t i = order[q];
    p.x[q] = pos[row + 2 * i]; p.y[q] = pos[row + 2 * i + 1];
    p.vx[q] = vel[row + 2 * i]; p.vy[q] = vel[row + 2 * i + 1];
    p.fx[q] = p.fy[q] = 0;
    p.radius[q] = radius[i];
    p.id[q] = std::uint32_t(i);
    p.image_x[q] = std::int32_t(img[row + 2 * i]); p.image_y[q] = std::int32_t(img[row + 2 * i + 1]);
  }
  return p;
}

}  // namespace

Prepared prepare_from_frame(const Scene& s, const std::string& path, long frame) {
  const std::string b = "/particles/bubbles";
  const std::string shown = "\"" + path + "\"";
  if (!std::filesystem::exists(path)) throw InputError("--from", shown, "does not exist");
  if (h5_status(path).empty()) throw InputError("--from", shown, "is not a foamjam output");
  if (h5_read_root_attr(path, "foamjam_kind") == "sweep")
    throw InputError("--from", shown, "is a sweep file: give one job's file (" + path + ".jobs/job_NNNNN.h5)");
  if (!h5_exists(path, b + "/position/step") || !h5_exists(path, b + "/radius"))
    throw InputError("--from", shown, "has no frames (/particles/bubbles/position)");
  const long frames = long(h5_read_doubles(path, b + "/position/step").size());
  const long k = frame < 0 ? frames + frame : frame;
  if (k < 0 || k >= frames)
    throw InputError("--from", path + ":" + std::to_string(frame),
                     "the file has frames 0 .. " + std::to_string(frames - 1) + " (negative counts from the last, -1 the last)");
  const std::vector<double> radius = h5_read_doubles(path, b + "/radius");
  // The frame's box replaces the scene's; a domain whose shape is laid out
  // in the scene's box (an obstacle, a constriction) must have that box.
  const std::vector<double> edges = h5_read_doubles(path, b + "/box/edges");
  const bool same_box = std::abs(edges[0] - s.Lx()) <= 1e-12 * s.Lx() && std::abs(edges[1] - s.Ly()) <= 1e-12 * s.Ly();
  const bool box_free = s.domain.kind == "channel" || s.domain.kind == "periodic_box" || s.domain.kind == "couette" ||
                        s.domain.kind == "lees_edwards";
  if (!same_box && !box_free)
    throw InputError("--from", path + ":" + std::to_string(frame),
                     "its box " + fmt_num(edges[0], 8) + " x " + fmt_num(edges[1], 8) + " is not the scene's " +
                         fmt_num(s.Lx(), 8) + " x " + fmt_num(s.Ly(), 8) + ", and domain.kind \"" + s.domain.kind.str() +
                         "\" lays its shape out in the scene's box: give the scene that box");
  Domain d(edges[0], edges[1]);
  d.wall_rows = s.walls.on;
  d = s.domain.build(d, s);
  Prepared pr{build_system_with(s, d, frame_bubbles(path, k, radius), true), make_integrator(s), {}, {}};
  System& sys = pr.sys;
  // The images' offset at the frame (a Lees-Edwards run writes it with each).
  if (sys.domain.lees_edwards && h5_exists(path, b + "/lees_edwards_offset/value")) {
    const std::vector<double> off = h5_read_doubles(path, b + "/lees_edwards_offset/value");
    if (std::size_t(k) < off.size()) sys.domain.le_offset = off[std::size_t(k)];
  }
  // The drive's N_d is the file's run's when it drove in the same mode (it
  // was counted at that run's start), else counted here.
  long n_d = -1;
  if (s.drive.on && h5_exists(path, "/parameters/scene")) {
    const Scene src = parse_stored_scene_text(h5_read_string(path, "/parameters/scene"), path + ":/parameters/scene");
    const std::string v = h5_read_attr(path, "/parameters", "driven_initial");
    if (src.drive.on && drive_mode_of(src) == drive_mode_of(s) && !v.empty()) n_d = std::lround(std::stod(v));
  }
  if (n_d > 0) {
    sys.driven_initial = n_d;
    set_drive(sys, s.drive.F_d);
  } else {
    set_drive_from_count(sys, s);
  }
  finish_preparation(pr, s);
  return pr;
}

}  // namespace foamjam
