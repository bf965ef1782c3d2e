#include "foamjam/model/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/core/rng.hpp"
#include "foamjam/model/prepare.hpp"

namespace foamjam {
namespace {

ForceParams force_params(const Scene& s) {
  ForceParams fp;
  static_cast<PairLaws&>(fp) = s.forces;
  fp.bind();
  fp.mask = term_mask(fp);
  fp.range = law_reach(fp);
  fp.drive = s.drive.on;
  fp.H = s.drive.H;
  s.domain.backstops(fp, s);
  fp.body = s.body;
  fp.edge = drive_mode_of(s) == DriveMode::body ? std::numeric_limits<double>::infinity() : s.drive.H;
  return fp;
}

Particles from_list(const BubbleList& b) {
  Particles p;
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < b.x.size(); ++i) if (!b.fixed[i]) order.push_back(i);
  p.n_mobile = order.size();
  for (std::size_t i = 0; i < b.x.size(); ++i) if (b.fixed[i]) order.push_back(i);
  p.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    p.x[k] = b.x[i]; p.y[k] = b.y[i]; p.radius[k] = b.radius[i];
    const bool mob = !b.fixed[i];
    p.vx[k] = mob ? b.vx[i] : 0.0; p.vy[k] = mob ? b.vy[i] : 0.0;
    p.fx[k] = p.fy[k] = 0;
    p.id[k] = std::uint32_t(i);
  }
  return p;
}


}  // namespace

DriveMode drive_mode_of(const Scene& s) {
  switch (s.drive.mode_is()) {
    case DriveModeChoice::body: return DriveMode::body;
    case DriveModeChoice::plug: return DriveMode::plug;
    case DriveModeChoice::inlet: break;
  }
  return s.drive.N_d.as<DriveCount>() == DriveCount::instantaneous ? DriveMode::inlet_instantaneous : DriveMode::inlet;
}

Domain domain_of(const Scene& s) {
  Domain d(s.Lx(), s.Ly());
  d.wall_rows = s.walls.on;
  return s.domain.build(d, s);
}

System build_system(const Scene& s) {
  Domain d = domain_of(s);
  Particles p = s.bubbles ? from_list(*s.bubbles) : make_packing(s, d);
  // Generating the packing of a huge scene takes seconds: a
  // signal that came meanwhile stops here, before the list is built.
  if (interrupted()) throw Interrupted("preparation: interrupted while generating the packing (SIGINT or SIGTERM)");
  if (s.bubbles && s.walls.on) d.append_wall_bubbles(p, s.walls.radius);  // asked for explicitly
  return build_system_with(s, std::move(d), std::move(p), bool(s.bubbles));
}

System build_system_with(const Scene& s, Domain d, Particles bubbles, bool listed) {
  System sys;
  sys.domain = std::move(d);
  sys.p = std::move(bubbles);
  sys.ff = ForceField(force_params(s));
  sys.mass = s.dynamics.mass;
  sys.seed = s.seed;
  sys.skin = s.neighbours.skin;
  sys.sort_every = s.neighbours.sort_every;
  sys.drive_mode = drive_mode_of(s);
  double rmax = 0;
  for (double r : sys.p.radius) rmax = std::max(rmax, r);
  const double cutoff = 2 * rmax + sys.ff.params().range + sys.skin;
  if (sys.domain.Lx < 2 * cutoff) {
    std::ostringstream a;
    a << "the periodic length must be at least 2 (2 R_max + range + skin) = " << 2 * cutoff
      << " for the minimum image (R_max = " << rmax << "); enlarge the box or lower neighbours.skin";
    std::ostringstream v;
    v << sys.domain.Lx;
    throw InputError(listed ? "box.Lx" : "geometry (Lx)", v.str(), a.str());
  }
  // Periodic in y, the neighbour grid needs 3 rows of cells at least (its
  // stencil must not meet a cell twice), which also gives the minimum image.
  if (sys.domain.periodic_y && sys.domain.Ly < 3 * cutoff) {
    std::ostringstream a;
    a << "a periodic box's Ly must be at least 3 (2 R_max + range + skin) = " << 3 * cutoff << " (R_max = " << rmax
      << "); enlarge the box or lower neighbours.skin";
    std::ostringstream v;
    v << sys.domain.Ly;
    throw InputError(listed ? "box.Ly" : "geometry (Ly)", v.str(), a.str());
  }
  sys.nl.track_fixed(sys.domain.wall_speed != 0);
  sys.nl.canonical_order(s.output.frames_exact);
  sys.nl.rebuild_sorted(sys.p, sys.domain, sys.ff.params().range, sys.skin);
  return sys;
}

