#pragma once
// Quasi-static protocols on a static packing in a periodic box (the job
// kind "compress": `foamjam compress`, sweep kind "compress"; docs/jamming.md).
// phi changes in steps by scaling the box and every position affinely; the
// radii stay, so lengths stay in units of the scene's <R> and every law
// keeps its parameters (the attraction's band eps included). At each step
// FIRE minimises the conservative terms (the scene's prepare.tolerance and
// prepare.max_iterations) and the state is recorded: pressure and stress
// (the virial of the pair forces), energy, Z of all bubbles and of the
// non-rattlers, rattlers. Protocols:
//  compress / decompress: from the prepared packing's phi to phi_end in
//    `points` steps, each from the last, linear in phi or (spacing "log")
//    geometric in phi - phi_ref;
//  bisect: the packing's own jamming point (O'Hern, Silbert, Liu and
//    Nagel, PRE 68, 011306, 2003), where its pressure crosses p_threshold.
//    One packing moves: compressed by h while its pressure is at most the
//    threshold, decompressed by h while above, h (from phi_step) halved at
//    every change of direction, until a move of h <= phi_tol crosses the
//    threshold. The last two states, one move of the same packing apart,
//    bracket phi_c = (lo + hi) / 2, and the jammed one (kept) is barely
//    jammed. With above_points, that packing is then compressed to
//    phi_c + d, d geometric from above_min to above_max, each step from
//    the last: the scaling laws p(phi - phi_c), Z(phi - phi_c) of one packing.
// With shear_strain, each step (bisect: each step above phi_c) also gets
// its shear modulus G: in pure shear (the box stretched along x and shrunk
// along y, area kept) or in simple shear (Lees-Edwards images) by
// +-shear_strain, relaxed, G from the stress difference.
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "foamjam/core/fields.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {

enum class Protocol : unsigned { compress, decompress, bisect };
inline constexpr const char* kProtocols[] = {"compress", "decompress", "bisect"};
inline constexpr const char* kSpacings[] = {"linear", "log"};
inline constexpr const char* kShears[] = {"pure", "simple"};

// The protocol's options, declared once: `foamjam compress` makes its
// flags from them (--phi-end for phi_end), a sweep's "compress" object is
// read through them, and the job checks them.
struct CompressOptions {
  Choice protocol{kProtocols, unsigned(Protocol::bisect)};
  double phi_end = 0.9;        // compress / decompress: the last step's phi
  long points = 20;            // compress / decompress: steps after the start
  Choice spacing{kSpacings};   // compress / decompress: linear in phi, or log in phi - phi_ref
  double phi_ref = 0;          // spacing log: the reference (below both ends)
  double p_threshold = 1e-7;   // bisect: jammed when p > this [F0/<R>]
  double phi_tol = 1e-6;       // bisect: final bracket width
  double phi_step = 0.01;      // bisect: the first move
  double phi_max = 0.99;       // bisect: no packing above this phi
  long above_points = 0;       // bisect: steps above phi_c afterwards (0: none)
  double above_min = 1e-5, above_max = 0.1;  // bisect: phi - phi_c of the first and last of them
  double shear_strain = 0;     // > 0: the shear modulus G of each step (and above phi_c) at this strain
  Choice shear{kShears};       // how G's strain is imposed: pure shear (the box stretched) or simple shear (Lees-Edwards images)
  bool simple_shear() const { return shear.index == 1; }
  Protocol kind() const { return Protocol(protocol.index); }
  bool stepped() const { return kind() != Protocol::bisect; }
  bool bisects() const { return kind() == Protocol::bisect; }
  FOAMJAM_FIELDS(CompressOptions,
      {"protocol", &S::protocol, "", {}, {}, "\"bisect\" (the packing's own phi_c, O'Hern), \"compress\" or \"decompress\" (steps to phi_end)"},
      {"phi_end", &S::phi_end, "", Range::of(0, 1, "()"), {}, "compress / decompress: phi of the last step", "", [](const S& o) { return o.stepped(); }},
      {"points", &S::points, "", Range::of(1, 1e6, "[]"), {}, "compress / decompress: steps after the start", "", [](const S& o) { return o.stepped(); }},
      {"spacing", &S::spacing, "", {}, {}, "compress / decompress: \"linear\" in phi or \"log\" in phi - phi_ref", "", [](const S& o) { return o.stepped(); }},
      {"phi_ref", &S::phi_ref, "", Range::of(0, 1, "()"), {}, "spacing log: the reference phi, below both ends (a packing's phi_c)", "", [](const S& o) { return o.stepped() && o.spacing.index == 1; }},
      {"p_threshold", &S::p_threshold, "F0/<R>", Range::of(0, 1, "()"), {}, "bisect: a packing is jammed when its pressure exceeds this", "", [](const S& o) { return o.bisects(); }},
      {"phi_tol", &S::phi_tol, "", Range::of(0, 0.1, "()"), {}, "bisect: moves are halved until one of at most phi_tol crosses the threshold: the bracket [lo, hi] of phi_c", "", [](const S& o) { return o.bisects(); }},
      {"phi_step", &S::phi_step, "", Range::of(0, 0.2, "()"), {}, "bisect: the first move (compressing while unjammed, decompressing while jammed), halved at each change of direction", "", [](const S& o) { return o.bisects(); }},
      {"phi_max", &S::phi_max, "", Range::of(0, 1, "()"), {}, "bisect: the search stops, unjammed, above this phi", "", [](const S& o) { return o.bisects(); }},
      {"above_points", &S::above_points, "", Range::of(0, 1e6, "[]"), {}, "bisect: steps above phi_c after the bisection, each from the last (0: none)", "", [](const S& o) { return o.bisects(); }},
      {"above_min", &S::above_min, "", Range::of(0, 1, "()"), {}, "bisect: phi - phi_c of the first step above", "", [](const S& o) { return o.bisects(); }},
      {"above_max", &S::above_max, "", Range::of(0, 1, "()"), {}, "bisect: phi - phi_c of the last step above", "", [](const S& o) { return o.bisects(); }},
      {"shear_strain", &S::shear_strain, "", Range::of(0, 0.1, "[)"), {}, "> 0: at each step (bisect: each step above phi_c) the shear modulus G from the stress at strains +- shear_strain, each relaxed by FIRE (0: not measured)"},
      {"shear", &S::shear, "", {}, {}, "shear_strain > 0: \"pure\" (the box stretched along x, shrunk along y, area kept) or \"simple\" (x += gamma (y - Ly/2), the images across y shifted by gamma Ly: Lees-Edwards)", "", [](const S& o) { return o.shear_strain > 0; }})
};

