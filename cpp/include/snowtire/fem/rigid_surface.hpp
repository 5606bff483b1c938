// A rigid surface with prescribed motion: nodes and quads (the rigid
// pavement, a rigid plate or sphere for contact tests).  It has no dynamics
// of its own (stable step +inf) and moves by a prescribed translation
// velocity.  Contacts add their reaction to its nodal force array; the
// resultant over the last step (time-averaged when the contact runs at a
// finer rate, see solver/component.hpp) is `force`.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "snowtire/solver/component.hpp"

namespace snowtire::fem {

class RigidSurface : public solver::Body {
 public:
  // nodes: N x 3 (m); quads: F x 4 node ids (right-hand normal pointing out
  // of the rigid body, towards what it touches).
  RigidSurface(std::vector<double> nodes, std::vector<int64_t> quads, std::string name);
  std::string name() const override { return name_; }
  double stable_dt() const override { return std::numeric_limits<double>::infinity(); }
  void compute_forces(double t, double dt_prev) override;
  void integrate(double dt_kick, double dt) override;

  std::size_t n_nodes() const { return n_; }
  const std::vector<int64_t>& quads() const { return quads_; }
  void set_velocity(std::array<double, 3> v);
  std::array<double, 3> velocity() const { return vel_; }
  std::vector<double> x, v, f, mass, x0;  // N x 3; mass N (+inf: rigid)
  std::array<double, 3> displacement{0, 0, 0};  // m, since creation
  std::array<double, 3> force{0, 0, 0};         // N, of the contacts on it, last step
  std::array<double, 3> moment{0, 0, 0};        // N m about the moving reference point
  std::array<double, 3> reference{0, 0, 0};     // m, reference point (moves with it)

 private:
  std::size_t n_;
  std::vector<int64_t> quads_;
  std::array<double, 3> vel_{0, 0, 0};
  std::string name_;
};

}  // namespace snowtire::fem
