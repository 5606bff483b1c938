#include "snowtire/fem/rigid_surface.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace snowtire::fem {

RigidSurface::RigidSurface(std::vector<double> nodes, std::vector<int64_t> quads, std::string name)
    : x(std::move(nodes)), n_(x.size() / 3), quads_(std::move(quads)), name_(std::move(name)) {
  if (x.size() % 3 != 0 || n_ == 0) throw std::invalid_argument("rigid surface nodes must be N x 3, N > 0");
  if (quads_.empty() || quads_.size() % 4 != 0) throw std::invalid_argument("rigid surface quads must be F x 4, F > 0");
  for (double c : x)
    if (!std::isfinite(c)) throw std::invalid_argument("rigid surface nodes must be finite");
  for (std::size_t k = 0; k < quads_.size(); ++k)
    if (quads_[k] < 0 || quads_[k] >= static_cast<int64_t>(n_)) {
      std::ostringstream os;
      os << "rigid surface quad " << k / 4 << " refers to node " << quads_[k] << " (surface has " << n_ << " nodes)";
      throw std::invalid_argument(os.str());
    }
  x0 = x;
  v.assign(3 * n_, 0.0);
  f.assign(3 * n_, 0.0);
  mass.assign(n_, std::numeric_limits<double>::infinity());
}

void RigidSurface::set_velocity(std::array<double, 3> vel) {
  for (double c : vel)
    if (!std::isfinite(c)) throw std::invalid_argument("rigid surface velocity must be finite");
  vel_ = vel;
  for (std::size_t i = 0; i < n_; ++i)
    for (int d = 0; d < 3; ++d) v[3 * i + d] = vel_[d];
}

void RigidSurface::compute_forces(double, double) { std::fill(f.begin(), f.end(), 0.0); }

void RigidSurface::integrate(double, double dt) {
  double F[3] = {0, 0, 0}, M[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n_; ++i) {
    const double* fi = &f[3 * i];
    const double r[3] = {x[3 * i] - reference[0], x[3 * i + 1] - reference[1], x[3 * i + 2] - reference[2]};
    for (int d = 0; d < 3; ++d) F[d] += fi[d];
    M[0] += r[1] * fi[2] - r[2] * fi[1];
    M[1] += r[2] * fi[0] - r[0] * fi[2];
    M[2] += r[0] * fi[1] - r[1] * fi[0];
  }
  force = {F[0], F[1], F[2]};
  moment = {M[0], M[1], M[2]};
  for (std::size_t i = 0; i < n_; ++i)
    for (int d = 0; d < 3; ++d) x[3 * i + d] += vel_[d] * dt;
  for (int d = 0; d < 3; ++d) {
    displacement[d] += vel_[d] * dt;
    reference[d] += vel_[d] * dt;
  }
}

}  // namespace snowtire::fem
