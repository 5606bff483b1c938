#include "snowtire/contact/walls.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace snowtire::contact {

RigidWall::RigidWall(std::shared_ptr<PointSet> points, std::vector<int64_t> candidates, ContactLaw law)
    : points_(std::move(points)), cand_(std::move(candidates)), c_(law) {
  if (!points_) throw std::invalid_argument("a wall needs a body");
  if (!(c_.stiffness_scale > 0.0)) throw std::invalid_argument("contact stiffness_scale must be > 0");
  if (!(c_.mu_static >= 0.0) || !(c_.mu_kinetic >= 0.0)) throw std::invalid_argument("friction coefficients must be >= 0");
  const auto n = static_cast<int64_t>(points_->view().n);
  if (!cand_.empty() && points_->kind() == "sph")
    throw std::invalid_argument("SPH walls act on every particle (storage is re-sorted): give no candidates");
  for (const int64_t i : cand_)
    if (i < 0 || i >= n) {
      std::ostringstream os;
      os << "contact node " << i << " out of range (body has " << n << " points)";
      throw std::invalid_argument(os.str());
    }
  if (!cand_.empty()) {
    normal_force.assign(cand_.size(), 0.0);
    penetration.assign(cand_.size(), 0.0);
  }
  slot_ = points_->add_history(3);
}

void RigidWall::advance(const solver::StepContext& ctx) {
  for (int d = 0; d < 3; ++d) displacement[d] += velocity[d] * ctx.dt;
}

void RigidWall::run(const solver::StepContext& ctx) {
  const PointView pv = points_->view();
  double* spring = points_->history(slot_);
  const solver::SideStep& s = ctx.side[0];
  const bool all = cand_.empty();
  const auto n = static_cast<std::int64_t>(all ? pv.n : cand_.size());
  double F0 = 0, F1 = 0, F2 = 0, wn = 0, wd = 0, wf = 0, st = 0;
  int nc = 0;
  const bool record = !normal_force.empty();
#pragma omp parallel for reduction(+ : F0, F1, F2, nc, wn, wd, wf, st) if (n >= 4096)
  for (std::int64_t k = 0; k < n; ++k) {
    const std::int64_t i = all ? k : cand_[k];
    if (pv.motion && pv.motion[i] != 0) continue;
    double g, nrm[3];
    double* u = &spring[3 * i];
    if (!gap(&pv.x[3 * i], g, nrm)) {
      u[0] = u[1] = u[2] = 0.0;
      if (record) { normal_force[k] = 0.0; penetration[k] = 0.0; }
      continue;
    }
    const double* v = &pv.v[3 * i];
    const double vrel[3] = {v[0] - velocity[0], v[1] - velocity[1], v[2] - velocity[2]};
    const double m = pv.m[i];
    double f[3];
    ResponseEnergy e;
    penalty_response(c_, m, s.dt, s.dt_kick, nrm, g, vrel, u, f, &e);
    double* acc = &pv.f[3 * i];
    for (int d = 0; d < 3; ++d) acc[d] += s.weight * (pv.per_mass ? f[d] / m : f[d]);
    if (record) { normal_force[k] = e.fn; penetration[k] = g; }
    F0 -= f[0]; F1 -= f[1]; F2 -= f[2];
    wn += e.normal_power * ctx.dt;
    wd += e.damping_power * ctx.dt;
    wf += e.friction_dissipated;
    st += e.stored;
    if (e.fn > 0.0) ++nc;
  }
  force = {F0, F1, F2};
  n_contacts = nc;
  energy.normal_work += wn;
  energy.damping_dissipation += wd;
  energy.friction_dissipation += wf;
  energy.stored = st;
}

RigidPlane::RigidPlane(std::shared_ptr<PointSet> points, std::vector<int64_t> candidates,
                       std::array<double, 3> point, std::array<double, 3> normal, ContactLaw law)
    : RigidWall(std::move(points), std::move(candidates), law), p0_(point) {
  const double nn = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!(nn > 0.0) || !std::isfinite(nn)) throw std::invalid_argument("plane normal must be a non-zero finite vector");
  for (int d = 0; d < 3; ++d) n_[d] = normal[d] / nn;
}

std::array<double, 3> RigidPlane::point() const {
  return {p0_[0] + displacement[0], p0_[1] + displacement[1], p0_[2] + displacement[2]};
}

bool RigidPlane::gap(const double* x, double& g, double n[3]) const {
  const auto q = point();
  const double dist = (x[0] - q[0]) * n_[0] + (x[1] - q[1]) * n_[1] + (x[2] - q[2]) * n_[2];
  g = c_.contact_distance - dist;
  n[0] = n_[0]; n[1] = n_[1]; n[2] = n_[2];
  return g > 0.0;
}

RigidBox::RigidBox(std::shared_ptr<PointSet> points, std::vector<int64_t> candidates,
                   std::array<double, 3> lower, std::array<double, 3> upper, ContactLaw law)
    : RigidWall(std::move(points), std::move(candidates), law), lo0_(lower), hi0_(upper) {
  for (int d = 0; d < 3; ++d)
    if (!(upper[d] > lower[d])) throw std::invalid_argument("box upper corner must exceed lower corner in every axis");
}

std::array<double, 3> RigidBox::lower() const {
  return {lo0_[0] + displacement[0], lo0_[1] + displacement[1], lo0_[2] + displacement[2]};
}
std::array<double, 3> RigidBox::upper() const {
  return {hi0_[0] + displacement[0], hi0_[1] + displacement[1], hi0_[2] + displacement[2]};
}

bool RigidBox::gap(const double* x, double& g, double n[3]) const {
  // penetration through each face of the box inflated by r_c; push out
  // through the face of least penetration
  const auto lo = lower(), hi = upper();
  const double rc = c_.contact_distance;
  double best = 1e300;
  int axis = -1, side = 0;
  for (int d = 0; d < dim; ++d) {  // plane strain: z ignored
    const double below = x[d] - (lo[d] - rc);  // > 0 when past the lower face
    const double above = (hi[d] + rc) - x[d];
    if (below <= 0.0 || above <= 0.0) return false;
    if (below < best) { best = below; axis = d; side = -1; }
    if (above < best) { best = above; axis = d; side = +1; }
  }
  if (axis < 0) return false;
  n[0] = n[1] = n[2] = 0.0;
  n[axis] = side;
  g = best;
  return true;
}

}  // namespace snowtire::contact
