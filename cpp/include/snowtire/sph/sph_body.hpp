// SPH snow body: continuity, momentum with the full stress tensor, Jaumann
// hypoelastic-plastic stress update through the constitutive interface,
// Monaghan artificial viscosity, optional Gray-Monaghan artificial stress,
// LS-DYNA-style variable smoothing length.  (Paper eqs. 1-5; Bui et al. 2008.)
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "snowtire/solver/component.hpp"
#include "snowtire/sph/constitutive.hpp"
#include "snowtire/sph/kernels.hpp"
#include "snowtire/sph/neighbors.hpp"
#include "snowtire/sph/particles.hpp"

namespace snowtire::sph {

struct SPHParams {
  int dim = 3;                       // 3, or 2 for plane strain (z ignored)
  KernelType kernel = KernelType::CubicSpline;
  double cfl = 0.2;                  // dt = cfl * min h / (c + |v|)
  double av_alpha = 0.1;             // Monaghan viscosity, linear (soil SPH practice)
  double av_beta = 0.0;              // quadratic
  bool artificial_stress = false;    // Gray, Monaghan & Swift 2001
  double as_epsilon = 0.3;
  double as_n = 3.0;                 // exponent; integer values avoid a pow per pair
  double as_q_spacing = 1.0 / 1.2;   // Delta/h at which the factor is 1 (1/CSLH)
  bool variable_h = true;
  // Kernel-gradient correction (Randles & Libersky 1996; Bonet & Lok 1999):
  // L_i = L~_i B_i, B_i = M_i^-1, M_i = sum V_j (x_j - x_i) (x) grad W, with the
  // energy-consistent momentum partner (see force_pass).  Exact for linear
  // fields at free surfaces; not angular-momentum conserving.  Off by default.
  bool gradient_correction = false;
  double correction_min_det = 0.02;  // use M^-1 only when det(M) exceeds this (well posed)
  double h_min = 0.2;                // HMIN (paper Table 5)
  double h_max = 2.0;                // HMAX (LS-DYNA default)
  std::array<double, 3> gravity{0.0, 0.0, 0.0};  // m/s^2
  double velocity_damping = 0.0;     // 1/s, mass-proportional damping a -= c v (quasi-static settling)
  int resort_interval = 20;          // min steps between re-sorting storage by cell (0 = never)
  double neighbour_skin = 0.1;       // Verlet skin as a fraction of the support radius 2 h_max
};

// Symmetry (mirror) plane, as LS-DYNA's *BOUNDARY_SPH_SYMMETRY_PLANE: every
// particle within the kernel support of the plane gets a ghost at its mirror
// image, with the mirrored velocity (normal component reversed) and stress
// (R s R, R = I - 2 n n).  The ghosts complete the truncated kernel sums of
// the particles next to the plane, so the plane acts as a free-slip wall with
// zero shear traction and no penalty spring.  Several planes compose: a
// ghost of one plane is mirrored again in the others (edges and corners of a
// box container), which is exact for planes at right angles or parallel.
// Particles that cross a plane are reflected back (position and normal
// velocity).  The planes are fixed in space.
struct SymmetryPlane {
  std::array<double, 3> point{0.0, 0.0, 0.0};   // m, a point on the plane
  std::array<double, 3> normal{0.0, 0.0, 1.0};  // unit, pointing into the particles
  std::array<double, 3> force{0.0, 0.0, 0.0};   // N, force of the particles on it (last step)
  // signed distance of y from the plane, > 0 on the particles' side (m)
  double distance(const double* y) const {
    return (y[0] - point[0]) * normal[0] + (y[1] - point[1]) * normal[1] +
           (y[2] - point[2]) * normal[2];
  }
};

// Initial internal variables q (model.n_internal() values) of a particle of
// `model` that starts at the stress sigma (Voigt, Pa, tension positive):
// model.init_internal(q), then, for a SnowModel with the densification cap,
// the plastic compaction that puts the initial mean pressure p0 = -tr(sigma)/3
// on the cap, e_c = lambda p0 / (p0 + p_y) (the inverse of the locking law
// p_c = p_y e_c / (lambda - e_c)), where p0 > 0.  Why: a bed that starts at
// its geostatic stress with e_c = 0 has p_c = 0 < p0 everywhere, so its first
// step would compact every loaded particle at once (a silent jump of the
// initial state, as a start outside the cone would be).  With e_c from p0 the
// start is normally consolidated: the pressure the snow carries is its
// pre-consolidation pressure, and only further loading compacts it.  The SPH
// body uses this for every particle at construction; the Python start checks
// use it (bound as _core.initial_internal) so they test the very state the
// body starts from.
void initial_internal_variables(const ConstitutiveModel& model, const double sigma[6],
                                double* q);

struct SPHTimers {
  double neighbours = 0, rates = 0, constitutive = 0, forces = 0, integrate = 0;  // s
  long long steps = 0;
};

class SPHBody : public solver::Body {
 public:
  // material_temperature: temperature (deg C) of each material's particles,
  // handed to its model in the UpdateContext (one value per model; empty: all
  // NaN, i.e. unknown: the models' reference temperature).
  SPHBody(ParticleStore store, std::vector<ModelPtr> models, SPHParams params,
          std::vector<double> material_temperature = {});

