// foamjam's side of the LAMMPS comparison (bench/lammps_compare.sh).
// Prepares the benchmark channel (phi = 0.95, w = 0.75, aspect 3, walls of
// fixed bubbles, periodic x, all of the paper's terms, alpha = 1,
// F_d = 0.5, m = 0.1, dt = 0.01) with N mobile bubbles, writes the prepared
// packing as a LAMMPS data file (atom_style sphere, 2d: type 1 mobile,
// type 2 wall; density chosen so every mass is m) plus the drive and box
// numbers the LAMMPS input needs and "ready", then times foamjam stepping
// the same packing for `steps` steps (no output) once per line read from
// stdin, that line giving the thread count, printing "seconds S" after
// each, until stdin ends. The script alternates these runs with LAMMPS's,
// so that both codes see the same spells of a noisy machine.
//
// Usage: lammps_packing N STEPS DATAFILE   (prints "key value" lines)
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench_scene.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;

int main(int argc, char** argv) {
  if (argc != 4) { std::fprintf(stderr, "usage: lammps_packing N STEPS DATAFILE\n"); return 2; }
  const long N = std::atol(argv[1]), steps = std::atol(argv[2]);
  if (N < 100 || steps < 1) { std::fprintf(stderr, "lammps_packing: N >= 100 and STEPS >= 1 expected\n"); return 2; }
  Scene s = parse_scene_text(bench::scene_text(N, bench::kPaper), "lammps_packing");
  omp_set_num_threads(2);
  Prepared pr = prepare_scene(s);
  const System& sys = pr.sys;
  std::FILE* f = std::fopen(argv[3], "w");
  if (!f) { std::fprintf(stderr, "lammps_packing: cannot write %s\n", argv[3]); return 2; }
  const double m = s.dynamics.mass;
  std::fprintf(f, "foamjam packing: N = %ld mobile, phi = 0.95 (atom_style sphere: id type diameter density x y z)\n\n", N);
  std::fprintf(f, "%zu atoms\n2 atom types\n\n", sys.p.size());
  // y: walls are bubbles inside [0, Ly]; LAMMPS's fixed boundary gets a margin.
  std::fprintf(f, "0 %.17g xlo xhi\n%.17g %.17g ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n", sys.domain.Lx,
               -2.0, sys.domain.Ly + 2.0);
  for (std::size_t k = 0; k < sys.p.size(); ++k) {
    const double r = sys.p.radius[k];
    const double density = m / (M_PI * r * r);  // LAMMPS 2d: mass = density * pi r^2
    std::fprintf(f, "%u %d %.17g %.17g %.17g %.17g 0\n", sys.p.id[k] + 1, k < sys.p.n_mobile ? 1 : 2, 2 * r, density,
                 sys.domain.wrap_x(sys.p.x[k]), sys.p.y[k]);
  }
  std::fclose(f);
  std::printf("atoms %zu\nmobile %zu\nLx %.17g\nLy %.17g\nH %.17g\nF_p %.17g\nmass %g\ndt %g\nskin %g\n", sys.p.size(),
              sys.p.n_mobile, sys.domain.Lx, sys.domain.Ly, s.drive.H, sys.ff.params().F_p, m, s.dynamics.dt, s.neighbours.skin);
  std::printf("ready\n");
  std::fflush(stdout);
  int threads = 0;
  while (std::scanf("%d", &threads) == 1) {
    if (threads < 1) { std::fprintf(stderr, "lammps_packing: a thread count >= 1 expected\n"); return 2; }
    std::printf("seconds %.6g\n", bench::time_advance(s, pr.sys, steps, threads, "lammps_packing").seconds);
    std::fflush(stdout);
  }
  return 0;
}
