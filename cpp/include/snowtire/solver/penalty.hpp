// Penalty contact with Coulomb friction against a rigid surface, shared by
// the SPH walls and the FE-node plates.
//
// Normal force: F_n = k g - c dg/dt (>= 0), g the penetration,
//   k = stiffness_scale * m / dt^2   (LS-DYNA SOFT=1 form, SOFSCL-like scale)
//   c = 2 damping_ratio sqrt(k m)
// Friction (LS-DYNA style): an elastic tangential stick spring per point,
//   F_t = -k u_t - c v_t,  u_t the accumulated tangential slip while in contact,
// scaled back to mu F_n (and u_t with it) when it exceeds the Coulomb limit,
//   mu = mu_k + (mu_s - mu_k) exp(-decay |v_t|).
#pragma once
#include <cmath>

namespace snowtire::solver {

struct ContactLaw {
  double contact_distance = 0.0;   // m, r_c: SPH usually half the spacing, FE 0
  double stiffness_scale = 0.1;    // k = scale * m / dt^2
  double damping_ratio = 0.3;      // fraction of critical, normal direction
  double mu_static = 0.0;
  double mu_kinetic = 0.0;
  double decay = 0.0;              // s/m, LS-DYNA DC
};

// Force (N) on a point of mass m (kg) penetrating a rigid surface by g > 0
// along the unit normal n (pointing out of the surface), moving at vrel
// relative to it; u (3) is the point's tangential spring, updated in place.
inline void penalty_response(const ContactLaw& c, double m, double dt, double dt_kick,
                             const double n[3], double g, const double vrel[3], double* u,
                             double f[3]) {
  const double k = c.stiffness_scale * m / (dt * dt);
  const double vn = vrel[0] * n[0] + vrel[1] * n[1] + vrel[2] * n[2];  // > 0: separating
  const double cdamp = 2.0 * c.damping_ratio * std::sqrt(k * m);
  double fn = k * g - cdamp * vn;
  if (fn < 0.0) fn = 0.0;
  const double vt[3] = {vrel[0] - vn * n[0], vrel[1] - vn * n[1], vrel[2] - vn * n[2]};
  double ft[3] = {0.0, 0.0, 0.0};
  if (c.mu_static > 0.0 || c.mu_kinetic > 0.0) {
    // keep the spring in the current tangent plane, then add this step's slip
    const double un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    for (int d = 0; d < 3; ++d) u[d] += vt[d] * dt_kick - un * n[d];
    double ftm2 = 0.0;
    for (int d = 0; d < 3; ++d) { ft[d] = -k * u[d] - cdamp * vt[d]; ftm2 += ft[d] * ft[d]; }
    const double vtm = std::sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
    const double mu = c.mu_kinetic + (c.mu_static - c.mu_kinetic) * std::exp(-c.decay * vtm);
    const double flim = mu * fn, ftm = std::sqrt(ftm2);
    if (ftm > flim) {  // sliding: Coulomb limit, the spring follows
      const double s = ftm > 0.0 ? flim / ftm : 0.0;
      for (int d = 0; d < 3; ++d) { ft[d] *= s; u[d] = -ft[d] / k; }
    }
  }
  for (int d = 0; d < 3; ++d) f[d] = fn * n[d] + ft[d];
}

}  // namespace snowtire::solver