void set_drive_from_count(System& sys, const Scene& s) {
  if (!sys.ff.params().drive) return;
  if (sys.drive_mode == DriveMode::body) {
    sys.driven_initial = long(sys.p.n_mobile);
  } else {
    sys.driven_initial = sys.ff.inlet_count(sys.p, sys.domain);
    if (sys.driven_initial == 0) {
      std::ostringstream v;
      v << s.drive.H;
      throw InputError("forces.drive.H", v.str(), "the inlet 0 <= x < H holds no mobile bubble after preparation; enlarge H");
    }
  }
  set_drive(sys, s.drive.F_d);
}

void set_drive(System& sys, double F_d) {
  auto& fp = sys.ff.params();
  sys.drive_total = F_d * fp.repulsion.F0 * sys.domain.Ly;  // F_d = (F_p N_d / Ly)/(F0/<R>)
  fp.F_p = sys.driven_initial > 0 ? sys.drive_total / double(sys.driven_initial) : 0.0;
  sys.update_drive();
}

double max_drive_per_bubble(const System& sys, double F_d) {
  const double total = F_d * sys.drive_unit();
  if (sys.drive_mode == DriveMode::inlet_instantaneous) return total;
  return sys.driven_initial > 0 ? total / double(sys.driven_initial) : 0.0;
}

void System::update_drive() {
  auto& fp = ff.params();
  if (!fp.drive) return;
  if (drive_mode == DriveMode::inlet_instantaneous) {
    const long n = ff.driven_count(p, domain);
    fp.F_p = n > 0 ? drive_total / double(n) : 0.0;
  } else if (drive_mode == DriveMode::plug) {
    // The edge is the (N_d + 1)-th smallest wrapped x: exactly N_d bubbles
    // lie below it (positions tie with probability zero). nth_element's
    // k-th value is unique, so the edge does not depend on the algorithm.
    const std::size_t nm = p.n_mobile, k = std::size_t(driven_initial);
    if (nm <= k) {
      fp.edge = std::numeric_limits<double>::infinity();
      return;
    }
    plug_x_.resize(nm);
    for (std::size_t i = 0; i < nm; ++i) plug_x_[i] = domain.wrap_x(p.x[i]);
    std::nth_element(plug_x_.begin(), plug_x_.begin() + long(k), plug_x_.end());
    fp.edge = plug_x_[k];
  }
}

DriveSample System::drive_sample() const {
  DriveSample d;
  if (ff.params().drive) {
    d.driven = ff.driven_count(p, domain);
    d.force = ff.params().F_p * double(d.driven);
  }
  return d;
}

BoundarySample System::boundary_sample() const {
  BoundarySample d;  // serial: a fixed order (observables cadence)
  const bool shear = domain.wall_speed != 0;
  for (std::size_t i = p.n_mobile; i < p.size(); ++i) {
    d.wall_fx += p.fx[i];
    d.wall_fy += p.fy[i];
    if (shear) (p.y[i] > domain.mid_y() ? d.top_fx : d.bottom_fx) += p.fx[i];
  }
  const ForceParams& fp = ff.params();
  BackstopForce b;  // the backstops' reaction
  if (fp.boundary.any_on()) b = ff.backstop_force(p, domain);
  d.wall_fx -= b.wall_fx;  // exactly 0 without a constriction
  if (fp.boundary.walls.on() || fp.boundary.constriction.on()) d.wall_fy -= b.wall_fy;
  if (domain.has_obstacle) {
    // The obstacle's share: its bubbles' pair forces and its backstop's
    // reaction (drag along x, lift along y), also in the walls' total.
    for (std::size_t i = p.n_mobile; i < p.size(); ++i)
      if (domain.on_obstacle(p.x[i], p.y[i])) { d.obstacle_fx += p.fx[i]; d.obstacle_fy += p.fy[i]; }
    d.obstacle_fx -= b.obstacle_fx;
    d.obstacle_fy -= b.obstacle_fy;
    d.wall_fx -= b.obstacle_fx;
    d.wall_fy -= b.obstacle_fy;
  }
  return d;
}

