// A rigid flat plate against FE nodes (stiffness rigs, flat-road checks):
// node-to-plane penalty contact with Coulomb friction (solver/penalty.hpp),
// the plate moving at a prescribed velocity.  It records the force the tire
// exerts on the plate and each node's normal contact force, from which the
// footprint (area, mean pressure) follows.
#pragma once
#include <array>
#include <memory>
#include <vector>

#include "snowtire/fem/fe_body.hpp"
#include "snowtire/solver/component.hpp"
#include "snowtire/solver/penalty.hpp"

namespace snowtire::fem {

class FEPlaneContact : public solver::Interaction {
 public:
  // nodes: the candidate nodes (empty = all); point on the plate (m);
  // normal: pointing from the plate towards the tire.
  FEPlaneContact(std::shared_ptr<FEBody> body, std::vector<int64_t> nodes,
                 std::array<double, 3> point, std::array<double, 3> normal,
                 solver::ContactLaw law);
  std::string name() const override { return "fe_plane"; }
  void apply(double t, double dt, double dt_kick) override;
  void advance(double t, double dt) override;

  std::array<double, 3> velocity{0, 0, 0};      // m/s, prescribed
  std::array<double, 3> displacement{0, 0, 0};  // m, since creation
  std::array<double, 3> force{0, 0, 0};         // N, of the tire on the plate (last step)
  int n_contacts = 0;
  std::vector<double> normal_force;             // per candidate node (N, >= 0)
  std::vector<double> penetration;              // per candidate node (m, >= 0)
  solver::ContactLaw law;
  const std::vector<int64_t>& nodes() const { return nodes_; }
  std::array<double, 3> point() const;
  std::array<double, 3> normal() const { return n_; }

 private:
  std::shared_ptr<FEBody> body_;
  std::vector<int64_t> nodes_;
  std::array<double, 3> p0_, n_;
  std::vector<double> spring_;  // 3 per candidate node
};

}  // namespace snowtire::fem