  std::string name() const override { return "sph"; }
  double stable_dt() const override;
  void compute_forces(double t, double dt_prev) override;
  void integrate(double dt_kick, double dt) override;
  double kinetic_energy() const override;

  // Energy terms (J; J/m in 2D), cumulative since construction, each summed in
  // the body's own passes (docs/theory.md, "SPH energy terms").  All refer to
  // the force instant t^n of the last step (time - dt_last), trapezoidal in time:
  //   stress_work          W_int = sum_steps sum_i V_i sigma_mid : D_i dt  (constitutive update)
  //   plastic_dissipation  W_p   = sum V_i sigma_new : C^-1 : (sigma_trial - sigma_new) >= 0
  //   elastic_energy       E_el  = W_int - W_p (change of the stored energy since the start)
  //   viscous_dissipation  W_av  = int sum_pairs m_i m_j Pi_ij F_ij (v_ij . x_ij) dt >= 0
  //   gravity_work         W_g   = int sum_free m_i g . v_i dt
  //   kinetic_energy_at_forces  E_kin(t^n), v^n = v^(n-1/2) + (dt_prev/2) a^n
  // Without other forces (walls, contacts, damping, artificial stress):
  //   E_kin(t^n) + E_el + W_p + W_av - W_g = E_kin(0) + O(discretisation).
  // With state-dependent moduli (a SnowModel's density or temperature terms)
  // W_p uses each particle's moduli of the step, and E_el is the elastic
  // (hypoelastic) work, not a potential of the present stress.
  double kinetic_energy_at_forces() const { return e_kin_n_; }
  double stress_work() const { return w_int_; }
  double elastic_energy() const { return w_int_ - w_plastic_; }
  double plastic_dissipation() const { return w_plastic_; }
  double viscous_dissipation() const { return w_visc_; }
  double gravity_work() const { return w_grav_; }
  // Active domain (set_active_window): the kinetic energy the frozen
  // particles had when they were frozen (J, removed from the system), and the
  // work of the frozen particles' stresses on their active neighbours
  // (W_b = int sum_(active i, frozen j) m_i m_j (S_j grad_i W) . v_i dt, the
  // half of the pair force whose stress power the frozen side would have
  // counted; J).  With them the balance reads
  //   E_kin + E_el + W_p + W_av + E_frozen - W_g - W_b = E_kin(0) + O(discretisation).
  double frozen_kinetic_energy() const { return e_frozen_; }
  double frozen_boundary_work() const { return w_bound_; }
  // Active domain: Free particles whose coordinate `axis` lies outside
  // [lo, hi] are frozen (velocity set to zero, then skipped by every pass:
  // position, density and stress stay as they are, and they remain
  // neighbours of the active particles); Frozen particles inside are made
  // Free again (from rest).  Kinematic particles are left alone.  Returns
  // (particles frozen now, particles changed by this call).
  std::array<long long, 2> set_active_window(int axis, double lo, double hi);
  long long n_frozen() const;
  // counts the calls of set_active_window that changed a particle
  long long activity_epoch() const { return activity_epoch_; }

