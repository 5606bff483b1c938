// Explicit FE body of 8-node hexahedra (VTK node order), total Lagrangian.
//   Kinematics: F = sum_I x_I (x) g_I, g_I = b_I / V0 the volume-averaged
//     reference shape-function gradients (Flanagan & Belytschko 1981 "uniform
//     strain" B, here computed exactly by 2x2x2 Gauss quadrature once at the
//     reference state).  One-point (mean) stress; internal force
//     f_I = -V0 P g_I (P the first Piola stress), i.e. f = -dU/dx exactly.
//   Hourglass: Flanagan-Belytschko stiffness form in total-Lagrangian shape:
//     gamma_aI = h_aI - (h_a . X_J) g_JI (reference), q_a = sum_I gamma_aI x_I
//     (zero for every linear field, so for rigid motion of any size),
//     E_hg = 1/2 k sum_a |q_a|^2, f_I = -k sum_a gamma_aI q_a,
//     k = kappa * G_hg * V0 * sum_I |g_I|^2 / 8  (G_hg the material's shear modulus).
//   Hourglass, assumed-strain form (default; after Belytschko & Bindeman
//     1993, LS-DYNA IHQ=6 in spirit): the mode vectors are pulled back to
//     the reference, qt_a = F^-1 q_a (rotation-invariant), read in the
//     element's reference axes A (along the natural directions), and each
//     (mode, direction) gets the stiffness of the strain it would carry in a
//     rectangular element, keeping only the terms that pure bending needs:
//       mode xi_j xi_k, displacement along j: normal strain d u_j / d X_j,
//         k = E_j V / (192 a_j^2)   (a_j the half-length along j; the
//         parasitic shear d u_j / d X_k is dropped: no shear locking, so a
//         layer one element thick bends with its true stiffness);
//       along the third direction m: k = G V / (192 max(a_j, a_k)^2);
//       mode xi eta zeta: k = E_i V / (576 a_i^2).
//     E_j the Young's modulus along axis j, G the hourglass shear modulus;
//     all times kappa (1 = the exact bending energy of a rectangular
//     elastic element).  E_hg = 1/2 sum qt^T M qt and the forces are its
//     exact gradient (energy-conserving).  The FB form above gets the bending
//     of one-element-thick layers wrong by a factor ~2 either way depending
//     on the aspect ratio (tests/test_fem_loads.py).
//   Mass: lumped, rho0 V0 / 8 per node.
//   Stable step: per-element eigenvalue bound of the one-point stiffness with
//     lumped mass (element eigenvalue inequality, so a bound for the mesh):
//     omega_lin^2 = 8 lambda_max(M) / rho0, M_(ai)(bk) = sum_jl S_aj C_ijkl S_bl,
//     S = (G^T G)^(1/2), G the 8x3 matrix of g_I, C the small-strain stiffness;
//     omega_hg^2 = k max_a |gamma_a|^2 / m_node; dt0_e = 2 / sqrt(omega_lin^2 + omega_hg^2).
//     It is direction-aware: a thin cord element with in-plane fibres gets
//     its step from its in-plane size.  During the run
//     dt_e = dt0_e * s_min(F) / sqrt(c^2 ratio)  (s_min the smallest principal
//     stretch, the ratio the material's tangent growth), times `dt_safety`.
//   Mass scaling (LS-DYNA DT2MS < 0 semantics): elements whose reference step
//     is below `mass_scaling_dt` get their density raised by (target/dt_e)^2
//     so that they reach it; the added mass is reported, never hidden.
//   Loads: follower pressure on a face set (consistent bilinear nodal forces,
//     2x2 Gauss, current geometry), ramped p(t) = p * (1 - cos(pi s))/2,
//     s = (t - t_start)/t_ramp clipped to [0, 1]; mass-proportional damping
//     f = -alpha m v (quasi-static rigs; dissipation reported).
//   Rigid group (the rim): nodes moved as one rigid body with 6 DOFs, each
//     prescribed (velocity) or free (applied force / moment).  Rotations use
//     the world-axis diagonal inertia (exact for a rim turning about its
//     axle with the other rotations prescribed; gyroscopic terms ignored).
//   Energy: W_ext counts every non-internal force on the nodes (gravity,
//     f_ext, pressure, contact) and the constraint reactions; with damping
//     E_kin + E_int + E_hg + E_damp = W_ext up to the integration error.
//   Element loop: Yeoh and orthotropic elements with the assumed-strain form
//     run in the batched SIMD kernel (hex_batch.hpp, 8 elements per batch);
//     the Flanagan-Belytschko form and other materials in the scalar loop.
//     Both write element forces in the batch layout, one gather sums them.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "snowtire/fem/fe_material.hpp"
#include "snowtire/fem/hex_batch.hpp"
#include "snowtire/solver/component.hpp"

