// The one explicit time loop (central difference / leapfrog), multi-rate.
//
// Each body keeps its own clock.  A macro step dt_M is chosen from the
// bodies' stable steps; body b takes k_b substeps of dt_M / k_b per macro
// step, k_b the smallest integer with dt_M / k_b <= its stable step, rounded
// up so that the ratios form a divisor chain (each ratio divides the next
// larger one).  dt_M is the largest finite stable step, limited to
// max_ratio times the smallest.  Nothing is mass-scaled.  multi_rate = false
// steps every body at the smallest stable step (one clock).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "snowtire/core/errors.hpp"
#include "snowtire/solver/component.hpp"

namespace snowtire::solver {

using snowtire::DivergenceError;

// Per-body clock and counters.
struct BodyClock {
  double time = 0.0;      // s, state time of the body
  double dt = 0.0;        // s, its current step
  double dt_prev = 0.0;   // s, its previous step (0 before the first)
  double dt_kick = 0.0;   // s
  int ratio = 1;          // substeps per macro step
  int forced_ratio = 0;   // > 0: use this ratio (tests, studies); 0: automatic
  long long steps = 0;    // steps taken
  double seconds = 0.0;   // wall time in its compute_forces + integrate (s)
};

class Stepper {
 public:
  std::vector<std::shared_ptr<Body>> bodies;
  std::vector<std::shared_ptr<Interaction>> interactions;
  std::vector<BodyClock> clocks;            // one per body
  std::vector<double> interaction_seconds;  // wall time in apply + advance (s)
  double time = 0.0;         // s, macro clock
  double dt_prev = 0.0;      // s, previous macro step (0 before the first)
  double dt_last = 0.0;      // s, last macro step
  double fixed_dt = 0.0;     // s, > 0 overrides the macro step (ratios forced or 1)
  double dt_scale = 1.0;     // multiplies the bodies' stable steps
  double dt_min = 0.0;       // s, abort when a body's step falls below this; 0 = off
  bool multi_rate = true;
  int max_ratio = 64;        // largest substep ratio
  long long step_count = 0;  // macro steps

  void add_body(std::shared_ptr<Body> b);
  void add_interaction(std::shared_ptr<Interaction> i);
  // The macro step the next step() would take (s).
  double stable_dt() const;
  // The substep ratio of every body for the next step.
  std::vector<int> ratios() const;
  void step();
  // Run n macro steps or until time reaches t_end (whichever first).
  long long advance(long long n_steps, double t_end);

 private:
  struct Plan { double macro; std::vector<int> k; };
  Plan plan() const;
  std::vector<std::vector<int>> links_;  // interaction -> body indices
};

}  // namespace snowtire::solver
