// Constitutive-model interface for SPH particles and the material-point driver.
//
// A model maps (stress, strain increment, internal variables) -> new stress.
// The objective (Jaumann) rotation is applied by the caller before update(),
// so every model is written as a small-strain incremental law in the
// co-rotated frame, and the SPH stepper and the material-point driver run the
// very same update().  Stresses are tension-positive.
//
// Later mechanisms (cap hardening, cohesion softening, rate and temperature
// effects) implement this interface and declare how many per-particle
// internal variables they carry; the particle store reserves that many
// doubles per particle, so neither the store nor the time loop change.
#pragma once
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace snowtire::sph {

struct UpdateContext {
  double dt = 0.0;           // time increment (s), for rate-dependent models
  double density = 0.0;      // current density (kg/m^3), for density-dependent models
  // Equivalent (von Mises) strain rate sqrt(2/3 D':D') (1/s) of the point.  The
  // SPH step computes it from the rate of deformation; the material-point driver
  // is given the lab's nominal rate.  Negative: unknown (rate terms use their
  // reference rate, i.e. no rate effect).
  double strain_rate = -1.0;
  // Temperature (deg C) of the point; NaN: unknown (temperature terms use their
  // reference, i.e. no temperature effect).
  double temperature = std::numeric_limits<double>::quiet_NaN();
};

class ConstitutiveModel {
 public:
  virtual ~ConstitutiveModel() = default;
  virtual std::string name() const = 0;
  // Number of internal variables per point (besides the equivalent plastic strain).
  virtual int n_internal() const { return 0; }
  // Initial values of the internal variables (size n_internal()).
  virtual void init_internal(double* /*q*/) const {}
  // Reference bulk and shear moduli (Pa): the moduli at the reference state
  // (for a state-independent model, the moduli).
  virtual double bulk_modulus() const = 0;
  virtual double shear_modulus() const = 0;
  // Elastic bulk and shear moduli (Pa) at the point's state (internal
  // variables q, density, temperature, rate in ctx).  Default: the reference.
  virtual void elastic_moduli(const double* /*q*/, const UpdateContext& /*ctx*/, double& K,
                              double& G) const {
    K = bulk_modulus();
    G = shear_modulus();
  }
  // P-wave (constrained) modulus K + 4G/3 (Pa) at the point's state: the
  // sound speed is sqrt(wave_modulus / density).  A model whose stiffness
  // rises with density or compaction reports it here, so the stable step and
  // the divergence check follow the state.
  double wave_modulus(const double* q, const UpdateContext& ctx) const {
    double K, G;
    elastic_moduli(q, ctx, K, G);
    return K + 4.0 * G / 3.0;
  }
  // True when elastic_moduli depends on the state (the SPH body then keeps
  // per-particle moduli instead of one pair per material).
  virtual bool state_dependent_moduli() const { return false; }
  // Advance the stress by the strain increment de (Voigt, tensor shear
  // components: de[XY] = dt * D_xy).  eps_p: equivalent plastic strain (in/out).
  // Returns true when the step was plastic.
  virtual bool update(double sigma[6], const double de[6], double* q, double& eps_p,
                      const UpdateContext& ctx) const = 0;
  // Yield function value at sigma (<= 0 admissible) with internal variables q
  // (size n_internal(), nullptr: their initial values) in the state ctx;
  // elastic models return -1.  Units: Pa.
  virtual double yield_function(const double /*sigma*/[6], const double* /*q*/,
                                const UpdateContext& /*ctx*/) const {
    return -1.0;
  }
  double yield_function(const double sigma[6], const double* q) const {
    return yield_function(sigma, q, UpdateContext{});
  }
};

using ModelPtr = std::shared_ptr<const ConstitutiveModel>;

// Hooke's law, isotropic (the elastic limit of the snow solver; A8 plate).
class LinearElastic : public ConstitutiveModel {
 public:
  LinearElastic(double youngs_modulus, double poisson_ratio);
  std::string name() const override { return "linear_elastic"; }
  double bulk_modulus() const override { return K_; }
  double shear_modulus() const override { return G_; }
  bool update(double sigma[6], const double de[6], double* q, double& eps_p,
              const UpdateContext& ctx) const override;

 protected:
  double K_, G_;
};

// Which Mohr-Coulomb matching the Drucker-Prager cone uses (VALIDATION.md A1).
enum class ConeMatching : int { Compression = 0, Extension = 1, PlaneStrain = 2 };

// alpha, k of f = sqrt(J2) + alpha I1 - k for a Mohr-Coulomb (phi, c), phi in radians.
void drucker_prager_constants(double phi, double cohesion, ConeMatching m, double& alpha,
                              double& k);

// Elastic-perfectly plastic Drucker-Prager with non-associated flow
// (dilatancy angle psi, matched like phi), tension cut-off at the apex.
// Return mapping in closed form (exact for the cone): Bui et al. 2008 family.
class DruckerPrager : public LinearElastic {
 public:
  DruckerPrager(double youngs_modulus, double poisson_ratio, double friction_angle,
                double cohesion, double dilatancy_angle, ConeMatching matching);
  std::string name() const override { return "drucker_prager"; }
  bool update(double sigma[6], const double de[6], double* q, double& eps_p,
              const UpdateContext& ctx) const override;
  using ConstitutiveModel::yield_function;
  double yield_function(const double sigma[6], const double* q,
                        const UpdateContext& ctx) const override;
  double alpha() const { return alpha_; }
  double k() const { return k_; }
  double alpha_psi() const { return alpha_psi_; }

 private:
  double alpha_, k_, alpha_psi_;
};

// Snow: the Drucker-Prager baseline plus switchable mechanism terms
// (docs/theory.md section 19).  Every term has 1-2 parameters; a term whose
// effect parameter is 0 is off, and with every term off update() performs the
// baseline's arithmetic (DruckerPrager::update) to round-off.
//
// Notation: p = -I1/3 (compression positive), q_J = sqrt(J2), kappa the
// equivalent deviatoric plastic strain (internal variable 0), e_c the plastic
// compaction on the cap (internal variable 1).  Strength (cone):
//   q_J <= Y(p) = F_rate F_T [k(phi_m, c_m) + 3 alpha(phi_m) P(p)]
// with phi_m = phi + dphi g(kappa), c_m = c + dc s(kappa), P(p) the curved
// envelope, F_rate the rate factor, F_T the temperature factor of strength.
struct SnowMechanisms {
  // densification: flat compaction cap p <= p_c(e_c) with the locking law
  //   p_c = p_y e_c / (lambda - e_c)  (e_c -> lambda: compaction saturates)
  double cap_max_compaction = 0.0;     // lambda (-), 0: off
  double cap_pressure = 30.0e3;        // p_y (Pa)
  // rate_dependence: F_rate = max(0.1, 1 + m ln(max(rate, 1e-3 rate_ref) / rate_ref)); rate < 0: unknown
  double rate_coefficient = 0.0;       // m (-), 0: off
  double rate_reference = 1.0e-4;      // rate_ref (1/s)
  // interlocking: phi_m = phi + dphi g(kappa), g = 2 t / (1 + t^2), t = kappa/kappa_p;
  // psi_m = psi + (phi_m - phi) / 0.8 (Bolton 1986 stress-dilatancy)
  double peak_friction_increase = 0.0; // dphi (rad), 0: off
  double peak_plastic_strain = 0.01;   // kappa_p (-)
  // cohesion_softening: c_m = c + dc / (1 + (kappa / kappa_s)^2)
  double peak_cohesion_increase = 0.0; // dc (Pa), 0: off
  double softening_plastic_strain = 0.01;  // kappa_s (-)
  // curved_envelope: P(p) = p / (1 - b + b p / p_ref)  (secant friction falls with p)
  double envelope_curvature = 0.0;     // b (-), 0: off
  double envelope_reference_pressure = 30.0e3;  // p_ref (Pa)
  // density_modulus: E = E_0 (rho / rho_ref)^n, rho the current density
  double modulus_density_exponent = 0.0;  // n (-), 0: off
  double density_reference = 350.0;    // rho_ref (kg/m^3)
  // temperature: E = E_0 max(0.1, 1 - a_E (T - T_ref)), strength F_T = max(0.1, 1 - a_s (T - T_ref))
  double modulus_temperature_coefficient = 0.0;   // a_E (1/K), 0 with a_s = 0: off
  double strength_temperature_coefficient = 0.0;  // a_s (1/K)
  double temperature_reference = -8.0; // T_ref (deg C)
};

class SnowModel : public ConstitutiveModel {
 public:
  SnowModel(double youngs_modulus, double poisson_ratio, double friction_angle,
            double cohesion, double dilatancy_angle, ConeMatching matching,
            const SnowMechanisms& mechanisms);
  std::string name() const override { return "snow"; }
  double bulk_modulus() const override { return K_; }
  double shear_modulus() const override { return G_; }
  int n_internal() const override { return 2; }   // kappa, e_c
  void init_internal(double* q) const override { q[0] = 0.0; q[1] = 0.0; }
  void elastic_moduli(const double* q, const UpdateContext& ctx, double& K,
                      double& G) const override;
  bool state_dependent_moduli() const override { return stiffness_varies_; }
  bool update(double sigma[6], const double de[6], double* q, double& eps_p,
              const UpdateContext& ctx) const override;
  using ConstitutiveModel::yield_function;
  double yield_function(const double sigma[6], const double* q,
                        const UpdateContext& ctx) const override;
  const SnowMechanisms& mechanisms() const { return mech_; }
  // Strength Y(p) = sqrt(J2) at yield (Pa) at mean pressure p (Pa, compression
  // positive) and plastic strain kappa, in the state ctx.
  double strength(double p, double kappa, const UpdateContext& ctx) const;
  // Cap pressure p_c (Pa) after plastic compaction e_c (inf: no cap).
  double cap_pressure(double e_c) const;

 private:
  double rate_factor(const UpdateContext& ctx) const;
  double cohesion_factor(const UpdateContext& ctx) const;
  void cone(double kappa, double& alpha, double& k, double& alpha_psi) const;
  double curve(double p) const;        // P(p)
  double curve_slope(double p) const;  // dP/dp
  // the cone return from (sqrt(J2), p) at kappa: plastic multiplier, or -1 for the apex
  double cone_return(double sqrtJ2, double p, double kappa, double K, double G,
                     const UpdateContext& ctx, double& alpha_psi_out) const;
  double apex_pressure(double kappa, const UpdateContext& ctx) const;
  SnowMechanisms mech_;
  double K_, G_, E_, nu_;
  double phi_, c_, psi_;
  ConeMatching matching_;
  double alpha0_, k0_, alpha_psi0_;    // the baseline cone (kappa-independent part)
  bool stiffness_varies_, cone_varies_, has_cap_;
};

}  // namespace snowtire::sph