namespace snowtire::fem {

enum class HourglassForm : int { FlanaganBelytschko = 0, AssumedStrain = 1 };

struct FEParams {
  double hourglass_coefficient = 1.0;  // kappa (-)
  HourglassForm hourglass_form = HourglassForm::AssumedStrain;
  double dt_safety = 0.9;              // multiplies the element bound
  std::array<double, 3> gravity{0.0, 0.0, 0.0};
  double mass_damping = 0.0;     // 1/s, alpha of f = -alpha m v (may change between steps)
  double mass_scaling_dt = 0.0;  // s, DT2MS-like target (construction only); 0 = off
  bool vectorised = true;        // batched SIMD element kernel where it applies (hex_batch.hpp)
};

class FEBody : public solver::Body {
 public:
  // nodes (N x 3), hexes (E x 8), material index (E), fibre direction (E x 3;
  // any value for isotropic materials).
  FEBody(std::vector<double> nodes, std::vector<int64_t> hexes, std::vector<int32_t> material,
         std::vector<double> fibre, std::vector<FEMaterialPtr> materials, FEParams params);

  std::string name() const override { return "fem"; }
  double stable_dt() const override;
  void compute_forces(double t, double dt_prev) override;
  void integrate(double dt_kick, double dt) override;
  double kinetic_energy() const override;
  // Kinetic energy at the instant of the last force evaluation (v^n from the
  // half-step velocities), consistent with internal_energy() for balances.
  double kinetic_energy_at_forces() const { return e_kin_n_; }
  double internal_energy() const { return e_int_; }
  double hourglass_energy() const { return e_hg_; }
  double external_work() const { return w_ext_; }
  // the part of external_work done by the interactions (contact, walls) on
  // the free nodes: the rest is pressure, gravity, f_ext and the supports
  double contact_work() const { return w_contact_; }
  double damping_energy() const { return e_damp_; }
  double physical_mass() const { return mass_physical_; }
  double added_mass() const { return mass_added_; }

  // Follower pressure on faces (F x 4 node ids, right-hand normal out of the
  // body: the pressure pushes against it).
  void set_pressure_faces(const std::vector<int64_t>& faces);
  void set_pressure(double pressure, double t_start, double t_ramp);
  double pressure_at(double t) const;
  double pressure() const { return p_now_; }
  std::size_t n_pressure_faces() const { return pface_.size() / 4; }

  // Rigid group: nodes, extra mass (kg) and world-axis inertia (kg m^2) of
  // the rim itself, reference point (m).
  void set_rigid(const std::vector<int64_t>& nodes, double extra_mass,
                 std::array<double, 3> extra_inertia, std::array<double, 3> center);
  bool has_rigid() const { return !rigid_nodes_.empty(); }
  const std::vector<int64_t>& rigid_nodes() const { return rigid_nodes_; }
  std::array<uint8_t, 6> rigid_prescribed{1, 1, 1, 1, 1, 1};  // per DOF (x y z rx ry rz)
  std::array<double, 6> rigid_velocity{0, 0, 0, 0, 0, 0};    // m/s, rad/s (prescribed or state)
  std::array<double, 6> rigid_load{0, 0, 0, 0, 0, 0};        // N, N m applied on free DOFs
  std::array<double, 6> rigid_reaction{0, 0, 0, 0, 0, 0};    // N, N m: support on the rim (last step)
  std::array<double, 6> rigid_tire_force{0, 0, 0, 0, 0, 0};  // N, N m: tire on the rim (last step)
  std::array<double, 3> rigid_center{0, 0, 0};               // m
  // linear dashpots on the free DOFs (N s/m, N m s/rad): a suspension
  // damper; their force -c v is part of rigid_reaction (external work)
  std::array<double, 6> rigid_damping{0, 0, 0, 0, 0, 0};
  // running integrals (sum of value * dt_kick) for interval means
  std::array<double, 6> rigid_reaction_impulse{0, 0, 0, 0, 0, 0};    // N s, N m s
  std::array<double, 6> rigid_tire_force_impulse{0, 0, 0, 0, 0, 0};  // N s, N m s
  double rigid_elapsed = 0.0;                                         // s
  Mat3 rigid_rotation = Mat3::Identity();
  double rigid_mass() const { return rigid_mass_; }

  // Kinematic DOFs: velocity prescribed (m/s) on the DOFs flagged in `dofs`
  // (x, y, z) of the nodes.
  void set_prescribed(const std::vector<int64_t>& nodes, const std::vector<double>& velocity,
                      std::array<bool, 3> dofs = {true, true, true});
  void clear_prescribed();
  // Evaluate forces, stresses and energies at the current positions.
  void evaluate();

