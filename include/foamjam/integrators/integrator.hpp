#pragma once
// Integrators are interchangeable pieces. Each declares the stability
// conditions it relies on (checked on the prepared state before a run) and
// advances the state by one step, leaving forces evaluated at the new state.
#include <memory>
#include <string>
#include <vector>

#include "foamjam/model/system.hpp"

namespace foamjam {

struct StabilityCheck {
  std::string name;      // what is checked
  double value = 0;      // the dimensionless number
  double limit = 0;      // must stay below
  std::string advice;    // what to change when it does not
  std::string field = "dynamics (mass, dt)";  // the scene field an error names
  bool ok() const { return value < limit; }
};

struct StepResult {
  PairSums pair;         // sums at the new state (when energy was asked)
  bool bad = false;      // a mobile bubble is non-finite, escaped or too fast
  std::string error;     // with bad: the integrator's own reason, when it has one
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string name() const = 0;
  virtual int force_evaluations_per_step() const = 0;
  virtual std::size_t bytes() const = 0;  // scratch memory
  virtual std::vector<StabilityCheck> stability(const System& sys, const Scene& s) const = 0;
  // Precondition: sys.p.fx, fy hold the forces at the current state.
  virtual StepResult step(System& sys, bool energy_at_end) = 0;
  // Up to k steps without energy sums, the same bits as k calls of
  // step(sys, false); done = the steps completed. A bad step ends it early
  // (the result says why; the state is where that step stopped). An
  // integrator may run many steps in one parallel region here.
  // The viscous force the scheme treats implicitly, -B v, from its own
  // coupling matrix B at the current positions, for the velocity field
  // (vx, vy) of the mobile bubbles (fixed ones at rest); false when the
  // scheme has no such matrix (explicit schemes). For checking the matrix
  // against the pair loop's explicit viscous force.
  virtual bool implicit_viscous_force(System&, const std::vector<double>&, const std::vector<double>&,
                                      std::vector<double>&, std::vector<double>&) {
    return false;
  }
  virtual StepResult advance(System& sys, long k, long& done) {
    StepResult r;
    for (done = 0; done < k; ++done)
      if ((r = step(sys, false)).bad) return r;
    return r;
  }
};

std::unique_ptr<Integrator> make_integrator(const Scene& s);

}  // namespace foamjam
