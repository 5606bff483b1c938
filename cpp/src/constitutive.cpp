#include "snowtire/sph/constitutive.hpp"

#include <cmath>
#include <stdexcept>

#include "snowtire/core/sym3.hpp"

namespace snowtire::sph {

LinearElastic::LinearElastic(double E, double nu) {
  if (!(E > 0.0)) throw std::invalid_argument("youngs_modulus must be > 0");
  if (!(nu > -1.0 && nu < 0.5)) throw std::invalid_argument("poisson_ratio must be in (-1, 0.5)");
  K_ = E / (3.0 * (1.0 - 2.0 * nu));
  G_ = E / (2.0 * (1.0 + nu));
}

bool LinearElastic::update(double sig[6], const double de[6], double*, double&,
                           const UpdateContext&) const {
  const double dv = de[XX] + de[YY] + de[ZZ];
  const double lam = K_ * dv - 2.0 * G_ * dv / 3.0;
  sig[XX] += lam + 2.0 * G_ * de[XX];
  sig[YY] += lam + 2.0 * G_ * de[YY];
  sig[ZZ] += lam + 2.0 * G_ * de[ZZ];
  sig[XY] += 2.0 * G_ * de[XY];
  sig[YZ] += 2.0 * G_ * de[YZ];
  sig[ZX] += 2.0 * G_ * de[ZX];
  return false;
}

void drucker_prager_constants(double phi, double c, ConeMatching m, double& alpha, double& k) {
  const double s = std::sin(phi), co = std::cos(phi), t = std::tan(phi);
  switch (m) {
    case ConeMatching::Compression:
      alpha = 2.0 * s / (std::sqrt(3.0) * (3.0 - s));
      k = 6.0 * c * co / (std::sqrt(3.0) * (3.0 - s));
      break;
    case ConeMatching::Extension:
      alpha = 2.0 * s / (std::sqrt(3.0) * (3.0 + s));
      k = 6.0 * c * co / (std::sqrt(3.0) * (3.0 + s));
      break;
    case ConeMatching::PlaneStrain: {
      const double d = std::sqrt(9.0 + 12.0 * t * t);
      alpha = t / d;
      k = 3.0 * c / d;
      break;
    }
  }
}

DruckerPrager::DruckerPrager(double E, double nu, double phi, double c, double psi,
                             ConeMatching m)
    : LinearElastic(E, nu) {
  if (!(phi > 0.0 && phi < 0.5 * M_PI)) throw std::invalid_argument("friction_angle must be in (0, 90) deg");
  if (!(c >= 0.0)) throw std::invalid_argument("cohesion must be >= 0");
  if (!(psi >= 0.0 && psi <= phi)) throw std::invalid_argument("dilatancy_angle must be in [0, friction_angle]");
  drucker_prager_constants(phi, c, m, alpha_, k_);
  double kpsi;
  drucker_prager_constants(psi, 0.0, m, alpha_psi_, kpsi);
}

double DruckerPrager::yield_function(const double sig[6], const double*,
                                     const UpdateContext&) const {
  double s[6];
  const double mean = deviator(sig, s);
  return std::sqrt(j2_of_deviator(s)) + alpha_ * 3.0 * mean - k_;
}

bool DruckerPrager::update(double sig[6], const double de[6], double* q, double& eps_p,
                           const UpdateContext& ctx) const {
  LinearElastic::update(sig, de, q, eps_p, ctx);  // elastic predictor
  double s[6];
  const double mean = deviator(sig, s);
  double I1 = 3.0 * mean;
  const double sqrtJ2 = std::sqrt(j2_of_deviator(s));
  const double f = sqrtJ2 + alpha_ * I1 - k_;
  if (f <= 0.0) return false;

  // Cone return: d(eps_p) = dl (s / (2 sqrtJ2) + alpha_psi I)
  //   => s' = s (1 - G dl / sqrtJ2),  I1' = I1 - 9 K alpha_psi dl
  const double dl = f / (G_ + 9.0 * K_ * alpha_ * alpha_psi_);
  const double sqrtJ2_new = sqrtJ2 - G_ * dl;
  const double I1_new = I1 - 9.0 * K_ * alpha_psi_ * dl;
  const double I1_apex = k_ / alpha_;
  double scale, I1_out;
  if (sqrtJ2_new > 0.0 && I1_new <= I1_apex) {
    scale = sqrtJ2_new / sqrtJ2;
    I1_out = I1_new;
    eps_p += dl * std::sqrt(2.0 / 3.0 * (0.5 + 3.0 * alpha_psi_ * alpha_psi_));
  } else {
    // Apex (tension cut-off): the trial state lies beyond the cone's normal
    // at its apex; the only admissible stress is the apex itself.
    scale = 0.0;
    I1_out = I1_apex;
    // plastic strain = elastic strain removed: s/(2G) + (I1 - I1_apex)/(9K) I
    const double dv = (I1 - I1_apex) / (9.0 * K_);
    eps_p += std::sqrt(2.0 / 3.0 * (2.0 * sqrtJ2 * sqrtJ2 / (4.0 * G_ * G_) + 3.0 * dv * dv));
  }
  const double m_out = I1_out / 3.0;
  sig[XX] = s[XX] * scale + m_out;
  sig[YY] = s[YY] * scale + m_out;
  sig[ZZ] = s[ZZ] * scale + m_out;
  sig[XY] = s[XY] * scale;
  sig[YZ] = s[YZ] * scale;
  sig[ZX] = s[ZX] * scale;
  return true;
}

}  // namespace snowtire::sph
