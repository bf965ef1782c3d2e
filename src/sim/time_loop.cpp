#include "foamjam/sim/time_loop.hpp"

#include <algorithm>
#include <limits>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/interrupt.hpp"

namespace foamjam {

long AnalysesObserver::next_event(long step) const {
  const long from = std::max(step, first_);
  long next = std::numeric_limits<long>::max();
  for (const auto& a : a_) next = std::min(next, a->next_sample(from));
  return next;
}

void AnalysesObserver::observe(long step, double t, const System& sys, const Energies* e) {
  if (step < first_) return;
  for (const auto& a : a_) {
    a->sample(step, t, sys, e);
    stop_ |= a->stop_requested();
  }
}

long EveryObserver::next_event(long step) const {
  const long from = std::max(step, first_);
  return first_ + next_multiple(from - first_, every_);
}

namespace {

std::string at(long step, double dt) { return "step " + std::to_string(step) + " (t = " + fmt_num(double(step) * dt, 6) + ")"; }

std::string bad_step(const System& sys, const StepResult& r, long step, const LoopSpec& spec) {
  std::string m = spec.context + at(step, spec.dt) + ": ";
  if (!r.error.empty()) return m + r.error + spec.kept;
  std::string what;
  const long id = sys.find_bad_bubble(spec.v_max, what);
  m += "bubble " + std::to_string(id) + " " + what + spec.kept;
  if (what.find("escaped") == std::string::npos)
    m += " (a numerical instability: try a smaller dynamics.dt or a larger dynamics.mass; a scene without viscous "
         "terms has nothing that stops the drive)";
  return m;
}

}  // namespace

long poll_steps(std::size_t bubbles) {
  long k = 256;
  while (k > 1 && double(k) * double(bubbles) > 0x1p20) k /= 2;
  return k;
}

LoopEnd run_loop(System& sys, Integrator& integ, const std::vector<StepObserver*>& observers, const LoopSpec& spec,
                 long* at_step) {
  long current = spec.from;
  if (!at_step) at_step = &current;
  *at_step = spec.from;
  const long poll = poll_steps(sys.p.size());
  auto stop_interrupted = [&](long step) {
    throw Interrupted(spec.context + "interrupted at " + at(step, spec.dt) + " (SIGINT or SIGTERM)" + spec.on_interrupt);
  };
  // A signal that came before the loop (between two probes, or after the
  // preparation's last poll) stops it before its first step.
  if (spec.to > spec.from && interrupted()) stop_interrupted(spec.from);
  for (long step = spec.from + 1; step <= spec.to; ++step) {
    StepResult r;
    if (spec.group_steps) {
      // The steps before the next one that an observer or the polling
      // needs are quiet: they run together.
      long next = std::min(spec.to, next_multiple(step, poll));
      if (spec.canonical_every > 0) next = std::min(next, next_multiple(step, spec.canonical_every));
      if (sys.domain.outlet.mode != OutletMode::none) next = std::min(next, next_multiple(step, sys.domain.outlet.every));
      for (const auto* o : observers) next = std::min(next, o->next_event(step));
      const long quiet = std::max(next, step) - step;
      if (quiet > 0) {
        long done = 0;
        r = integ.advance(sys, quiet, done);
        step += done;
      }
    }
    bool energies = false;
    for (const auto* o : observers) energies |= o->wants_energies(step);
    if (!r.bad) r = integ.step(sys, energies);
    *at_step = step;
    if (r.bad) throw StepFailure(bad_step(sys, r, step, spec));
    // A hopper's outlet acts before anything reads the step's state; when
    // it changed the bubbles, the energies are those of the new state.
    const bool moved = sys.outlet_due(step) && sys.apply_outlet(double(step) * spec.dt);
    Energies e;
    if (energies) e = moved ? sys.energies() : sys.sampled_energies(r.pair);
    if (spec.canonical_every > 0 && step % spec.canonical_every == 0) sys.canonicalise();
    bool stop = false;
    for (auto* o : observers) {
      o->observe(step, double(step) * spec.dt, sys, energies ? &e : nullptr);
      stop |= o->stop_requested();
    }
    if ((step & (poll - 1)) == 0 && job_deadline_passed())
      throw StepFailure("timeout: the job ran longer than its limit of " + fmt_num(job_time_limit(), 6) +
                     " s (sweep job_time_limit); " + spec.context + "stopped at " + at(step, spec.dt) + spec.kept);
    if ((step & (poll - 1)) == 0 && interrupted()) stop_interrupted(step);
    if (stop) return {step, true};
  }
  return {spec.to, false};
}

}  // namespace foamjam
