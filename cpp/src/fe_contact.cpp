#include "snowtire/fem/fe_contact.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace snowtire::fem {

FEPlaneContact::FEPlaneContact(std::shared_ptr<FEBody> body, std::vector<int64_t> nodes,
                               std::array<double, 3> point, std::array<double, 3> normal,
                               solver::ContactLaw contact_law)
    : law(contact_law), body_(std::move(body)), nodes_(std::move(nodes)), p0_(point) {
  if (!body_) throw std::invalid_argument("plate contact needs an FE body");
  const double nn = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!(nn > 0.0) || !std::isfinite(nn)) throw std::invalid_argument("plate normal must be a non-zero finite vector");
  for (int d = 0; d < 3; ++d) n_[d] = normal[d] / nn;
  if (!(law.stiffness_scale > 0.0)) throw std::invalid_argument("contact stiffness_scale must be > 0");
  if (!(law.mu_static >= 0.0) || !(law.mu_kinetic >= 0.0)) throw std::invalid_argument("friction coefficients must be >= 0");
  const auto n = static_cast<int64_t>(body_->n_nodes());
  if (nodes_.empty())
    for (int64_t i = 0; i < n; ++i) nodes_.push_back(i);
  for (const int64_t i : nodes_)
    if (i < 0 || i >= n) {
      std::ostringstream os;
      os << "contact node " << i << " out of range (mesh has " << n << " nodes)";
      throw std::invalid_argument(os.str());
    }
  normal_force.assign(nodes_.size(), 0.0);
  penetration.assign(nodes_.size(), 0.0);
  spring_.assign(3 * nodes_.size(), 0.0);
}

std::array<double, 3> FEPlaneContact::point() const {
  return {p0_[0] + displacement[0], p0_[1] + displacement[1], p0_[2] + displacement[2]};
}

void FEPlaneContact::apply(double, double dt, double dt_kick) {
  FEBody& b = *body_;
  const auto q = point();
  const double nrm[3] = {n_[0], n_[1], n_[2]};
  double F[3] = {0, 0, 0};
  int nc = 0;
  for (std::size_t k = 0; k < nodes_.size(); ++k) {
    const int64_t i = nodes_[k];
    const double* x = &b.x[3 * i];
    const double dist = (x[0] - q[0]) * nrm[0] + (x[1] - q[1]) * nrm[1] + (x[2] - q[2]) * nrm[2];
    const double g = law.contact_distance - dist;
    double* u = &spring_[3 * k];
    if (g <= 0.0) {
      u[0] = u[1] = u[2] = 0.0;
      normal_force[k] = 0.0;
      penetration[k] = 0.0;
      continue;
    }
    const double* v = &b.v[3 * i];
    const double vrel[3] = {v[0] - velocity[0], v[1] - velocity[1], v[2] - velocity[2]};
    double f[3];
    solver::penalty_response(law, b.mass[i], dt, dt_kick, nrm, g, vrel, u, f);
    const double fn = f[0] * nrm[0] + f[1] * nrm[1] + f[2] * nrm[2];
    normal_force[k] = fn;
    penetration[k] = g;
    if (fn > 0.0) ++nc;
    for (int d = 0; d < 3; ++d) {
      b.f[3 * i + d] += f[d];
      F[d] -= f[d];
    }
  }
  force = {F[0], F[1], F[2]};
  n_contacts = nc;
}

void FEPlaneContact::advance(double, double dt) {
  for (int d = 0; d < 3; ++d) displacement[d] += velocity[d] * dt;
}

}  // namespace snowtire::fem
