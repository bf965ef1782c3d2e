#pragma once
// The one time loop. `run`, the unjamming probes and the ramp's stages
// configure it with observers (output, analyses, checkpoints, jam
// detection, samplers) and it does the rest once: steps the integrator,
// groups the steps no observer needs through Integrator::advance (the same
// bits as one step() each), samples the energies a step's observers ask
// for, and stops on a bad bubble, a failed solve, an interrupt or the
// job's deadline (polled before the first step and every poll_steps()
// steps) with one message naming the step.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/core/error.hpp"
#include "foamjam/integrators/integrator.hpp"
#include "foamjam/model/system.hpp"

namespace foamjam {

class StepObserver {
 public:
  virtual ~StepObserver() = default;
  // The first step >= step at which it acts (default: every step).
  virtual long next_event(long step) const { return step; }
  // Whether it needs the energy sums of this step.
  virtual bool wants_energies(long /*step*/) const { return false; }
  // After step `step` (time t); e is non-null when an observer asked for
  // this step's energies.
  virtual void observe(long step, double t, const System& sys, const Energies* e) = 0;
  // True once it asks the loop to end (after this step).
  virtual bool stop_requested() const { return false; }
};

// The in-process analyses from step `first` on (the measured window).
class AnalysesObserver final : public StepObserver {
 public:
  AnalysesObserver(std::vector<std::unique_ptr<Analysis>>& a, long first) : a_(a), first_(first) {}
  long next_event(long step) const override;
  void observe(long step, double t, const System& sys, const Energies* e) override;
  bool stop_requested() const override { return stop_; }

 private:
  std::vector<std::unique_ptr<Analysis>>& a_;
  long first_;
  bool stop_ = false;
};

// f(step, t, sys, e) at the steps first + k every (k >= 0); with energies,
// it asks for them at those steps.
class EveryObserver final : public StepObserver {
 public:
  using Fn = std::function<void(long, double, const System&, const Energies*)>;
  EveryObserver(long first, long every, Fn f, bool energies = false)
      : first_(first), every_(every), f_(std::move(f)), energies_(energies) {}
  long next_event(long step) const override;
  bool wants_energies(long step) const override { return energies_ && due(step); }
  void observe(long step, double t, const System& sys, const Energies* e) override {
    if (due(step)) f_(step, t, sys, e);
  }

 private:
  bool due(long step) const { return step >= first_ && (step - first_) % every_ == 0; }
  long first_, every_;
  Fn f_;
  bool energies_;
};

struct LoopSpec {
  long from = 0;              // the last step done
  long to = 0;                // the last step to run
  double dt = 0.01;
  double v_max = 100;         // stability.v_max (the bad-bubble report)
  bool group_steps = true;    // false: one step() call per step (tests compare the two)
  long canonical_every = 0;   // > 0: System::canonicalise() after every such step, before the observers (output.frames_exact)
  std::string context;        // names the loop at the start of its messages ("unjamming probe at F_d = 0.3: ")
  std::string kept;           // ends a failure's message ("; the file keeps everything written before it")
  std::string on_interrupt;   // ends the interrupt's message (what to do next)
};

// What the loop itself stops on: a bad bubble, a failed solve, the
// deadline (an observer's own errors, e.g. a full disk, pass unchanged).
class StepFailure : public RunError {
 public:
  using RunError::RunError;
};

struct LoopEnd {
  long step = 0;         // the last step done
  bool stopped = false;  // an observer ended the loop
};

// Steps between two polls of the interrupt flag and the deadline, and the
// most that run together through Integrator::advance: 256, halved until a
// poll comes at most every 2^20 bubble-steps (~0.05 s on one core), so a
// scene of any size stops within a fraction of a second. A power of two;
// grouping gives the same bits at any value.
long poll_steps(std::size_t bubbles);

// Runs steps spec.from + 1 .. spec.to. Throws StepFailure (a bad bubble, a
// failed solve, the deadline) or Interrupted; the caller's observers keep
// what they gathered, and *at (if given) holds the step it stopped at.
LoopEnd run_loop(System& sys, Integrator& integ, const std::vector<StepObserver*>& observers, const LoopSpec& spec,
                 long* at = nullptr);

}  // namespace foamjam