// Where a recorded state comes from.
enum class CompressStage : int { start = 0, step = 1, bracket = 2, bisect = 3, above = 4 };

// One minimised state.
struct CompressStep {
  CompressStage stage = CompressStage::start;
  double phi = 0;
  double pressure = 0;           // (sigma_xx + sigma_yy) / 2 [F0/<R>]
  double sigma_xx = 0, sigma_xy = 0, sigma_yy = 0;  // virial, compressive positive [F0/<R>]
  double energy = 0;             // conservative energy per mobile bubble [F0 <R>]
  double Z = 0, Z_nonrattler = 0;
  long contacts = 0, rattlers = 0, non_rattlers = 0, nonrattler_contacts = 0;
  double G = std::numeric_limits<double>::quiet_NaN();              // pure-shear modulus [F0/<R>] (CompressOptions::shear_strain; NaN: not measured)
  long iterations = 0;           // FIRE iterations (with G: its two relaxations too)
  bool converged = false;
  double max_force = 0;          // [F0], at the end of the minimisation
};

struct CompressResult {
  std::vector<CompressStep> steps;  // in the order they ran
  // bisect:
  bool bracketed = false;     // a jammed and an unjammed packing were found
  double phi_lo = 0, phi_hi = 0, phi_c = 0;
  CompressStep jammed;        // the packing at phi_hi
  long excess_contacts = 0;   // its non-rattler contacts less the isostatic 2 (N' - 1) + 1
  std::string stopped;        // why the bracketing stopped without a bracket
  long unconverged = 0;       // minimisations that hit prepare.max_iterations
};

// Checks the options against the scene (domain kind, no drive, the ends
// of the protocol, the box's minimum image at the largest phi); throws
// InputError naming the field.
void check_compress(const Scene& s, const CompressOptions& o);

class System;
// Runs the protocol on a relaxed packing (sys, left at the packing the
// output keeps), recording into r as it goes (an interrupted or failed
// protocol leaves r with the states it finished).
void run_protocol(System& sys, const Scene& s, const CompressOptions& o, CompressResult& r);

// Runs the protocol on the scene's prepared packing into an H5MD file:
// frame 0 the prepared packing, /analysis/compression the recorded states
// and the verdict, and the last packing (bisect: the jammed one at phi_hi)
// as /analysis/compression/packing_position with its box packing_edges.
CompressResult run_compress(const Scene& s, const CompressOptions& o, const std::string& output, bool overwrite);

}  // namespace foamjam
