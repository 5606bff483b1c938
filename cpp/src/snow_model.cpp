// Snow: the Drucker-Prager baseline plus switchable mechanism terms.
// Forms, parameters and sources: constitutive.hpp (SnowMechanisms) and
// docs/theory.md section 19.  With every term off, update() runs the
// arithmetic of DruckerPrager::update (tested to round-off).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "snowtire/core/sym3.hpp"
#include "snowtire/sph/constitutive.hpp"

namespace snowtire::sph {

namespace {
constexpr double kBolton = 0.8;        // phi_peak - phi_crit = 0.8 psi_peak (Bolton 1986)
constexpr double kFactorFloor = 0.1;   // rate/temperature factors never below 10 %
constexpr double kRateFloor = 1e-3;    // quasi-static floor of the rate, x rate_ref
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxIter = 60;
constexpr int kMaxCorner = 50;
void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(what);
}
}  // namespace

SnowModel::SnowModel(double E, double nu, double phi, double c, double psi, ConeMatching m,
                     const SnowMechanisms& mech)
    : mech_(mech), E_(E), nu_(nu), phi_(phi), c_(c), psi_(psi), matching_(m) {
  require(E > 0.0, "youngs_modulus must be > 0");
  require(nu > -1.0 && nu < 0.5, "poisson_ratio must be in (-1, 0.5)");
  require(phi > 0.0 && phi < 0.5 * M_PI, "friction_angle must be in (0, 90) deg");
  require(c >= 0.0, "cohesion must be >= 0");
  require(psi >= 0.0 && psi <= phi, "dilatancy_angle must be in [0, friction_angle]");
  const SnowMechanisms& s = mech_;
  require(s.cap_max_compaction >= 0.0 && s.cap_max_compaction < 1.0,
          "densification: cap_max_compaction must be in [0, 1)");
  require(s.cap_pressure > 0.0, "densification: cap_pressure must be > 0 Pa");
  require(s.rate_coefficient >= 0.0, "rate_dependence: rate_coefficient must be >= 0");
  require(s.rate_reference > 0.0, "rate_dependence: rate_reference must be > 0 1/s");
  require(s.peak_friction_increase >= 0.0 && phi + s.peak_friction_increase < 0.5 * M_PI,
          "interlocking: peak_friction_increase must be >= 0 with friction + increase < 90 deg");
  require(s.peak_plastic_strain > 0.0, "interlocking: peak_plastic_strain must be > 0");
  require(s.peak_cohesion_increase >= 0.0,
          "cohesion_softening: peak_cohesion_increase must be >= 0 Pa");
  require(s.softening_plastic_strain > 0.0,
          "cohesion_softening: softening_plastic_strain must be > 0");
  require(s.envelope_curvature >= 0.0 && s.envelope_curvature < 1.0,
          "curved_envelope: envelope_curvature must be in [0, 1)");
  require(s.envelope_reference_pressure > 0.0,
          "curved_envelope: envelope_reference_pressure must be > 0 Pa");
  require(s.modulus_density_exponent >= 0.0,
          "density_modulus: modulus_density_exponent must be >= 0");
  require(s.density_reference > 0.0, "density_modulus: density_reference must be > 0 kg/m^3");
  require(std::isfinite(s.modulus_temperature_coefficient) &&
              std::isfinite(s.strength_temperature_coefficient) &&
              std::isfinite(s.temperature_reference),
          "temperature: coefficients and reference must be finite");
  // the same arithmetic as LinearElastic / DruckerPrager (round-off identity)
  K_ = E / (3.0 * (1.0 - 2.0 * nu));
  G_ = E / (2.0 * (1.0 + nu));
  drucker_prager_constants(phi, c, m, alpha0_, k0_);
  double kpsi;
  drucker_prager_constants(psi, 0.0, m, alpha_psi0_, kpsi);
  stiffness_varies_ = s.modulus_density_exponent != 0.0 || s.modulus_temperature_coefficient != 0.0;
  cone_varies_ = s.peak_friction_increase != 0.0 || s.peak_cohesion_increase != 0.0;
  has_cap_ = s.cap_max_compaction > 0.0;
}

