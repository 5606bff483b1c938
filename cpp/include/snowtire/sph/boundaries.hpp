// Rigid boundaries for simple rigs: a plane (half-space wall) and an
// axis-aligned box obstacle, acting on SPH particles by penalty with
// Coulomb friction.  Each moves at a prescribed velocity and records the
// total force the particles exert on it.
//
// The contact law (penalty normal force, elastic-stick Coulomb friction) is
// snowtire/solver/penalty.hpp.
#pragma once
#include <array>
#include <memory>

#include "snowtire/solver/component.hpp"
#include "snowtire/solver/penalty.hpp"
#include "snowtire/sph/sph_body.hpp"

namespace snowtire::sph {

using WallContact = solver::ContactLaw;

class RigidWall : public solver::Interaction {
 public:
  RigidWall(std::shared_ptr<SPHBody> body, WallContact contact)
      : body_(std::move(body)), c_(contact), slot_(body_->particles().add_aux(3)) {}
  std::array<double, 3> velocity{0, 0, 0};  // m/s, prescribed
  std::array<double, 3> force{0, 0, 0};     // N, force of the particles on the wall (last step)
  std::array<double, 3> displacement{0, 0, 0};  // m, since creation
  int n_contacts = 0;
  const WallContact& contact() const { return c_; }
  WallContact& contact() { return c_; }
  void advance(double t, double dt) override;

 protected:
  // particle-side response for one particle given the outward normal n,
  // penetration g>0, relative velocity vrel; adds to a, returns force on particle
  void respond(std::size_t i, const double n[3], double g, const double vrel[3], double dt,
               double dt_kick, double f_out[3]);
  void release(std::size_t i);   // particle left the contact: reset its spring
  std::shared_ptr<SPHBody> body_;
  WallContact c_;
  int slot_;                      // aux field of the tangential springs (3 per particle)
};

class RigidPlane : public RigidWall {
 public:
  // point: a point on the plane (m); normal: pointing into the particles' side.
  RigidPlane(std::shared_ptr<SPHBody> body, std::array<double, 3> point,
             std::array<double, 3> normal, WallContact contact);
  std::string name() const override { return "rigid_plane"; }
  void apply(double t, double dt, double dt_kick) override;
  std::array<double, 3> point() const;
  std::array<double, 3> normal() const { return n_; }

 private:
  std::array<double, 3> p0_, n_;
};

class RigidBox : public RigidWall {
 public:
  // Axis-aligned box obstacle: particles are kept outside it.
  RigidBox(std::shared_ptr<SPHBody> body, std::array<double, 3> lower,
           std::array<double, 3> upper, WallContact contact);
  std::string name() const override { return "rigid_box"; }
  void apply(double t, double dt, double dt_kick) override;
  std::array<double, 3> lower() const;
  std::array<double, 3> upper() const;

 private:
  std::array<double, 3> lo0_, hi0_;
};

}  // namespace snowtire::sph
