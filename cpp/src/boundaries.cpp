#include "snowtire/sph/boundaries.hpp"

#include <cmath>
#include <stdexcept>

namespace snowtire::sph {

void RigidWall::advance(double, double dt) {
  for (int d = 0; d < 3; ++d) displacement[d] += velocity[d] * dt;
}

void RigidWall::respond(std::size_t i, const double n[3], double g, const double vrel[3],
                        double dt, double dt_kick, double f[3]) {
  ParticleStore& p = body_->particles();
  const double m = p.mass[i];
  solver::penalty_response(c_, m, dt, dt_kick, n, g, vrel, &p.aux[slot_][3 * i], f);
  for (int d = 0; d < 3; ++d) p.a[3 * i + d] += f[d] / m;
}

void RigidWall::release(std::size_t i) {
  double* u = &body_->particles().aux[slot_][3 * i];
  u[0] = u[1] = u[2] = 0.0;
}

RigidPlane::RigidPlane(std::shared_ptr<SPHBody> body, std::array<double, 3> point,
                       std::array<double, 3> normal, WallContact contact)
    : RigidWall(std::move(body), contact), p0_(point) {
  const double nn = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!(nn > 0.0) || !std::isfinite(nn)) throw std::invalid_argument("plane normal must be a non-zero finite vector");
  for (int d = 0; d < 3; ++d) n_[d] = normal[d] / nn;
}

std::array<double, 3> RigidPlane::point() const {
  return {p0_[0] + displacement[0], p0_[1] + displacement[1], p0_[2] + displacement[2]};
}

void RigidPlane::apply(double, double dt, double dt_kick) {
  ParticleStore& p = body_->particles();
  const auto q = point();
  double F0 = 0, F1 = 0, F2 = 0;
  int nc = 0;
  const double rc = c_.contact_distance;
  const double nrm[3] = {n_[0], n_[1], n_[2]};
#pragma omp parallel for reduction(+ : F0, F1, F2, nc) if (p.n >= 4096)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p.n); ++i) {
    if (p.motion[i] != Free) continue;
    const double* x = &p.x[3 * i];
    const double dist = (x[0] - q[0]) * nrm[0] + (x[1] - q[1]) * nrm[1] + (x[2] - q[2]) * nrm[2];
    const double g = rc - dist;
    if (g <= 0.0) { release(i); continue; }
    const double* v = &p.v[3 * i];
    const double vrel[3] = {v[0] - velocity[0], v[1] - velocity[1], v[2] - velocity[2]};
    double f[3];
    respond(i, nrm, g, vrel, dt, dt_kick, f);
    F0 -= f[0]; F1 -= f[1]; F2 -= f[2];
    ++nc;
  }
  force = {F0, F1, F2};
  n_contacts = nc;
}

RigidBox::RigidBox(std::shared_ptr<SPHBody> body, std::array<double, 3> lower,
                   std::array<double, 3> upper, WallContact contact)
    : RigidWall(std::move(body), contact), lo0_(lower), hi0_(upper) {
  for (int d = 0; d < 3; ++d)
    if (!(upper[d] > lower[d])) throw std::invalid_argument("box upper corner must exceed lower corner in every axis");
}

std::array<double, 3> RigidBox::lower() const {
  return {lo0_[0] + displacement[0], lo0_[1] + displacement[1], lo0_[2] + displacement[2]};
}
std::array<double, 3> RigidBox::upper() const {
  return {hi0_[0] + displacement[0], hi0_[1] + displacement[1], hi0_[2] + displacement[2]};
}

void RigidBox::apply(double, double dt, double dt_kick) {
  ParticleStore& p = body_->particles();
  const auto lo = lower(), hi = upper();
  const double rc = c_.contact_distance;
  const int dim = body_->params().dim;
  double F0 = 0, F1 = 0, F2 = 0;
  int nc = 0;
#pragma omp parallel for reduction(+ : F0, F1, F2, nc) if (p.n >= 4096)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p.n); ++i) {
    if (p.motion[i] != Free) continue;
    const double* x = &p.x[3 * i];
    // penetration through each face of the box inflated by rc; push out
    // through the face of least penetration
    double best = 1e300;
    int axis = -1, side = 0;
    bool inside = true;
    for (int d = 0; d < dim && inside; ++d) {  // plane strain: z ignored
      const double below = x[d] - (lo[d] - rc);  // > 0 when past the lower face
      const double above = (hi[d] + rc) - x[d];
      if (below <= 0.0 || above <= 0.0) { inside = false; break; }
      if (below < best) { best = below; axis = d; side = -1; }
      if (above < best) { best = above; axis = d; side = +1; }
    }
    if (!inside || axis < 0) { release(i); continue; }
    double nrm[3] = {0, 0, 0};
    nrm[axis] = side;
    const double* v = &p.v[3 * i];
    const double vrel[3] = {v[0] - velocity[0], v[1] - velocity[1], v[2] - velocity[2]};
    double f[3];
    respond(i, nrm, best, vrel, dt, dt_kick, f);
    F0 -= f[0]; F1 -= f[1]; F2 -= f[2];
    ++nc;
  }
  force = {F0, F1, F2};
  n_contacts = nc;
}

}  // namespace snowtire::sph