void SnowModel::elastic_moduli(const double*, const UpdateContext& ctx, double& K,
                               double& G) const {
  if (!stiffness_varies_) {
    K = K_;
    G = G_;
    return;
  }
  double f = 1.0;
  if (mech_.modulus_density_exponent != 0.0 && ctx.density > 0.0)
    f *= std::pow(ctx.density / mech_.density_reference, mech_.modulus_density_exponent);
  if (mech_.modulus_temperature_coefficient != 0.0 && std::isfinite(ctx.temperature))
    f *= std::max(kFactorFloor, 1.0 - mech_.modulus_temperature_coefficient *
                                          (ctx.temperature - mech_.temperature_reference));
  K = K_ * f;
  G = G_ * f;
}

double SnowModel::rate_factor(const UpdateContext& ctx) const {
  // rate < 0: unknown (no effect).  A known rate is clamped below at the
  // quasi-static floor kRateFloor x rate_ref (three decades below the
  // reference, the slowest lab tests), so a particle at rest and one creeping
  // very slowly get the same strength (continuous at rate 0).
  if (mech_.rate_coefficient == 0.0 || !(ctx.strain_rate >= 0.0)) return 1.0;
  const double rate = std::max(ctx.strain_rate, kRateFloor * mech_.rate_reference);
  return std::max(kFactorFloor,
                  1.0 + mech_.rate_coefficient * std::log(rate / mech_.rate_reference));
}

double SnowModel::cohesion_factor(const UpdateContext& ctx) const {
  if (mech_.strength_temperature_coefficient == 0.0 || !std::isfinite(ctx.temperature))
    return 1.0;
  return std::max(kFactorFloor, 1.0 - mech_.strength_temperature_coefficient *
                                          (ctx.temperature - mech_.temperature_reference));
}

void SnowModel::cone(double kappa, double& alpha, double& k, double& alpha_psi) const {
  if (!cone_varies_) {
    alpha = alpha0_;
    k = k0_;
    alpha_psi = alpha_psi0_;
    return;
  }
  double dphi = 0.0, c = c_;
  if (mech_.peak_friction_increase != 0.0) {
    const double t = kappa / mech_.peak_plastic_strain;
    dphi = mech_.peak_friction_increase * 2.0 * t / (1.0 + t * t);
  }
  if (mech_.peak_cohesion_increase != 0.0) {
    const double t = kappa / mech_.softening_plastic_strain;
    c += mech_.peak_cohesion_increase / (1.0 + t * t);
  }
  drucker_prager_constants(phi_ + dphi, c, matching_, alpha, k);
  double kpsi;
  drucker_prager_constants(std::min(psi_ + dphi / kBolton, 0.5 * M_PI - 1e-6), 0.0, matching_,
                           alpha_psi, kpsi);
}

double SnowModel::curve(double p) const {
  const double b = mech_.envelope_curvature;
  if (b == 0.0) return p;
  const double d = std::max(1.0 - b + b * p / mech_.envelope_reference_pressure, 0.05 * (1.0 - b));
  return p / d;
}

double SnowModel::curve_slope(double p) const {
  const double b = mech_.envelope_curvature;
  if (b == 0.0) return 1.0;
  const double d = 1.0 - b + b * p / mech_.envelope_reference_pressure;
  if (d <= 0.05 * (1.0 - b)) return 1.0 / (0.05 * (1.0 - b));
  return (1.0 - b) / (d * d);
}

double SnowModel::strength(double p, double kappa, const UpdateContext& ctx) const {
  double a, k, apsi;
  cone(kappa, a, k, apsi);
  return rate_factor(ctx) * (cohesion_factor(ctx) * k + 3.0 * a * curve(p));
}

