#pragma once
// A scene: everything one realisation needs, as plain structs. Every default
// lives here, in one place, with the field's registry entry. Units are the
// model's reduced units (<R> = F0 = b = tau = 1) unless a comment says
// otherwise. A term is on when its sub-object is present in the JSON
// (`on = true` here); its parameters then take these defaults.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "foamjam/core/fields.hpp"
#include "foamjam/forces/terms.hpp"
#include "foamjam/scene/analysis_specs.hpp"
#include "foamjam/scene/domain_spec.hpp"

namespace foamjam {

inline constexpr int kSceneSchema = 1;

// Each section's fields: the member (with its default) and, in fields(),
// its key, unit, range or choices and doc (core/fields.hpp). docs/scene.md's
// table is generated from these (`foamjam fields`) and a test holds it equal.

struct GeometrySpec {
  // How the box is sized: "N_phi" (keep N and phi, box aspect Lx/Ly = aspect;
  // the default, docs/model-choices.md "Box size") or "box_phi" (keep Lx, Ly and phi, derive N; the
  // paper's literal 150 x 50 reading). Set by which keys the scene gives;
  // the derived values are filled in.
  std::string size_from = "N_phi";
  long N = 1000;
  double phi = 0.95;
  double aspect = 3.0;
  double Lx = 0, Ly = 0;
  double w = 0.75;
  // The radius distribution: the paper's triangular one (width w), or
  // bidisperse (the jamming literature's 2D packings: a fraction
  // small_fraction of radius r_s, the rest ratio r_s), both with mean
  // radius 1, the length unit <R>.
  std::string radii = "triangular";
  double ratio = 1.4;
  double small_fraction = 0.5;
  bool from_N() const { return size_from == "N_phi"; }
  bool bidisperse() const { return radii == "bidisperse"; }
  // The small radius of the bidisperse mix (mean 1).
  double small_radius() const { return 1.0 / (small_fraction + (1.0 - small_fraction) * ratio); }
  // <R^2> of the distribution.
  double mean_R2() const {
    if (!bidisperse()) return 1.0 + w * w / 6.0;
    const double rs = small_radius();
    return small_fraction * rs * rs + (1.0 - small_fraction) * ratio * ratio * rs * rs;
  }
  FOAMJAM_FIELDS(GeometrySpec,
      {"N", &S::N, "", Range::of(1, 1e8, "[]"), {}, "mobile bubbles; with phi and aspect sizes the box (the default reading of the paper's box, docs/model-choices.md)", "1000", [](const S& g) { return g.from_N(); }},
      {"aspect", &S::aspect, "", Range::of(0, 1e6, "(]"), {}, "Lx/Ly when N is given", "3", [](const S& g) { return g.from_N(); }},
      {"Lx", &S::Lx, "<R>", Range::of(0, 1e7, "()"), {}, "give Lx and Ly (and no N) to fix the box; N = round(phi Lx Ly / (pi <R^2>)) (the paper's literal 150 x 50 gives N = 2074)", "from N, phi, aspect", [](const S& g) { return !g.from_N(); }},
      {"Ly", &S::Ly, "<R>", Range::of(0, 1e7, "()"), {}, "see Lx", "from N, phi, aspect", [](const S& g) { return !g.from_N(); }},
      {"phi", &S::phi, "", Range::of(0, 1.5, "(]"), {}, "area fraction pi N <R^2> / (Lx Ly), wall bubbles not counted"},
      {"radii", &S::radii, "", {}, {"triangular", "bidisperse"}, "the radius distribution, mean radius 1: \"triangular\" (the paper's, width w) or \"bidisperse\" (round(small_fraction N) bubbles of radius r_s = 1/(small_fraction + (1 - small_fraction) ratio), the others ratio r_s, placed at random)"},
      {"w", &S::w, "", Range::of(0, 1, "[)"), {}, "triangular polydispersity: radii on [1-w, 1+w], mode 1; <R^2> = 1 + w^2/6", {}, [](const S& g) { return !g.bidisperse(); }, "geometry.radii is \"triangular\""},
      {"ratio", &S::ratio, "", Range::of(1, 10, "[]"), {}, "bidisperse: large over small radius (1.4: the jamming literature's 2D mix)", {}, [](const S& g) { return g.bidisperse(); }, "geometry.radii is \"bidisperse\""},
      {"small_fraction", &S::small_fraction, "", Range::of(0, 1, "[]"), {}, "bidisperse: the fraction of small bubbles", {}, [](const S& g) { return g.bidisperse(); }, "geometry.radii is \"bidisperse\""})
};

// Explicit bubbles (instead of a generated packing).
struct BubbleList {
  double Lx = 0, Ly = 0;
  std::vector<double> x, y, radius, vx, vy;
  std::vector<bool> fixed;
};

struct WallsSpec {
  bool on = true;
  double radius = 1.0;
  // A stiff line at each row's centres that no mobile bubble's disc may
  // cross (WallBackstop, forces/boundary.hpp): walls of soft bubbles can
  // otherwise leak a small bubble. Unset means on for every walled domain,
  // the paper's channel included (validate_scene; docs/model-choices.md);
  // false gives the paper's literal soft walls.
  std::optional<bool> backstop;
  double backstop_stiffness = 10.0;
  FOAMJAM_FIELDS(WallsSpec,
      {"radius", &S::radius, "<R>", Range::of(0, 1e3, "()"), {}, "wall bubble radius; ceil(Lx/(2 radius)) per row, evenly spaced (touching or slightly overlapping, never a gap)"},
      {"backstop", &S::backstop, "", {}, {}, "a stiff line at each row's centres (y = 0, y = Ly) that pushes a mobile bubble whose disc crosses it (y < R) back by backstop_stiffness (R - y)/R; stops small bubbles squeezing between two wall bubbles (docs/model-choices.md); false: the paper's literal soft walls", "true"},
      {"backstop_stiffness", &S::backstop_stiffness, "F0", Range::of(0, 1e4, "()"), {}, "kb: the push at the line is kb, its energy barrier kb R / 2"})
};

// The choices of the drive and the dynamics, each an enum beside its names
// (in the same order: Choice::as).
enum class DriveModeChoice : unsigned { inlet, body, plug };
inline constexpr const char* kDriveModes[] = {"inlet", "body", "plug"};
enum class DriveCount : unsigned { initial, instantaneous };
inline constexpr const char* kDriveCounts[] = {"initial", "instantaneous"};
enum class IntegratorChoice : unsigned { crank_nicolson_pc, euler, implicit_euler };
inline constexpr const char* kIntegrators[] = {"crank_nicolson_pc", "euler", "implicit_euler"};

struct DriveSpec {
  bool on = true;
  double F_d = 0.5;
  double H = -1;  // < 0: 0.1 Lx (validate_scene fills it in)
  // Which bubbles feel F^p (System's DriveMode).
  Choice mode{kDriveModes};
  Choice N_d{kDriveCounts};
  DriveModeChoice mode_is() const { return mode.as<DriveModeChoice>(); }
  FOAMJAM_FIELDS(DriveSpec,
      {"F_d", &S::F_d, "", Range::of(0, 1e6, "[)"), {}, "dimensionless drive (F^p N_d / Ly)/(F0/<R>); the applied total is recorded (/drive)"},
      {"H", &S::H, "<R>", Range::positive(), {}, "inlet length, at most Lx (foamjam's choice; the paper gives none); the resolved value is written", "0.1 Lx"},
      {"mode", &S::mode, "", {}, {}, "who is driven: \"inlet\" (the paper's: x mod Lx < H), \"body\" (every mobile bubble, F^p = F_d F0 Ly / N_mobile: a pressure gradient), \"plug\" (the N_d bubbles with the smallest x mod Lx: the total holds when the inlet thins); docs/model-choices.md"},
      {"N_d", &S::N_d, "", {}, {}, "mode \"inlet\" only. \"initial\": F^p = F_d F0 Ly / N_d with N_d counted once after preparation; \"instantaneous\": recomputed every evaluation"})
};

struct DynamicsSpec {
  Choice integrator{kIntegrators};
  double dt = 0.01;
  double mass = 0.1;
  double cg_tolerance = 1e-10;
  long cg_max_iterations = 1000;
  IntegratorChoice scheme() const { return integrator.as<IntegratorChoice>(); }
  bool implicit() const { return scheme() == IntegratorChoice::implicit_euler; }
  FOAMJAM_FIELDS(DynamicsSpec,
      {"integrator", &S::integrator, "", {}, {}, "the paper's Crank-Nicolson predictor-corrector (two force evaluations a step, second order); \"euler\": explicit forward Euler (one evaluation, first order); \"implicit_euler\": viscous coupling implicit by conjugate gradient, conservative forces explicit (stable for any m/dt, allows mass 0). Which to pick: docs/accuracy.md"},
      {"dt", &S::dt, "tau", Range::of(0, 1, "(]"), {}, "time step"},
      {"mass", &S::mass, "b tau", Range::of(0, 1e6, "[)"), {}, "uniform bubble mass (foamjam's choice; 0, Durian's massless model, only with \"implicit_euler\")"},
      {"cg_tolerance", &S::cg_tolerance, "", Range::of(0, 1, "()"), {}, "implicit_euler only: relative residual of the viscous solve", "", [](const S& d) { return d.implicit(); }},
      {"cg_max_iterations", &S::cg_max_iterations, "", Range::of(1, 1e8, "[]"), {}, "implicit_euler only: a solve that needs more stops the run with a message", "", [](const S& d) { return d.implicit(); }})
};

struct RunSpec {
  double transient = 100.0;
  double measure = 400.0;
  FOAMJAM_FIELDS(RunSpec,
      {"transient", &S::transient, "tau", Range::of(0, 1e9, "[)"), {}, "time before the measured window"},
      {"measure", &S::measure, "tau", Range::of(0, 1e9, "[)"), {}, "measured window; the run has (transient + measure)/dt steps (--steps overrides)"})
};

struct OutputSpec {
  long frames_every = 1000;
  long checkpoint_every = 0;
  long observables_every = 10;
  bool frame_contacts = false;
  bool frame_stress = false;
  bool frames_exact = false;
  FOAMJAM_FIELDS(OutputSpec,
      {"frames_every", &S::frames_every, "steps", Range::at_least(0), {}, "steps between position/velocity/force frames (0: first and last only); the last step always gets a frame"},
      {"checkpoint_every", &S::checkpoint_every, "steps", Range::at_least(0), {}, "steps between checkpoints (OUT.h5.ckpt, for foamjam run --resume; 0: none); docs/faults.md"},
      {"observables_every", &S::observables_every, "steps", Range::at_least(1), {}, "steps between energy samples"},
      {"frame_contacts", &S::frame_contacts, "", {}, {}, "each frame also holds every bubble's contact number (pairs with delta > 1e-9 (R_i + R_j), fixed bubbles counted): /particles/bubbles/contacts; foamjam export writes it as a column", "false"},
      {"frame_stress", &S::frame_stress, "", {}, {}, "each frame also holds every bubble's virial stress (xx, xy, yy over its disc area pi R^2, compressive positive; every pair term and the walls' backstop) and pressure (xx + yy)/2: /particles/bubbles/stress, pressure; foamjam export writes them as columns", "false"},
      {"frames_exact", &S::frames_exact, "", {}, {}, "every frame is a point a run can be continued from to the same bits (foamjam run --from FILE:FRAME): at each frame step the bubbles are re-sorted in an order of positions and ids alone and the forces re-evaluated (one sort and one evaluation per frame); the run's bits then differ from the same run without it (docs/determinism.md)", "false"})
};

// The mobile bubbles' velocities once prepared (prepare.velocities).
enum class InitialVelocities : unsigned { as_prepared, zero, gaussian, affine_shear };
inline constexpr const char* kInitialVelocities[] = {"as_prepared", "zero", "gaussian", "affine_shear"};

struct PrepareSpec {
  std::optional<bool> minimize;  // default: true for generated packings, false for explicit bubbles
  double tolerance = 1e-10;
  long max_iterations = 2000000;
  Choice velocities{kInitialVelocities};
  double kinetic_energy = 1e-4;  // gaussian: per mobile bubble [F0 <R>]
  double shear_rate = 0.01;      // affine_shear [1/tau]
  InitialVelocities initial_velocities() const { return InitialVelocities(velocities.index); }
  FOAMJAM_FIELDS(PrepareSpec,
      {"minimize", &S::minimize, "", {}, {}, "FIRE minimisation of the conservative terms before the run", "true for geometry, false for bubbles"},
      {"tolerance", &S::tolerance, "<R>", Range::of(0, 1, "()"), {}, "converged when every displacement in an iteration is below this (and every force below tolerance/0.2)"},
      {"max_iterations", &S::max_iterations, "", Range::at_least(0), {}, "the run fails (nothing written) if not converged by then"},
      {"velocities", &S::velocities, "", {}, {}, "the mobile bubbles' velocities once prepared: \"as_prepared\" (zero after FIRE, else the listed vx, vy), \"zero\", \"gaussian\" (normal components from the seed, total momentum removed, scaled to kinetic_energy) or \"affine_shear\" (v_x = shear_rate (y - Ly/2), v_y = 0)"},
      {"kinetic_energy", &S::kinetic_energy, "F0 <R>", Range::above(0), {}, "velocities gaussian: the kinetic energy per mobile bubble, (1/N) sum m v^2 / 2", {}, [](const S& p) { return p.initial_velocities() == InitialVelocities::gaussian; }, "prepare.velocities is \"gaussian\""},
      {"shear_rate", &S::shear_rate, "1/tau", Range::any(), {}, "velocities affine_shear: dv_x/dy of the affine profile about the box's mid-height", {}, [](const S& p) { return p.initial_velocities() == InitialVelocities::affine_shear; }, "prepare.velocities is \"affine_shear\""})
};

struct NeighbourSpec {
  double skin = 0.5;
  long sort_every = 8;
  FOAMJAM_FIELDS(NeighbourSpec,
      {"skin", &S::skin, "<R>", Range::of(0, 10, "[]"), {}, "Verlet skin; affects speed only, and the bits of a trajectory through summation order (docs/determinism.md)"},
      {"sort_every", &S::sort_every, "", Range::of(1, 1e6, "[]"), {}, "re-sort the bubbles by cell at every k-th list build; affects speed only, and the bits through summation order"})
};

struct StabilitySpec {
  double v_max = 100.0;
  double margin = 1.25;
  FOAMJAM_FIELDS(StabilitySpec,
      {"v_max", &S::v_max, "<R>/tau", Range::above(0), {}, "a mobile bubble faster than this stops the run (runaway)"},
      {"margin", &S::margin, "", Range::of(1, 100, "[)"), {}, "stability numbers times this must stay below their limits (covers neighbours gained during flow)"})
};

struct Scene {
  int schema = kSceneSchema;
  std::uint64_t seed = 1;
  GeometrySpec geometry;
  DomainSpec domain;
  std::optional<BubbleList> bubbles;  // explicit bubbles replace geometry
  WallsSpec walls;
  PairLaws forces;  // the pair laws (forces/terms.hpp), each under forces.<key>
  DriveSpec drive;
  BodyTerms body;  // the one-body terms (forces/terms.hpp), each under forces.<key>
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

// Every section of a scene with registered fields, in the order of the docs:
// v(path, kind, spec, doc), spec a Spec& (always, term: its `on` says
// whether the term is on) or a std::optional<Spec>& (optional). The
// parser, the resolved-scene writer, the range checks and the docs table
// walk this one list.
template <class Sc, class V>
void visit_sections(Sc& s, V&& v) {
  v("geometry", SectionKind::always, s.geometry, "a generated packing (excludes box and bubbles)");
  v("domain", SectionKind::always, s.domain, "the domain: its kind and the kind's fields (scene/domain_spec.hpp, docs/geometries.md)");
  v("walls", SectionKind::toggle, s.walls, "rows of fixed bubbles at y = 0 and y = Ly; on for geometry, off for bubbles; false for none");
  std::apply([&](auto&... l) { (v((std::string("forces.") + l.key).c_str(), SectionKind::term, l, l.doc), ...); }, s.forces.all());
  v("forces.drive", SectionKind::term, s.drive, "F^p x_hat on the driven bubbles (mode); total F_d F0 Ly/<R> nominal");
  std::apply([&](auto&... t) { (v((std::string("forces.") + t.key).c_str(), SectionKind::term, t, t.doc), ...); }, s.body);
  v("dynamics", SectionKind::always, s.dynamics, "the integrator and its parameters");
  v("run", SectionKind::always, s.run, "how long");
  v("output", SectionKind::always, s.output, "what is written, how often");
  v("prepare", SectionKind::always, s.prepare, "the packing's preparation");
  v("neighbours", SectionKind::always, s.neighbours, "the Verlet list");
  v("stability", SectionKind::always, s.stability, "the run's guards");
  AnalysisSpec::visit(s.analysis, [&](const char* key, auto& spec, const char* doc) {
    v((std::string("analysis.") + key).c_str(), SectionKind::optional, spec, doc);
  });
}

// The sections (terms, analyses, walls, ...) on in `after` and not in
// `before`, by path: what overrides switched on (src/scene/scene.cpp).
std::vector<std::string> sections_added(const Scene& before, const Scene& after);

// JSON <-> Scene (src/scene/scene_json.cpp, the only file that sees JSON).
// parse_scene checks types, unknown keys, ranges and consistency, fills the
// derived values (box size, N, H, minimize) and throws InputError.
Scene parse_scene_text(const std::string& text, const std::string& origin);
// A scene stored in an output file (/parameters/scene): as parse_scene_text,
// reading the spellings of files written before the domain was one section
// (walls.speed, a top-level obstacle or constriction) as the domain kind
// they were.
Scene parse_stored_scene_text(const std::string& text, const std::string& origin);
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
// The table of every registered field (key, default, unit, allowed values,
// meaning) as Markdown: docs/scene.md's table, printed by `foamjam fields`.
std::string scene_fields_markdown();

// The force terms that are on, in the scene's order, e.g. "repulsion,
// attraction (alpha = 1, hard cutoff), viscous, drive (F_d = 0.5)".
std::string terms_of(const Scene& s);

// What is valid but likely not meant (attraction without repulsion, a drive
// without dissipation, ...): one line each; `validate` and `run` print them.
std::vector<std::string> scene_warnings(const Scene& s);

}  // namespace foamjam
