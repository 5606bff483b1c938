// Rigid walls against any point set (SPH particles or FE nodes): a plane
// (half-space) and an axis-aligned box obstacle, by penalty with Coulomb
// friction (penalty.hpp).  Each moves at a prescribed velocity and records
// the force the points exert on it, its energies, and per candidate point the
// normal force and penetration (the footprint of a tire on a plate).
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "snowtire/contact/penalty.hpp"
#include "snowtire/contact/point_set.hpp"
#include "snowtire/solver/component.hpp"

namespace snowtire::contact {

// Cumulative energies of one contact (J; J/m in 2D).
struct ContactEnergy {
  double normal_work = 0.0;          // work of the elastic normal force on the slave side
  double damping_dissipation = 0.0;  // >= 0
  double friction_dissipation = 0.0; // >= 0, the slip return
  double stored = 0.0;               // elastic energy of the normal and stick springs now
};

class RigidWall : public solver::Interaction {
 public:
  // points: the body's points; candidates: indices into them (empty = all;
  // SPH bodies always use all, since their storage is re-sorted).
  RigidWall(std::shared_ptr<PointSet> points, std::vector<int64_t> candidates, ContactLaw law);
  std::vector<const solver::Body*> bodies() const override { return {points_->body()}; }
  void advance(const solver::StepContext& ctx) override;

  std::array<double, 3> velocity{0, 0, 0};      // m/s, prescribed
  std::array<double, 3> force{0, 0, 0};         // N, of the points on the wall (last step)
  std::array<double, 3> displacement{0, 0, 0};  // m, since creation
  int n_contacts = 0;
  ContactEnergy energy;
  std::vector<double> normal_force;  // N, per candidate (FE walls only)
  std::vector<double> penetration;   // m, per candidate (FE walls only)
  ContactLaw& contact() { return c_; }
  const ContactLaw& contact() const { return c_; }
  const std::vector<int64_t>& candidates() const { return cand_; }
  int dim = 3;  // 2: plane strain, z ignored by the box

 protected:
  // g(x) > 0 inside: penetration and outward normal of a point at x
  virtual bool gap(const double* x, double& g, double n[3]) const = 0;
  void run(const solver::StepContext& ctx);
  std::shared_ptr<PointSet> points_;
  std::vector<int64_t> cand_;
  ContactLaw c_;
  int slot_;  // history: tangential springs (3 per point)
};

class RigidPlane : public RigidWall {
 public:
  // point: a point on the plane (m); normal: pointing into the points' side.
  RigidPlane(std::shared_ptr<PointSet> points, std::vector<int64_t> candidates,
             std::array<double, 3> point, std::array<double, 3> normal, ContactLaw law);
  std::string name() const override { return "rigid_plane"; }
  void apply(const solver::StepContext& ctx) override { run(ctx); }
  std::array<double, 3> point() const;
  std::array<double, 3> normal() const { return n_; }

 protected:
  bool gap(const double* x, double& g, double n[3]) const override;

 private:
  std::array<double, 3> p0_, n_, q_{};
};

class RigidBox : public RigidWall {
 public:
  // Axis-aligned box obstacle: points are kept outside it.
  RigidBox(std::shared_ptr<PointSet> points, std::vector<int64_t> candidates,
           std::array<double, 3> lower, std::array<double, 3> upper, ContactLaw law);
  std::string name() const override { return "rigid_box"; }
  void apply(const solver::StepContext& ctx) override { run(ctx); }
  std::array<double, 3> lower() const;
  std::array<double, 3> upper() const;

 protected:
  bool gap(const double* x, double& g, double n[3]) const override;

 private:
  std::array<double, 3> lo0_, hi0_, lo_{}, hi_{};
};

}  // namespace snowtire::contact