  ParticleStore& particles() { return p_; }
  const ParticleStore& particles() const { return p_; }
  const SPHParams& params() const { return prm_; }
  // Gravity may change between steps (ramped loading, tilted rigs).
  void set_gravity(const std::array<double, 3>& g) {
    prm_.gravity = g;
    if (prm_.dim == 2) prm_.gravity[2] = 0.0;
  }
  void set_velocity_damping(double c) { prm_.velocity_damping = c; }
  // External force per particle (N; N/m in 2D): f holds 3 n values, rows in the
  // storage order at the call; from then on each row travels with its particle
  // through the re-sorting (an aux field of the store).  Every step adds
  // f_i / m_i to the acceleration of the free particles (the momentum
  // equation's body-force term), until it is set again or cleared.  For
  // pressure boundaries (a confining pressure on a specimen's outer layer) and
  // other prescribed loads; the z column is ignored in 2D.  Throws
  // std::invalid_argument for a wrong size or a non-finite value.
  void set_external_force(const std::vector<double>& f);
  void clear_external_force();
  bool has_external_force() const { return ext_slot_ >= 0; }
  // the current external forces (3 n, storage order), nullptr when none
  const double* external_force() const {
    return ext_slot_ >= 0 ? p_.aux[ext_slot_].data() : nullptr;
  }
  // Cumulative work of the external forces on the free particles (J; J/m in
  // 2D), trapezoidal at the force instants as gravity_work(), and entering the
  // energy balance beside it: E_kin + E_el + W_p + W_av - W_g - W_ext = E_kin(0).
  double external_work() const { return w_ext_; }
  const std::vector<ModelPtr>& models() const { return models_; }
  // Temperature (deg C; NaN: unknown) of material m, settable between steps.
  double material_temperature(int m) const;
  void set_material_temperature(int m, double celsius);
  // True when some material's elastic moduli depend on the state
  // (ConstitutiveModel::state_dependent_moduli): the sound speed is then
  // per particle instead of per material.
  bool state_dependent_moduli() const { return any_varying_; }
  // P-wave modulus K + 4G/3 (Pa) of particle i (storage index) at its present
  // state (internal variables, density, material temperature, strain rate of
  // the last rate pass): the sound speed sqrt(M / rho_i) of the stable step,
  // the artificial viscosity and the divergence check.
  double wave_modulus(std::size_t i) const;
  SPHTimers& timers() { return timers_; }
  const PairList& pairs() const { return pairs_; }
  long long n_rebuilds() const { return n_rebuilds_; }
  // pairs inside the kernel support at the last rate pass (list minus skin pairs)
  std::size_t n_interacting_pairs() const;
  // Rebuild pair lists at the current positions (compute_forces does it when
  // particles have moved more than the skin allows).
  void update_neighbours();
  bool lists_need_rebuild() const;
  // Check for coincident particles: returns (i, j) storage indices of the
  // first pair closer than tol * min(h), or (-1, -1).
  std::pair<long long, long long> find_coincident(double tol) const;
  long long step() const { return step_; }
  // Adds a symmetry plane (see SymmetryPlane); returns its index.  Throws if a
  // particle lies on the wrong side.
  int add_symmetry_plane(std::array<double, 3> point, std::array<double, 3> normal);
  const std::vector<SymmetryPlane>& symmetry_planes() const { return planes_; }
  std::size_t n_ghosts() const { return ghost_parent_.size(); }
  // Stages callable alone (tests, benchmarks): neighbours + continuity and
  // velocity gradient at the current state; momentum at the current stress.
  void evaluate_rates();
  void evaluate_forces();

