#include "foamjam/io/export.hpp"

#include <cstdio>
#include <filesystem>

#include "foamjam/core/error.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {

namespace {

// The frames' per-bubble fields, when the run wrote them (output.frame_contacts,
// frame_stress): one more column each, so a viewer can colour by them.
struct FrameColumns {
  std::vector<double> contacts, stress, pressure;  // [frame][bubble] (stress: 3 each)
  std::string properties() const {
    return std::string(contacts.empty() ? "" : ":contacts:I:1") + (stress.empty() ? "" : ":stress:R:3") +
           (pressure.empty() ? "" : ":pressure:R:1");
  }
  void write(std::FILE* f, std::size_t k) const {  // k = frame * n + bubble
    if (!contacts.empty()) std::fprintf(f, " %.0f", contacts[k]);
    if (!stress.empty()) std::fprintf(f, " %.17g %.17g %.17g", stress[3 * k], stress[3 * k + 1], stress[3 * k + 2]);
    if (!pressure.empty()) std::fprintf(f, " %.17g", pressure[k]);
  }
};

FrameColumns frame_columns(const std::string& run_file, const std::string& b, std::size_t frames, std::size_t n) {
  auto field = [&](const char* name, std::size_t per) {
    const std::string d = b + "/" + name + "/value";
    std::vector<double> v = h5_exists(run_file, d) ? h5_read_doubles(run_file, d) : std::vector<double>{};
    if (!v.empty() && v.size() != frames * n * per)
      throw InputError("file", "\"" + run_file + "\"", std::string("has a ") + name + " dataset that does not match its frames");
    return v;
  };
  return {field("contacts", 1), field("stress", 3), field("pressure", 1)};
}

}  // namespace

ExportResult export_run(const std::string& run_file, const std::string& format, const std::string& out,
                        const std::string& job) {
  if (format != "extxyz") throw InputError("--format", "\"" + format + "\"", "expected extxyz");
  const bool sweep = h5_read_root_attr(run_file, "foamjam_kind") == "sweep";
  std::string g;  // the run's group: the root, or a sweep job's
  if (sweep) {
    if (job.empty())
      throw InputError("--job", "nothing", "\"" + run_file + "\" is a sweep file: name a job, e.g. --job 0 or --job job_00000");
    std::string name = job;
    if (job.find_first_not_of("0123456789") == std::string::npos) {
      char b[32];
      std::snprintf(b, sizeof b, "job_%05ld", std::stol(job));
      name = b;
    }
    g = "/jobs/" + name;
    if (!h5_exists(run_file, g)) throw InputError("--job", "\"" + job + "\"", "no such job in " + run_file + " (/jobs/" + name + ")");
  } else if (!job.empty()) {
    throw InputError("--job", "\"" + job + "\"", "\"" + run_file + "\" is a single run, not a sweep file");
  }
  const std::string b = g + "/particles/bubbles";
  if (!h5_exists(run_file, b + "/position/value") || !h5_exists(run_file, b + "/radius"))
    throw InputError("file", "\"" + run_file + (g.empty() ? "" : ":" + g) + "\"",
                     "is not a foamjam run with frames (no /particles/bubbles/position)");
  const std::vector<double> pos = h5_read_doubles(run_file, b + "/position/value");
  const std::vector<double> vel = h5_read_doubles(run_file, b + "/velocity/value");
  const std::vector<double> step = h5_read_doubles(run_file, b + "/position/step");
  const std::vector<double> time = h5_read_doubles(run_file, b + "/position/time");
  const std::vector<double> radius = h5_read_doubles(run_file, b + "/radius");
  const std::vector<double> fixed = h5_read_doubles(run_file, b + "/fixed");
  const std::vector<double> edges = h5_read_doubles(run_file, b + "/box/edges");
  const std::size_t n = radius.size(), frames = step.size();
  if (n == 0 || edges.size() != 2 || pos.size() != frames * n * 2 || vel.size() != pos.size() || fixed.size() != n)
    throw InputError("file", "\"" + run_file + "\"", "has inconsistent particle datasets (an incomplete or foreign file?)");
  const FrameColumns extra = frame_columns(run_file, b, frames, n);
  const std::string props = "species:S:1:pos:R:3:radius:R:1:velo:R:3:masses:R:1:momenta:R:3:fixed:I:1:id:I:1" + extra.properties();
  // The bubbles' mass, from the resolved scene (1 in the massless limit,
  // so that momenta / mass is still the velocity).
  double mass = 1;
  if (h5_exists(run_file, g + "/parameters/scene")) {
    const Scene s = parse_stored_scene_text(h5_read_string(run_file, g + "/parameters/scene"), run_file + ":" + g + "/parameters/scene");
    if (s.dynamics.mass > 0) mass = s.dynamics.mass;
  }
  // pbc as the file's box says (the domain wrote it): "T F F" for a
  // channel, "T T F" for a periodic box.
  const std::vector<std::string> boundary = h5_read_attr_strings(run_file, b + "/box", "boundary");
  if (boundary.size() != 2)
    throw InputError("file", "\"" + run_file + "\"", "has no /particles/bubbles/box boundary of two entries (a foreign file?)");
  const std::string pbc = std::string(boundary[0] == "periodic" ? "T" : "F") + (boundary[1] == "periodic" ? " T" : " F") + " F";
  const std::string tmp = out + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw InputError("-o/--output", "\"" + out + "\"", "cannot be written");
  for (std::size_t t = 0; t < frames; ++t) {
    std::fprintf(f, "%zu\n", n);
    std::fprintf(f,
                 "Lattice=\"%.17g 0 0 0 %.17g 0 0 0 1\" "
                 "Properties=%s "
                 "pbc=\"%s\" Time=%.17g Step=%.0f\n",
                 edges[0], edges[1], props.c_str(), pbc.c_str(), time[t], step[t]);
    const double* p = pos.data() + t * n * 2;
    const double* v = vel.data() + t * n * 2;
    for (std::size_t i = 0; i < n; ++i) {
      std::fprintf(f, "X %.17g %.17g 0 %.17g %.17g %.17g 0 %.17g %.17g %.17g 0 %d %zu", p[2 * i], p[2 * i + 1],
                   radius[i], v[2 * i], v[2 * i + 1], mass, mass * v[2 * i], mass * v[2 * i + 1], fixed[i] != 0 ? 1 : 0, i);
      extra.write(f, t * n + i);
      std::fputc('\n', f);
    }
  }
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  if (!ok) {
    std::filesystem::remove(tmp);
    throw RunError("writing " + out + " failed (disk full?)");
  }
  std::filesystem::rename(tmp, out);
  return {long(frames), long(n)};
}

}  // namespace foamjam
