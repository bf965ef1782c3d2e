#pragma once
// A scene: everything one realisation needs, as plain structs. Every default
// lives here, in one place; docs/scene.md documents each field. Units are the
// model's reduced units (<R> = F0 = b = tau = 1) unless a comment says
// otherwise. A term is on when its sub-object is present in the JSON
// (`on = true` here); its parameters then take these defaults.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"

namespace foamjam {

inline constexpr int kSceneSchema = 1;

struct GeometrySpec {
  // How the box is sized: "N_phi" (keep N and phi, box aspect Lx/Ly = aspect;
  // MODEL.md's default) or "box_phi" (keep Lx, Ly and phi, derive N; the
  // paper's literal 150 x 50 reading). Resolved values are filled in.
  std::string size_from = "N_phi";
  long N = 1000;          // mobile bubbles
  double phi = 0.95;      // gas (area) fraction pi N <R^2> / (Lx Ly)
  double aspect = 3.0;    // Lx / Ly for size_from = "N_phi"
  double Lx = 0, Ly = 0;  // [<R>] given for "box_phi", derived otherwise
  double w = 0.75;        // triangular polydispersity, radii in [1-w, 1+w]
};

// Explicit bubbles (instead of a generated packing).
struct BubbleList {
  double Lx = 0, Ly = 0;
  std::vector<double> x, y, radius, vx, vy;
  std::vector<bool> fixed;
};

struct WallsSpec {
  bool on = true;        // rows of fixed bubbles at y = 0 and y = Ly
  double radius = 1.0;   // [<R>]
  // A stiff line at each row's centres that no mobile bubble's disc may
  // cross (ForceStart::fy0): walls of soft bubbles can otherwise leak a
  // small bubble. Off by default: it also acts on small bubbles that sit
  // deep in a wall pocket without leaking, so it changes existing results
  // (docs/model-choices.md).
  std::optional<bool> backstop;
  double backstop_stiffness = 10.0;  // kb [F0]: push kb (R - y)/R at depth R - y
};

struct RepulsionSpec { bool on = true; double F0 = 1.0; };  // k_r = F0/(R_i+R_j)

enum class Cutoff { hard, smooth };
struct AttractionSpec {
  bool on = false;
  double alpha = 1.0;          // k_a = alpha k_r
  double eps = 0.1;            // band -eps <= delta <= 0 [<R>]
  Cutoff cutoff = Cutoff::hard;
};

struct ViscousSpec { bool on = true; double b = 1.0; };  // contact: -b (v_i - v_j)

struct ViscousExtendedSpec {   // -b (v_i - v_j) eta/(eta - delta), -eps_v <= delta <= 0
  bool on = true;
  double b = 1.0;
  double eta = 0.05;           // [<R>] "a small non-zero parameter" (Choice)
  double eps_v = 0.1;          // reach [<R>] (Choice: = eps)
};

struct DriveSpec {
  bool on = true;
  double F_d = 0.5;            // total drive F_d F0 Ly/<R>: (F^p N_d / Ly) / (F0/<R>)
  double H = -1;               // inlet length [<R>]; < 0 means 0.1 Lx (Choice)
  // Which bubbles feel F^p (System's DriveMode): "inlet" (the paper's,
  // 0 <= x mod Lx < H), "body" (every mobile bubble: a pressure gradient),
  // "plug" (the N_d bubbles with the smallest x mod Lx: holds its total).
  std::string mode = "inlet";
  std::string N_d = "initial"; // inlet only. "initial": F^p fixed from the prepared count;
                               // "instantaneous": F^p = F_d Ly / N_d(t) each step
};

struct DynamicsSpec {
  std::string integrator = "crank_nicolson_pc";
  double dt = 0.01;            // [tau]
  double mass = 0.1;           // [b tau] uniform bubble mass (Choice; docs/model-choices.md)
  double cg_tolerance = 1e-10;  // implicit_euler: relative residual of the viscous solve
  long cg_max_iterations = 1000;
};

struct RunSpec {
  double transient = 100.0;    // [tau] before the measured window
  double measure = 400.0;      // [tau] measured window
};

struct OutputSpec {
  long frames_every = 1000;    // steps between position/velocity/force frames (0: first and last only)
  long checkpoint_every = 0;   // steps between checkpoints (0: none)
  long observables_every = 10; // steps between energy samples
};

struct PrepareSpec {
  std::optional<bool> minimize;  // default: true for generated packings, false for explicit bubbles
  double tolerance = 1e-10;      // [<R>] max displacement per iteration at convergence
  long max_iterations = 2000000;
};

struct NeighbourSpec {
  double skin = 0.5;     // [<R>] Verlet skin
  long sort_every = 8;   // re-sort bubbles by cell at every k-th list build
};

struct StabilitySpec {
  double v_max = 100.0;        // [<R>/tau] any faster bubble stops the run (runaway)
  double margin = 1.25;        // dt*lambda_max/m must stay below 2/margin
};

struct Scene {
  int schema = kSceneSchema;
  std::uint64_t seed = 1;
  GeometrySpec geometry;
  std::optional<BubbleList> bubbles;  // explicit bubbles replace geometry
  WallsSpec walls;
  RepulsionSpec repulsion;
  AttractionSpec attraction;
  ViscousSpec viscous;
  ViscousExtendedSpec viscous_extended;
  DriveSpec drive;
  DynamicsSpec dynamics;
  RunSpec run;
  OutputSpec output;
  PrepareSpec prepare;
  NeighbourSpec neighbours;
  StabilitySpec stability;
  AnalysisSpec analysis;  // docs/analysis.md

  long total_steps() const;      // (transient + measure) / dt, rounded
  double Lx() const { return bubbles ? bubbles->Lx : geometry.Lx; }
  double Ly() const { return bubbles ? bubbles->Ly : geometry.Ly; }
};

// JSON <-> Scene (src/scene/scene_json.cpp, the only file that sees JSON).
// parse_scene checks types, unknown keys, ranges and consistency, fills the
// derived values (box size, N, H, minimize) and throws InputError.
Scene parse_scene_text(const std::string& text, const std::string& origin);
Scene load_scene_file(const std::string& path);
// The file with overrides, as a sweep applies them (src/scene/sweep_json.cpp):
// each "KEY=VALUE" sets a dotted field (VALUE as JSON, else a string), a
// forces.<term> field merging into the default terms; `seed` replaces the
// seed. The resolved scene records the result.
Scene load_scene_file(const std::string& path, const std::vector<std::string>& sets,
                      std::optional<std::uint64_t> seed);
std::string scene_to_json(const Scene& s);  // resolved scene, every field

// Range and consistency checks on a parsed scene (src/scene/scene.cpp).
void validate_scene(Scene& s);
// What is valid but likely not meant (attraction without repulsion, a drive
// without dissipation, ...): one line each; `validate` and `run` print them.
std::vector<std::string> scene_warnings(const Scene& s);

}  // namespace foamjam