bool System::refresh_neighbours(ListOrder order, ListRebuild when) {
  if (when == ListRebuild::if_moved && !nl.needs_rebuild(p)) return false;
  if (order == ListOrder::sort_when_due && nl.builds_since_sort() + 1 >= sort_every) {
    nl.rebuild_sorted(p, domain, ff.params().range, skin);
  } else {
    // Between sorts, still wrap x into [0, Lx) at every build, so positions
    // stay in the box (within a skin) as after a sorted build. A wrap is a
    // translation by Lx: integrators never keep positions across a rebuild.
    parallel_for(p.n_mobile, [&](std::size_t i) { domain.wrap_x_counted(p.x[i], p.image_x[i]); });
    nl.rebuild(p, domain, ff.params().range, skin);
  }
  return true;
}

bool System::refresh_neighbours_known(const Top2& disp2) {
  if (keeps_list(disp2)) return false;
  return refresh_neighbours(ListOrder::sort_when_due, ListRebuild::now);
}

void System::canonicalise() {
  nl.rebuild_sorted(p, domain, ff.params().range, skin);
  compute_forces(false);
}

PairSums System::compute_forces(bool energy) {
  prepare_forces(energy);
  team_run([&](const Team& tm) { compute_forces_team(tm, energy); });
  return energy ? force_sums() : PairSums{};
}

void System::compute_forces_team(const Team& tm, bool energy, bool started) {
  if (drive_follows_state()) {
    if (tm.t == 0) update_drive();
    tm.sync();
    started = false;
  }
  ff.evaluate_team(p, domain, nl, EvalRequest{ff.params().mask, true, energy, started}, tm);
}

PairSums System::compute_forces_masked(unsigned mask, bool drive, bool energy) {
  return ff.evaluate(p, domain, nl, EvalRequest{mask, drive, energy});
}

std::size_t System::bytes() const {
  std::size_t b = 0;
  Particles& q = const_cast<Particles&>(p);
  q.for_each_field([&](auto& f) { b += f.capacity() * sizeof(f[0]); });
  return b + nl.bytes() + plug_x_.capacity() * sizeof(double) + outlet_.bytes();
}

void System::state(StateIO& a) {
  p.for_each_named_field([&](const char* name, auto& v) { a.io(std::string("p.") + name, v); });
  a.io("p.n_mobile", p.n_mobile);
  nl.state(a);
  a.io("driven_initial", driven_initial);
  a.io("drive_total", drive_total);
  a.io("F_p", ff.params().F_p);
  if (domain.lees_edwards) a.io("le_offset", domain.le_offset);  // the images' offset (the rate is the scene's)
  if (domain.outlet.mode != OutletMode::none) {
    OutletLog& g = outlet_;
    std::vector<double> armed(g.armed.begin(), g.armed.end());
    a.io("outlet.time", g.time); a.io("outlet.id", g.id); a.io("outlet.radius", g.radius);
    a.io("outlet.discarded", g.discarded); a.io("outlet.reinserted", g.reinserted); a.io("outlet.draws", g.draws);
    a.io("outlet.started", g.started);
    a.io("outlet.queue_id", g.queue_id); a.io("outlet.queue_radius", g.queue_radius);
    a.io("outlet.queue_image", g.queue_image); a.io("outlet.queue_image_y", g.queue_image_y);
    a.io("outlet.last", g.last); a.io("outlet.armed", armed);
    if (a.loading()) g.armed.assign(armed.begin(), armed.end());
  }
}

double System::kinetic_energy() const {
  double e = 0;  // serial: fixed order
  for (std::size_t i = 0; i < p.n_mobile; ++i) e += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
  return 0.5 * mass * e;
}

Energies System::energies() { return sampled_energies(compute_forces(true)); }

Energies System::sampled_energies(const PairSums& pair) const {
  Energies e;
  e.pair = pair;
  e.kinetic = kinetic_energy();
  e.drive_power = ff.drive_power(p, domain);
  e.drive = drive_sample();
  e.boundary = boundary_sample();
  e.body_power = ff.body_power(p, domain);
  return e;
}