double SnowModel::cap_pressure(double e_c) const {
  if (!has_cap_) return kInf;
  const double lam = mech_.cap_max_compaction;
  return mech_.cap_pressure * e_c / (lam - e_c);
}

double SnowModel::apex_pressure(double kappa, const UpdateContext& ctx) const {
  double a, k, apsi;
  cone(kappa, a, k, apsi);
  const double P = -cohesion_factor(ctx) * k / (3.0 * a);   // curve(p_apex) = P
  const double b = mech_.envelope_curvature;
  if (b == 0.0) return P;
  return P * (1.0 - b) / (1.0 - b * P / mech_.envelope_reference_pressure);
}

double SnowModel::yield_function(const double sig[6], const double* q,
                                 const UpdateContext& ctx) const {
  double s[6];
  const double mean = deviator(sig, s);
  const double p = -mean;
  const double kappa = q ? q[0] : 0.0, ec = q ? q[1] : 0.0;
  const double f_cone = std::sqrt(j2_of_deviator(s)) - strength(p, kappa, ctx);
  return has_cap_ ? std::max(f_cone, p - cap_pressure(ec)) : f_cone;
}

// Plastic multiplier dl of the cone return from the trial (sqrtJ2, p): the root
// of r(dl) = sqrtJ2 - G dl - Y(p + 3 K alpha_psi(kappa') dl, kappa'),
// kappa' = kappa + dl / sqrt(3).  The first iterate is the closed form of the
// linear cone (exact for the baseline); then Newton on a difference slope,
// safeguarded by bisection on [0, sqrtJ2 / G].  Returns -1 for the apex (the
// return would pass sqrt(J2) = 0).
double SnowModel::cone_return(double sj, double p, double kappa, double K, double G,
                              const UpdateContext& ctx, double& apsi_out) const {
  const double F = rate_factor(ctx), cT = cohesion_factor(ctx);
  auto resid = [&](double dl, double& apsi) {
    const double kap = kappa + dl / std::sqrt(3.0);
    double a, k;
    cone(kap, a, k, apsi);
    return sj - G * dl - F * (cT * k + 3.0 * a * curve(p + 3.0 * K * apsi * dl));
  };
  double a0, k0, apsi0;
  cone(kappa, a0, k0, apsi0);
  const double f0 = sj - F * (cT * k0 + 3.0 * a0 * curve(p));
  const double hi0 = sj / G;
  double apsi_hi;
  if (resid(hi0, apsi_hi) >= 0.0) return -1.0;
  // linear-cone closed form: exact when nothing depends on kappa or curves
  double dl = f0 / (G + 9.0 * K * F * a0 * curve_slope(p) * apsi0);
  double lo = 0.0, hi = hi0;
  const double tol = 1e-13 * std::max(sj, 1.0);
  double r = resid(dl, apsi_out);
  if (!cone_varies_ && mech_.envelope_curvature == 0.0) return dl;   // the baseline's arithmetic
  for (int it = 0; it < kMaxIter && std::abs(r) > tol; ++it) {
    if (r > 0.0) lo = std::max(lo, dl); else hi = std::min(hi, dl);
    const double h = 1e-7 * std::max(dl, 1e-9 * hi0);
    double apsi_h;
    const double d = (resid(dl + h, apsi_h) - r) / h;
    double next = d < 0.0 ? dl - r / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo <= 1e-16 * hi0) break;
    dl = next;
    r = resid(dl, apsi_out);
  }
  return dl;
}

