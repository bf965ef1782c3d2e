#pragma once
// Exporters of foamjam's H5MD runs for particle viewers. OVITO, ParaView
// and ASE do not read 2D H5MD (MDAnalysis and the VMD plugin take only 3D
// H5MD), so `foamjam export RUN.h5 --format extxyz` writes extended XYZ:
// one frame per stored frame, z = 0, a Lattice of (Lx, 0, 0), (0, Ly, 0),
// (0, 0, 1) with pbc="T F F", and per bubble: species X, pos, radius, velo
// (velocity; z = 0), masses (the scene's mass; 1 in the massless limit) and
// momenta (mass times velo, so ASE's get_velocities() returns the
// velocity), fixed (0/1), id. OVITO and ASE read it (the test reads it back
// with Debian's python3-ase). A sweep file's job is exported with --job.
#include <string>

namespace foamjam {

struct ExportResult { long frames = 0; long bubbles = 0; };

// Throws InputError for a file that is not a foamjam run with frames, a
// sweep file without a job (or a job it lacks: `job` is an index or a
// job_NNNNN name), or a format other than "extxyz". Writes `out` through a
// temporary name.
ExportResult export_run(const std::string& run_file, const std::string& format, const std::string& out,
                        const std::string& job = "");

}  // namespace foamjam