double System::damping_lambda_max(int iterations) const {
  // Power iteration on the viscous coupling matrix D of the mobile bubbles:
  // (D v)_i = sum_j g_ij (v_i - v_j), v_j = 0 for fixed j. The coupling
  // (pair, g) list is gathered once.
  const std::size_t nm = p.n_mobile;
  if (nm == 0) return 0;
  const auto& fp = ff.params();
  struct Link { std::uint32_t i, j; double g; };
  std::vector<Link> links;
  for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
    const double g = viscous_coefficient(fp, delta);
    if (g > 0) links.push_back({i, j, g});
  });
  std::vector<double> v(nm), w(nm);
  Rng rng(0x5eed);
  for (auto& a : v) a = rng.uniform() - 0.5;
  double lambda = 0;
  for (int it = 0; it < iterations; ++it) {
    std::fill(w.begin(), w.end(), 0.0);
    for (const Link& l : links) {
      const double vi = l.i < nm ? v[l.i] : 0.0, vj = l.j < nm ? v[l.j] : 0.0;
      if (l.i < nm) w[l.i] += l.g * (vi - vj);
      if (l.j < nm) w[l.j] += l.g * (vj - vi);
    }
    double nv = 0, nw = 0;
    for (std::size_t i = 0; i < nm; ++i) { nv += v[i] * v[i]; nw += w[i] * w[i]; }
    if (nw == 0) return body_coefficient(fp.body);
    lambda = std::sqrt(nw / nv);
    const double inv = 1.0 / std::sqrt(nw);
    for (std::size_t i = 0; i < nm; ++i) v[i] = w[i] * inv;
  }
  // The one-body viscous terms add c I: every eigenvalue shifts by c.
  return lambda + body_coefficient(fp.body);
}

LocalRates System::local_rates() const {
  const auto& fp = ff.params();
  LocalRates r;
  r.K.assign(p.size(), 0.0);
  r.B.assign(p.size(), 0.0);
  for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double d, double delta, double Rs) {
    // The laws' own stiffness bounds (max |dF/d delta| over their range)
    // and normal force, from the evaluators the pair loop calls.
    const double inv_Rs = 1 / Rs;
    const double k = stiffness(fp, fp.mask, delta, inv_Rs), fn = normal_force(fp, fp.mask, delta, inv_Rs);
    const double a = 2 * (k + (d > 0 ? std::abs(fn) / d : 0.0));  // Gershgorin: diagonal + off-diagonal
    r.K[i] += a;
    r.K[j] += a;
    const double g = viscous_coefficient(fp, delta);
    r.B[i] += g;
    r.B[j] += g;
  });
  // Each acting backstop's bound, on every mobile bubble (any may reach
  // its boundary).
  std::apply([&](const auto&... b) {
    ((b.on() ? [&] { for (std::size_t i = 0; i < p.n_mobile; ++i) r.K[i] += b.stiffness(p.radius[i]); }() : void()), ...);
  }, fp.boundary.all());
  if (const double c = body_coefficient(fp.body); c > 0)
    for (std::size_t i = 0; i < p.n_mobile; ++i) r.B[i] += c;
  return r;
}

double System::stiffness_bound() const {
  const LocalRates r = local_rates();
  double worst = 0;
  for (std::size_t i = 0; i < p.n_mobile; ++i) worst = std::max(worst, r.K[i]);
  return worst;
}

long System::find_bad_bubble(double v_max, std::string& what) const {
  long best = -1;
  std::uint32_t best_id = 0;
  for (std::size_t i = 0; i < p.n_mobile; ++i) {
    std::string why;
    const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(v2)) why = "its position or velocity is not finite";
    else if (domain.escaped(p.y[i]))
      why = domain.escape_reason(p.y[i]) +
            (ff.params().boundary.walls.on()
                 ? "; the wall backstop did not hold it: raise walls.backstop_stiffness"
                 : "; walls of soft bubbles can leak a small bubble between two wall bubbles: set walls.backstop to true");
    else if (!(v2 <= v_max * v_max)) why = "its speed " + std::to_string(std::sqrt(v2)) + " exceeds stability.v_max = " + std::to_string(v_max) + " (runaway)";
    if (!why.empty() && (best < 0 || p.id[i] < best_id)) {
      best = long(i);
      best_id = p.id[i];
      what = why;
    }
  }
  return best < 0 ? -1 : long(best_id);
}

}  // namespace foamjam
