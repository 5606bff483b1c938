// Penalty contact law with Coulomb friction, shared by every contact in the
// code (rigid walls and planes, node-to-surface).  One stiffness convention,
// LS-DYNA's SOFT = 1 (mass / time-step) rule:
//   k = stiffness_scale * 1/2 * min(m_s / dt_s^2, m_m / dt_m^2)
// with m_s, dt_s the slave point's mass and step and m_m, dt_m the master's
// (a rigid master has m_m = inf).  Each side receives the pair force at its
// own step, so the bound must hold for both (../shared/NUMERICS.md, Contact).
// LS-DYNA's default SOFSCL is 0.1; the rigid walls default to 0.2 (the value
// their validations ran at, k = 0.1 m / dt^2).
//
// Normal force: F_n = k g - c dg/dt (>= 0), g the penetration,
//   c = 2 damping_ratio sqrt(k m), m the slave mass.
// Friction (LS-DYNA style): an elastic tangential stick spring per point,
//   F_t = -k u_t - c v_t,  u_t the accumulated tangential slip while in contact,
// scaled back to mu F_n (and u_t with it) when it exceeds the Coulomb limit,
//   mu = mu_k + (mu_s - mu_k) exp(-decay |v_t|).
// The energy the slip return removes is the frictional dissipation (>= 0).
#pragma once
#include <cmath>

namespace snowtire::contact {

struct ContactLaw {
  double contact_distance = 0.0;   // m, r_c: SPH usually half the spacing, FE 0
  double stiffness_scale = 0.2;    // k = scale * 1/2 * m / dt^2 (walls: 0.2)
  double damping_ratio = 0.3;      // fraction of critical, normal direction
  double mu_static = 0.0;
  double mu_kinetic = 0.0;
  double decay = 0.0;              // s/m, LS-DYNA DC
};

// The SOFT = 1 stiffness (N/m) of a point of mass m at step dt against a rigid master.
inline double mass_rule_stiffness(double scale, double m, double dt) {
  return (scale * 0.5) * m / (dt * dt);
}

// Energy bookkeeping of one response (J): the caller multiplies rates by dt.
struct ResponseEnergy {
  double normal_power = 0.0;     // W, elastic normal force . relative velocity (on the slave)
  double damping_power = 0.0;    // W, >= 0, dissipated by the normal and tangential dampers
  double friction_dissipated = 0.0;  // J, >= 0, removed by this step's slip return
  double stored = 0.0;           // J, 1/2 k g^2 + 1/2 k |u|^2 now
  double fn = 0.0;               // N, normal force magnitude
};

// Force (N) on a point of mass m penetrating a surface by g > 0 along the
// unit normal n (pointing out of the surface), moving at vrel relative to it;
// k the stiffness (N/m); u (3) the point's tangential spring, updated in place.
inline void penalty_force(const ContactLaw& c, double k, double m, double dt_kick,
                          const double n[3], double g, const double vrel[3], double* u,
                          double f[3], ResponseEnergy* e = nullptr) {
  const double vn = vrel[0] * n[0] + vrel[1] * n[1] + vrel[2] * n[2];  // > 0: separating
  const double cdamp = 2.0 * c.damping_ratio * std::sqrt(k * m);
  const double fel = k * g;
  double fn = fel - cdamp * vn;
  if (fn < 0.0) fn = 0.0;
  const double vt[3] = {vrel[0] - vn * n[0], vrel[1] - vn * n[1], vrel[2] - vn * n[2]};
  double ft[3] = {0.0, 0.0, 0.0};
  double slip_energy = 0.0, tdamp = 0.0;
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
      double du2 = 0.0;
      for (int d = 0; d < 3; ++d) {
        ft[d] *= s;
        const double unew = -ft[d] / k;
        du2 += (u[d] - unew) * (u[d] - unew);
        u[d] = unew;
      }
      slip_energy = flim * std::sqrt(du2);
    } else if (e) {
      tdamp = cdamp * vtm * vtm;
    }
  }
  for (int d = 0; d < 3; ++d) f[d] = fn * n[d] + ft[d];
  if (e) {
    e->fn = fn;
    e->normal_power = fn > 0.0 ? fel * vn : 0.0;
    e->damping_power = (fn > 0.0 ? -(fn - fel) * vn : fel * std::max(vn, 0.0)) + tdamp;
    e->friction_dissipated = slip_energy;
    e->stored = 0.5 * k * g * g + 0.5 * k * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  }
}

// The old entry point: SOFT = 1 stiffness against a rigid surface at step dt.
inline void penalty_response(const ContactLaw& c, double m, double dt, double dt_kick,
                             const double n[3], double g, const double vrel[3], double* u,
                             double f[3], ResponseEnergy* e = nullptr) {
  penalty_force(c, mass_rule_stiffness(c.stiffness_scale, m, dt), m, dt_kick, n, g, vrel, u, f, e);
}

}  // namespace snowtire::contact