bool SnowModel::update(double sig[6], const double de[6], double* q, double& eps_p,
                       const UpdateContext& ctx) const {
  double K, G;
  elastic_moduli(q, ctx, K, G);
  // elastic predictor (LinearElastic's arithmetic)
  {
    const double dv = de[XX] + de[YY] + de[ZZ];
    const double lam = K * dv - 2.0 * G * dv / 3.0;
    sig[XX] += lam + 2.0 * G * de[XX];
    sig[YY] += lam + 2.0 * G * de[YY];
    sig[ZZ] += lam + 2.0 * G * de[ZZ];
    sig[XY] += 2.0 * G * de[XY];
    sig[YZ] += 2.0 * G * de[YZ];
    sig[ZX] += 2.0 * G * de[ZX];
  }
  double kappa = q ? q[0] : 0.0, ec = q ? q[1] : 0.0;
  bool plastic = false;
  double s[6];
  double mean = deviator(sig, s);
  double sj = std::sqrt(j2_of_deviator(s));
  double I1 = 3.0 * mean;
  double scale_total = 1.0;   // s_out = s * scale_total
  for (int pass = 0; pass < kMaxCorner; ++pass) {
    bool moved = false;
    // 1. the cone
    const double p = -I1 / 3.0;
    if (sj - strength(p, kappa, ctx) > 0.0) {
      double apsi;
      const double dl = cone_return(sj, p, kappa, K, G, ctx, apsi);
      if (dl >= 0.0) {
        const double sj_new = sj - G * dl;
        const double I1_new = I1 - 9.0 * K * apsi * dl;
        scale_total *= sj_new / sj;
        sj = sj_new;
        I1 = I1_new;
        kappa += dl / std::sqrt(3.0);
        eps_p += dl * std::sqrt(2.0 / 3.0 * (0.5 + 3.0 * apsi * apsi));
      } else {
        // apex (tension cut-off): the only admissible stress is the apex itself
        const double I1_apex = -3.0 * apex_pressure(kappa, ctx);
        const double dv = (I1 - I1_apex) / (9.0 * K);
        eps_p += std::sqrt(2.0 / 3.0 * (2.0 * sj * sj / (4.0 * G * G) + 3.0 * dv * dv));
        kappa += sj / (G * std::sqrt(3.0));
        scale_total = 0.0;
        sj = 0.0;
        I1 = I1_apex;
      }
      plastic = moved = true;
    }
    // 2. the cap (flat, on p; volumetric flow): p' = p - K dmu = p_c(e_c + dmu)
    if (has_cap_) {
      const double pp = -I1 / 3.0;
      if (pp > cap_pressure(ec) * (1.0 + 1e-14)) {
        // locking law p_c = p_y x / (lam - x), x = e_c + dmu: a quadratic in x
        const double lam = mech_.cap_max_compaction, py = mech_.cap_pressure;
        const double A = pp + K * ec;
        const double B = A + K * lam + py;
        const double x = 2.0 * A * lam / (B + std::sqrt(std::max(0.0, B * B - 4.0 * K * A * lam)));
        const double dmu = std::max(0.0, x - ec);
        ec += dmu;
        I1 += 3.0 * K * dmu;           // p decreases by K dmu
        eps_p += dmu * std::sqrt(2.0) / 3.0;
        plastic = moved = true;
        if (!(sj - strength(-I1 / 3.0, kappa, ctx) > 1e-12 * std::max(sj, 1.0))) break;
        continue;   // the cone again at the new pressure (corner)
      }
    }
    if (!moved || !has_cap_) break;
    if (!(-I1 / 3.0 > cap_pressure(ec) * (1.0 + 1e-14))) break;
  }
  if (q) {
    q[0] = kappa;
    q[1] = ec;
  }
  if (!plastic) return false;
  const double m_out = I1 / 3.0;
  sig[XX] = s[XX] * scale_total + m_out;
  sig[YY] = s[YY] * scale_total + m_out;
  sig[ZZ] = s[ZZ] * scale_total + m_out;
  sig[XY] = s[XY] * scale_total;
  sig[YZ] = s[YZ] * scale_total;
  sig[ZX] = s[ZX] * scale_total;
  return true;
}

}  // namespace snowtire::sph
