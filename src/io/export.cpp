#include "foamjam/io/export.hpp"

#include <cstdio>
#include <filesystem>

#include "foamjam/core/error.hpp"
#include "foamjam/io/h5md.hpp"

namespace foamjam {

ExportResult export_run(const std::string& run_file, const std::string& format, const std::string& out) {
  if (format != "extxyz") throw InputError("--format", "\"" + format + "\"", "expected extxyz");
  if (!h5_exists(run_file, "/particles/bubbles/position/value") || !h5_exists(run_file, "/particles/bubbles/radius"))
    throw InputError("file", "\"" + run_file + "\"", "is not a foamjam run with frames (no /particles/bubbles/position)");
  const std::vector<double> pos = h5_read_doubles(run_file, "/particles/bubbles/position/value");
  const std::vector<double> vel = h5_read_doubles(run_file, "/particles/bubbles/velocity/value");
  const std::vector<double> step = h5_read_doubles(run_file, "/particles/bubbles/position/step");
  const std::vector<double> time = h5_read_doubles(run_file, "/particles/bubbles/position/time");
  const std::vector<double> radius = h5_read_doubles(run_file, "/particles/bubbles/radius");
  const std::vector<double> fixed = h5_read_doubles(run_file, "/particles/bubbles/fixed");
  const std::vector<double> edges = h5_read_doubles(run_file, "/particles/bubbles/box/edges");
  const std::size_t n = radius.size(), frames = step.size();
  if (n == 0 || edges.size() != 2 || pos.size() != frames * n * 2 || vel.size() != pos.size() || fixed.size() != n)
    throw InputError("file", "\"" + run_file + "\"", "has inconsistent particle datasets (an incomplete or foreign file?)");
  const std::string tmp = out + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw InputError("-o/--output", "\"" + out + "\"", "cannot be written");
  for (std::size_t t = 0; t < frames; ++t) {
    std::fprintf(f, "%zu\n", n);
    std::fprintf(f,
                 "Lattice=\"%.17g 0 0 0 %.17g 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:fixed:I:1:id:I:1 "
                 "pbc=\"T F F\" Time=%.17g Step=%.0f\n",
                 edges[0], edges[1], time[t], step[t]);
    const double* p = pos.data() + t * n * 2;
    const double* v = vel.data() + t * n * 2;
    for (std::size_t i = 0; i < n; ++i)
      std::fprintf(f, "X %.17g %.17g 0 %.17g %.17g %.17g 0 %d %zu\n", p[2 * i], p[2 * i + 1], radius[i], v[2 * i],
                   v[2 * i + 1], fixed[i] != 0 ? 1 : 0, i);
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