  std::size_t n_nodes() const { return n_; }
  std::size_t n_elements() const { return ne_; }
  bool vectorised() const { return batched_; }  // the batched kernel runs
  std::vector<double> x, v, f, f_ext, mass, x0;  // N x 3 (mass N)
  std::vector<double> stress;                     // E x 6 Cauchy (Voigt xx yy zz xy yz zx)
  std::vector<double> volume0, jacobian;          // E
  std::vector<double> dt_element0;                // E, reference bound (s) before dt_safety
  std::vector<double> element_energy;             // E, internal (J)
  std::vector<double> mass_scale;                 // E, density factor from mass scaling (1 = none)
  FEParams params;

 private:
  std::size_t n_, ne_;
  std::vector<int64_t> hex_;
  std::vector<int32_t> mat_;
  std::vector<FEMaterialPtr> mats_;
  std::vector<double> g_;      // E x 8 x 3 reference gradients
  std::vector<double> gamma_;  // E x 4 x 8 hourglass vectors
  std::vector<double> khg_;    // E (FB) or E x 12 (assumed strain: mode x local direction)
  std::vector<double> hg_modes_;  // E x 4 x 6 assumed-strain mode stiffness M_a = A diag(k_a) A^T
  // fast paths of the element loop: 1 Yeoh, 2 orthotropic SVK with the
  // stiffness rotated to the global frame once (Cg_, E x 36), 0 generic
  std::vector<uint8_t> kind_;
  std::vector<const Yeoh*> yeoh_;
  std::vector<double> Cg_;
  std::vector<double> Q_;      // E x 9 fibre frames (row-major)
  // Element forces in the batch layout of hex_batch.hpp: batch b, lane l,
  // row 3a+i at fe_[b*24W + (3a+i)*W + l]; eslot_[e] = b*24W + l.
  std::vector<double> fe_;
  std::vector<int64_t> eslot_;
  std::vector<int64_t> node_elem_start_, node_elem_;  // CSR node -> offset of (element, local node) in fe_
  // Batches of kHexLanes elements of one kind and material (padding lanes:
  // element -1, zero volume and stiffness, a copy of lane 0's geometry).  The
  // batched kernel runs when every element is Yeoh or orthotropic SVK and
  // the hourglass form is assumed strain; otherwise the scalar loop.
  bool batched_ = false;
  std::size_t nb_ = 0;
  std::vector<int64_t> belem_, bnode_;  // nb x W, nb x 8 x W
  std::vector<int32_t> bmat_;           // nb
  std::vector<uint8_t> bkind_;          // nb
  std::vector<double> bg_, bhx_, bhgm_, bv0_, bcg_;  // nb x {24, 12, 24, 1, 36} x W
  void build_batches();
  void scalar_element(std::size_t e, bool as_form, bool refresh_dt, double& eint, double& ehg,
                      double& dtmin, long long& bad, double& badJ);
  std::vector<double> dt_now_;  // E
  std::vector<uint8_t> fixed_;   // 3N, per DOF
  std::vector<double> vfix_;
  std::vector<double> f_int_;    // 3N internal + hourglass
  std::vector<double> f_load_;   // 3N pressure
  std::vector<int64_t> pface_;
  // pressure load in two passes that parallelise: per-face corner forces
  // (12 per face), then a per-node gather through a node -> corner index
  std::vector<double> pface_force_;         // 12 F
  std::vector<int64_t> pnode_start_;        // N + 1
  std::vector<int64_t> pnode_corner_;       // 4 F: corner slots (4 fc + a) by node
  double p_final_ = 0.0, p_start_ = 0.0, p_ramp_ = 0.0, p_now_ = 0.0;
  std::vector<int64_t> rigid_nodes_;
  std::vector<uint8_t> is_rigid_;
  std::vector<double> rigid_r0_;  // 3 per rigid node, offsets in the body frame
  double rigid_extra_mass_ = 0.0, rigid_mass_ = 0.0;
  std::array<double, 3> rigid_extra_inertia_{0, 0, 0};
  std::array<double, 6> rigid_v_last_{0, 0, 0, 0, 0, 0};  // velocities of the last update
  double mass_physical_ = 0.0, mass_added_ = 0.0;
  double w_contact_ = 0.0;
  double e_int_ = 0.0, e_hg_ = 0.0, w_ext_ = 0.0, e_kin_n_ = 0.0, e_damp_ = 0.0;
  void integrate_rigid(double dt_kick, double dt, double& wext, double& ekn);
  void pressure_face_forces(std::size_t fc);   // corner forces of face fc at p_now_
  double time_ = 0.0;
  bool evaluated_ = false;
  long long eval_count_ = 0;
  mutable double dt_min_ = 0.0;  // min of dt_now_ (0 = not yet known)
};

}  // namespace snowtire::fem