 private:
  template <int DIM, int KT> void rate_pass();
  template <int DIM, int KT, bool ART, bool CORR> void force_pass();
  template <int DIM, int KT> void force_pass_dispatch();
  void run_rate_pass();
  void apply_gradient_correction();
  void run_force_pass();
  template <class F> void for_each_block_coloured(F&& f);
  void constitutive_update(double dt);
  void smoothing_length_update(double dt);
  void check_finite(double t) const;
  void build_ghosts(double hmax);    // at every pair-list rebuild (hmax: largest h)
  void refresh_ghost_kinematics();   // ghost x, v from their parents (before the rate pass)
  template <int NS> void refresh_ghost_stress();  // ghost stress terms (before the force pass)
  void reflect_through_planes();     // particles that crossed a plane are mirrored back
  int threads() const;

  ParticleStore p_;
  std::vector<ModelPtr> models_;
  SPHParams prm_;
  Kernel kernel_;
  CellGrid grid_;
  PairList pairs_;
  std::vector<double> sound_, s_over_rho2_, art_, vol_;  // per-particle scratch
  std::vector<double> Mcorr_;                           // N x 6, gradient-correction matrix
  std::vector<double> x_build_, h_build_;          // state at the last pair-list build
  double skin_ = 0.0;                              // m, skin of the current lists
  long long last_sort_step_ = -1000000000;
  long long n_rebuilds_ = 0;
  // Reference moduli per material (Pa).  For a material whose moduli do not
  // depend on the state (varying_[m] == 0) they are the moduli, and every
  // pass uses them as before (the baseline's fast path, bit for bit); for one
  // whose moduli vary the passes ask the model at each particle's state.
  std::vector<double> Kmat_, Gmat_;
  std::vector<double> inv_2G_, inv_3K_;            // 1/(2G), 1/(3K) per material (energy terms)
  std::vector<uint8_t> varying_;                   // 1: state-dependent moduli
  bool any_varying_ = false;
  std::vector<double> temperature_;                // deg C per material (NaN: unknown)
  // The model's context for particle i at its present state (dt: the step).
  UpdateContext context(std::size_t i, double dt) const;
  // symmetry planes and their ghosts: x_g = Q x_parent + b, v_g = Q v_parent
  std::vector<SymmetryPlane> planes_;
  std::vector<int32_t> ghost_parent_;
  std::vector<double> ghost_Q_, ghost_b_;          // 9 and 3 per ghost
  std::vector<uint32_t> ghost_mask_;               // bit k: plane k is in the ghost's chain
  std::vector<uint8_t> ghost_last_;                // the chain's last plane
  std::vector<double> ghost_x_, ghost_v_, ghost_sr_, ghost_art_;
  std::vector<int32_t> gp_start_, gp_j_;           // CSR: ghosts near each particle
  std::vector<float> gp_F_;                        // dW/dr / r of each (particle, ghost) pair
  double w_spacing_ = 1.0;
  SPHTimers timers_;
  // energy terms (see stress_work() ...): accumulated (J); the viscous
  // dissipation rate of the last force pass and of the last compute_forces (W),
  // gravity of the last force pass (m/s^2), g . P at t^n (W)
  double w_int_ = 0.0, w_plastic_ = 0.0, w_visc_ = 0.0, w_grav_ = 0.0, e_kin_n_ = 0.0;
  double p_visc_ = 0.0, p_visc_step_ = 0.0, g_power_ = 0.0;
  double dt_prev_ = 0.0;                           // s, of the last compute_forces
  std::array<double, 3> g_force_{0.0, 0.0, 0.0};
  std::vector<double> blk_visc_;                   // per pair block, summed in block order
  std::vector<double> blk_bound_;                  // the same for the frozen boundary power
  double e_frozen_ = 0.0, w_bound_ = 0.0, p_bound_ = 0.0, p_bound_step_ = 0.0;
  bool lists_dirty_ = false;                       // active window changed: rebuild the lists
  long long activity_epoch_ = 0;
  bool any_frozen_ = false;
  std::vector<int8_t> frozen_mask_;                // 1 for Frozen (at the last list build)
  long long step_ = 0;
  double last_time_ = 0.0;
  // external forces (set_external_force): aux slot, -1 for none; their
  // cumulative work (J) and power at the last force instant (W)
  int ext_slot_ = -1;
  double w_ext_ = 0.0, ext_power_ = 0.0;
};

}  // namespace snowtire::sph
