#include "snowtire/fem/fe_body.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "snowtire/core/errors.hpp"

#ifdef SNOWTIRE_HAVE_OPENMP
#include <omp.h>
#endif

namespace snowtire::fem {

namespace {
// VTK hexahedron natural coordinates
constexpr double kXi[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                              {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
constexpr std::size_t kParallelMin = 2048;  // elements; below, one thread
constexpr long long kDtRefresh = 4;          // evaluations between element-step updates

// Smallest and largest eigenvalues of a symmetric positive definite C (the
// stable-step refresh): Newton on the characteristic cubic from the deviator
// bracket, each iterate a conservative bound (extreme_root_step,
// hex_batch.hpp; the batched kernel runs the same steps).
inline void extreme_eigenvalues(const Mat3& C, double& lmin, double& lmax) {
  const double i1 = C.trace();
  const double i2 = C(0, 0) * C(1, 1) + C(1, 1) * C(2, 2) + C(2, 2) * C(0, 0) - C(0, 1) * C(1, 0) -
                    C(1, 2) * C(2, 1) - C(2, 0) * C(0, 2);
  const double i3 = C.determinant();
  const double m = i1 / 3.0;
  const double r = std::sqrt(2.0 / 3.0 * (C - m * Mat3::Identity()).squaredNorm());
  lmin = std::max(0.0, m - r);
  lmax = m + r;
  for (int it = 0; it < kExtremeRootSteps; ++it) extreme_root_step(i1, i2, i3, m, lmin, lmax);
}
constexpr int kVoigt[3][3] = {{0, 3, 5}, {3, 1, 4}, {5, 4, 2}};
}  // namespace

FEBody::FEBody(std::vector<double> nodes, std::vector<int64_t> hexes, std::vector<int32_t> material,
               std::vector<double> fibre, std::vector<FEMaterialPtr> materials, FEParams prm)
    : params(prm), hex_(std::move(hexes)), mat_(std::move(material)), mats_(std::move(materials)) {
  if (nodes.size() % 3 != 0) throw std::invalid_argument("nodes must be N x 3");
  if (hex_.size() % 8 != 0) throw std::invalid_argument("hexes must be E x 8");
  n_ = nodes.size() / 3;
  ne_ = hex_.size() / 8;
  if (mat_.size() != ne_) throw std::invalid_argument("material index must have one entry per element");
  if (fibre.size() != 3 * ne_) throw std::invalid_argument("fibre must be E x 3");
  if (mats_.empty()) throw std::invalid_argument("FE body needs at least one material");
  if (!(params.hourglass_coefficient >= 0.0)) throw std::invalid_argument("hourglass coefficient must be >= 0");
  if (!(params.dt_safety > 0.0)) throw std::invalid_argument("dt_safety must be > 0");
  x0 = nodes;
  x = nodes;
  v.assign(3 * n_, 0.0);
  f.assign(3 * n_, 0.0);
  f_ext.assign(3 * n_, 0.0);
  mass.assign(n_, 0.0);
  stress.assign(6 * ne_, 0.0);
  volume0.assign(ne_, 0.0);
  jacobian.assign(ne_, 1.0);
  dt_element0.assign(ne_, 0.0);
  dt_now_.assign(ne_, 0.0);
  element_energy.assign(ne_, 0.0);
  g_.assign(24 * ne_, 0.0);
  gamma_.assign(32 * ne_, 0.0);
  const bool as_form = params.hourglass_form == HourglassForm::AssumedStrain;
  khg_.assign(as_form ? 12 * ne_ : ne_, 0.0);
  hg_modes_.assign(as_form ? 24 * ne_ : 0, 0.0);
  Q_.assign(9 * ne_, 0.0);
  fe_.assign(24 * ne_, 0.0);
  fixed_.assign(3 * n_, 0);
  f_int_.assign(3 * n_, 0.0);
  f_load_.assign(3 * n_, 0.0);
  is_rigid_.assign(n_, 0);
  mass_scale.assign(ne_, 1.0);
  kind_.assign(ne_, 0);
  Cg_.assign(36 * ne_, 0.0);
  for (const auto& m : mats_) yeoh_.push_back(dynamic_cast<const Yeoh*>(m.get()));
  if (!(params.mass_scaling_dt >= 0.0)) throw std::invalid_argument("mass_scaling_dt must be >= 0");
  if (!(params.mass_damping >= 0.0)) throw std::invalid_argument("mass_damping must be >= 0");
  vfix_.assign(3 * n_, 0.0);
  const double gp = 1.0 / std::sqrt(3.0);
  for (std::size_t e = 0; e < ne_; ++e) {
    const int64_t* h = &hex_[8 * e];
    for (int a = 0; a < 8; ++a)
      if (h[a] < 0 || h[a] >= static_cast<int64_t>(n_)) {
        std::ostringstream os;
        os << "element " << e << " refers to node " << h[a] << " (mesh has " << n_ << " nodes)";
        throw std::invalid_argument(os.str());
      }
    if (mat_[e] < 0 || mat_[e] >= static_cast<int32_t>(mats_.size())) {
      std::ostringstream os;
      os << "element " << e << " has material index " << mat_[e] << " (have " << mats_.size() << ")";
      throw std::invalid_argument(os.str());
    }
    Eigen::Matrix<double, 8, 3> X;
    for (int a = 0; a < 8; ++a)
      for (int i = 0; i < 3; ++i) X(a, i) = x0[3 * h[a] + i];
    // exact volume-averaged gradients by 2x2x2 Gauss quadrature
    Eigen::Matrix<double, 8, 3> b = Eigen::Matrix<double, 8, 3>::Zero();
    double V = 0.0;
    for (int q = 0; q < 8; ++q) {
      const double s[3] = {kXi[q][0] * gp, kXi[q][1] * gp, kXi[q][2] * gp};
      Eigen::Matrix<double, 8, 3> dN;
      for (int a = 0; a < 8; ++a)
        for (int k = 0; k < 3; ++k) {
          double d = 0.125 * kXi[a][k];
          for (int m = 0; m < 3; ++m)
            if (m != k) d *= 1.0 + kXi[a][m] * s[m];
          dN(a, k) = d;
        }
      const Mat3 Jm = X.transpose() * dN;  // dX_i / dxi_k
      const double dj = Jm.determinant();
      if (!(dj > 0.0)) {
        std::ostringstream os;
        os << "element " << e << " is inverted or degenerate in the reference mesh (Jacobian "
           << dj << " at a Gauss point; nodes must follow VTK hexahedron order)";
        throw std::invalid_argument(os.str());
      }
      b += dj * dN * Jm.inverse();
      V += dj;
    }
    volume0[e] = V;
    const Eigen::Matrix<double, 8, 3> G = b / V;
    for (int a = 0; a < 8; ++a)
      for (int i = 0; i < 3; ++i) g_[24 * e + 3 * a + i] = G(a, i);
    // hourglass vectors
    double gmax2 = 0.0;
    for (int al = 0; al < 4; ++al) {
      Eigen::Matrix<double, 8, 1> hv;
      for (int a = 0; a < 8; ++a) hv(a) = kHourglassBase[al][a];
      const Eigen::Matrix<double, 1, 3> hx = hv.transpose() * X;
      const Eigen::Matrix<double, 8, 1> gm = hv - G * hx.transpose();
      for (int a = 0; a < 8; ++a) gamma_[32 * e + 8 * al + a] = gm(a);
      gmax2 = std::max(gmax2, gm.squaredNorm());
    }
    const auto& mt = mats_[mat_[e]];
    const double rho = mt->density();
    const double sumg2 = G.squaredNorm();
    const Mat3 Q = fibre_frame(Vec3(fibre[3 * e], fibre[3 * e + 1], fibre[3 * e + 2]));
    if (dynamic_cast<const Yeoh*>(mt.get())) {
      kind_[e] = 1;
    } else if (dynamic_cast<const Orthotropic*>(mt.get())) {
      kind_[e] = 2;
      const Mat6 Cgl = mt->small_strain_stiffness(Q);
      for (int r = 0; r < 6; ++r)
        for (int cc = 0; cc < 6; ++cc) Cg_[36 * e + 6 * r + cc] = Cgl(r, cc);
    }
    double khg_max = 0.0;
    if (as_form) {
      // reference tangents at the centre: half-lengths a_j and the frame A
      Mat3 T = Mat3::Zero();
      for (int a = 0; a < 8; ++a)
        for (int j = 0; j < 3; ++j) T.col(j) += 0.125 * kXi[a][j] * X.row(a).transpose();
      const double len[3] = {T.col(0).norm(), T.col(1).norm(), T.col(2).norm()};
      Mat3 A;  // Gram-Schmidt from the longest tangent
      int ord[3] = {0, 1, 2};
      std::sort(ord, ord + 3, [&](int p, int q) { return len[p] > len[q]; });
      A.col(ord[0]) = T.col(ord[0]).normalized();
      Vec3 t1 = T.col(ord[1]) - T.col(ord[1]).dot(A.col(ord[0])) * A.col(ord[0]);
      A.col(ord[1]) = t1.normalized();
      Vec3 t2 = A.col(ord[0]).cross(A.col(ord[1]));
      if (t2.dot(T.col(ord[2])) < 0.0) t2 = -t2;
      A.col(ord[2]) = t2;
      const Mat6 Cg = mt->small_strain_stiffness(Q);
      const Mat6 Sg = Cg.inverse();
      double Ej[3];
      for (int j = 0; j < 3; ++j) {
        const Vec3 d = A.col(j);
        Eigen::Matrix<double, 6, 1> nv;
        nv << d(0) * d(0), d(1) * d(1), d(2) * d(2), d(0) * d(1), d(1) * d(2), d(2) * d(0);
        Ej[j] = 1.0 / nv.dot(Sg * nv);
      }
      const double G = mt->hourglass_modulus(), kap = params.hourglass_coefficient;
      const int pairs[3][2] = {{0, 1}, {1, 2}, {2, 0}};  // modes xi eta, eta zeta, zeta xi
      for (int al = 0; al < 3; ++al) {
        const int j = pairs[al][0], k = pairs[al][1], m3 = 3 - j - k;
        double* kk = &khg_[12 * e + 3 * al];
        kk[j] = kap * Ej[j] * V / (192.0 * len[j] * len[j]);
        kk[k] = kap * Ej[k] * V / (192.0 * len[k] * len[k]);
        const double amax = std::max(len[j], len[k]);
        kk[m3] = kap * G * V / (192.0 * amax * amax);
      }
      for (int i = 0; i < 3; ++i) khg_[12 * e + 9 + i] = kap * Ej[i] * V / (576.0 * len[i] * len[i]);
      for (int q = 0; q < 12; ++q) khg_max = std::max(khg_max, khg_[12 * e + q]);
      // M_a = A diag(k_a) A^T, stored as (xx yy zz xy yz zx)
      for (int al = 0; al < 4; ++al) {
        const Vec3 kd(khg_[12 * e + 3 * al], khg_[12 * e + 3 * al + 1], khg_[12 * e + 3 * al + 2]);
        const Mat3 M = A * kd.asDiagonal() * A.transpose();
        double* mm = &hg_modes_[24 * e + 6 * al];
        mm[0] = M(0, 0); mm[1] = M(1, 1); mm[2] = M(2, 2);
        mm[3] = M(0, 1); mm[4] = M(1, 2); mm[5] = M(2, 0);
      }
    } else {
      khg_[e] = params.hourglass_coefficient * mt->hourglass_modulus() * V * sumg2 / 8.0;
      khg_max = khg_[e];
    }
    if (mt->needs_fibre() && !(Vec3(fibre[3 * e], fibre[3 * e + 1], fibre[3 * e + 2]).norm() > 0.0)) {
      std::ostringstream os;
      os << "element " << e << " uses an orthotropic material but has a zero fibre direction";
      throw std::invalid_argument(os.str());
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Q_[9 * e + 3 * r + c] = Q(r, c);
    // element eigenvalue bound (see header)
    const Mat6 C = mt->small_strain_stiffness(Q);
    Eigen::SelfAdjointEigenSolver<Mat3> es(G.transpose() * G);
    const Mat3 S = es.operatorSqrt();
    Eigen::Matrix<double, 9, 9> M = Eigen::Matrix<double, 9, 9>::Zero();
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < 3; ++i)
        for (int bb = 0; bb < 3; ++bb)
          for (int k = 0; k < 3; ++k) {
            double s = 0.0;
            for (int j = 0; j < 3; ++j)
              for (int l = 0; l < 3; ++l) s += S(a, j) * C(kVoigt[i][j], kVoigt[k][l]) * S(bb, l);
            M(3 * a + i, 3 * bb + k) = s;
          }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> e9(M, Eigen::EigenvaluesOnly);
    const double w2 = 8.0 * e9.eigenvalues().maxCoeff() / rho + khg_max * gmax2 / (rho * V / 8.0);
    dt_element0[e] = 2.0 / std::sqrt(w2);
    // DT2MS < 0: raise the density of elements below the target step
    const double dt_e = dt_element0[e] * params.dt_safety;
    if (params.mass_scaling_dt > 0.0 && dt_e < params.mass_scaling_dt) {
      const double r = params.mass_scaling_dt / dt_e;
      mass_scale[e] = r * r;
      dt_element0[e] *= r;
    }
    mass_physical_ += rho * V;
    mass_added_ += rho * V * (mass_scale[e] - 1.0);
    for (int a = 0; a < 8; ++a) mass[h[a]] += rho * V * mass_scale[e] / 8.0;
    dt_now_[e] = dt_element0[e];
  }
  // node -> element incidence (race-free gather of element forces)
  node_elem_start_.assign(n_ + 1, 0);
  for (std::size_t k = 0; k < hex_.size(); ++k) ++node_elem_start_[hex_[k] + 1];
  for (std::size_t i = 0; i < n_; ++i) node_elem_start_[i + 1] += node_elem_start_[i];
  build_batches();
  node_elem_.assign(hex_.size(), 0);
  std::vector<int64_t> fill(node_elem_start_.begin(), node_elem_start_.end() - 1);
  for (std::size_t k = 0; k < hex_.size(); ++k)
    node_elem_[fill[hex_[k]]++] = eslot_[k / 8] + 3 * static_cast<int64_t>(k % 8) * kHexLanes;
  for (std::size_t i = 0; i < n_; ++i)
    if (!(mass[i] > 0.0)) {
      std::ostringstream os;
      os << "node " << i << " belongs to no element (zero mass)";
      throw std::invalid_argument(os.str());
    }
}

void FEBody::build_batches() {
  constexpr int W = kHexLanes;
  const bool as_form = params.hourglass_form == HourglassForm::AssumedStrain;
  batched_ = as_form && params.vectorised;
  for (std::size_t e = 0; e < ne_; ++e)
    if (kind_[e] == 0) batched_ = false;
  // group by (kind, material), keeping the mesh order inside a group (locality)
  std::vector<std::vector<int64_t>> groups(3 * mats_.size());
  for (std::size_t e = 0; e < ne_; ++e) groups[3 * mat_[e] + kind_[e]].push_back(static_cast<int64_t>(e));
  belem_.clear();
  bmat_.clear();
  bkind_.clear();
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const auto& grp = groups[gi];
    for (std::size_t s0 = 0; s0 < grp.size(); s0 += W) {
      bmat_.push_back(static_cast<int32_t>(gi / 3));
      bkind_.push_back(static_cast<uint8_t>(gi % 3));
      for (int l = 0; l < W; ++l) belem_.push_back(s0 + l < grp.size() ? grp[s0 + l] : -1);
    }
  }
  nb_ = bmat_.size();
  eslot_.assign(ne_, 0);
  fe_.assign(nb_ * 24 * W, 0.0);
  for (std::size_t b = 0; b < nb_; ++b)
    for (int l = 0; l < W; ++l)
      if (belem_[b * W + l] >= 0) eslot_[belem_[b * W + l]] = static_cast<int64_t>(b * 24 * W + l);
  if (!batched_) return;
  bnode_.assign(nb_ * 8 * W, 0);
  bg_.assign(nb_ * 24 * W, 0.0);
  bhx_.assign(nb_ * 12 * W, 0.0);
  bhgm_.assign(nb_ * 24 * W, 0.0);
  bv0_.assign(nb_ * W, 0.0);
  bcg_.assign(nb_ * 36 * W, 0.0);
  for (std::size_t b = 0; b < nb_; ++b)
    for (int l = 0; l < W; ++l) {
      const int64_t e_real = belem_[b * W + l];
      const bool pad = e_real < 0;
      const std::size_t e = static_cast<std::size_t>(pad ? belem_[b * W] : e_real);
      for (int a = 0; a < 8; ++a) bnode_[(b * 8 + a) * W + l] = hex_[8 * e + a];
      for (int r = 0; r < 24; ++r) bg_[(b * 24 + r) * W + l] = g_[24 * e + r];
      for (int al = 0; al < 4; ++al)  // hx_alpha = h_alpha . X (reference)
        for (int j = 0; j < 3; ++j) {
          double acc = 0.0;
          for (int a = 0; a < 8; ++a) acc += kHourglassBase[al][a] * x0[3 * hex_[8 * e + a] + j];
          bhx_[(b * 12 + 3 * al + j) * W + l] = acc;
        }
      for (int r = 0; r < 24; ++r) bhgm_[(b * 24 + r) * W + l] = pad ? 0.0 : hg_modes_[24 * e + r];
      bv0_[b * W + l] = pad ? 0.0 : volume0[e];
      if (kind_[e] == 2)
        for (int r = 0; r < 36; ++r) bcg_[(b * 36 + r) * W + l] = Cg_[36 * e + r];
    }
}

double FEBody::stable_dt() const {
  // the minimum is refreshed inside evaluate() (one parallel region less per
  // step: barriers are what two threads pay for on a busy machine)
  if (!(dt_min_ > 0.0)) {
    double dt = std::numeric_limits<double>::infinity();
    for (std::size_t e = 0; e < ne_; ++e) dt = std::min(dt, dt_now_[e]);
    dt_min_ = dt;
  }
  return dt_min_ * params.dt_safety;
}

void FEBody::set_prescribed(const std::vector<int64_t>& nodes, const std::vector<double>& vel,
                            std::array<bool, 3> dofs) {
  if (vel.size() != 3 * nodes.size() && vel.size() != 3)
    throw std::invalid_argument("prescribed velocity must be 3 values or one triple per node");
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const int64_t i = nodes[k];
    if (i < 0 || i >= static_cast<int64_t>(n_)) {
      std::ostringstream os;
      os << "prescribed node " << i << " out of range (mesh has " << n_ << " nodes)";
      throw std::invalid_argument(os.str());
    }
    if (is_rigid_[i]) {
      std::ostringstream os;
      os << "node " << i << " belongs to the rigid group; prescribe the group's motion instead";
      throw std::invalid_argument(os.str());
    }
    for (int c = 0; c < 3; ++c)
      if (dofs[c]) {
        fixed_[3 * i + c] = 1;
        vfix_[3 * i + c] = vel.size() == 3 ? vel[c] : vel[3 * k + c];
      }
  }
}

void FEBody::clear_prescribed() {
  std::fill(fixed_.begin(), fixed_.end(), 0);
  std::fill(vfix_.begin(), vfix_.end(), 0.0);
}

void FEBody::scalar_element(std::size_t e, bool as_form, bool refresh_dt, double& eint,
                            double& ehg, double& dtmin, long long& bad, double& badJ) {
  const int64_t* h = &hex_[8 * e];
  const double* G = &g_[24 * e];
  double xe[24];
  for (int a = 0; a < 8; ++a) {
    const double* xp = &x[3 * h[a]];
    xe[3 * a] = xp[0]; xe[3 * a + 1] = xp[1]; xe[3 * a + 2] = xp[2];
  }
  Mat3 F = Mat3::Zero();
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) F(i, j) += xe[3 * a + i] * G[3 * a + j];
  const double J = F.determinant();
  jacobian[e] = J;
  double fo[24];
  double* fslot = &fe_[eslot_[e]];
  if (!(J > 0.0)) {
#pragma omp critical(fe_inverted)
    if (bad < 0 || static_cast<long long>(e) < bad) { bad = static_cast<long long>(e); badJ = J; }
    for (int k = 0; k < 24; ++k) fslot[k * kHexLanes] = 0.0;
    return;
  }
  const auto& mt = mats_[mat_[e]];
  const Mat3 Finv = F.inverse();
  Mat3 P;
  double W;
  if (kind_[e] == 1) {
    yeoh_[mat_[e]]->piola_known(F, J, Finv, P, W);
  } else if (kind_[e] == 2) {
    svk_piola_global(F, &Cg_[36 * e], P, W);
  } else {
    Mat3 Q;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Q(r, c) = Q_[9 * e + 3 * r + c];
    mt->piola(F, Q, P, W);
  }
  const double V0 = volume0[e];
  element_energy[e] = V0 * W;
  eint += V0 * W;
  Mat3 sig = P * F.transpose() / J;
  sig = 0.5 * (sig + sig.transpose());
  double* so = &stress[6 * e];
  so[0] = sig(0, 0); so[1] = sig(1, 1); so[2] = sig(2, 2);
  so[3] = sig(0, 1); so[4] = sig(1, 2); so[5] = sig(2, 0);
  for (int a = 0; a < 8; ++a) {
    const Vec3 fa = -V0 * (P * Vec3(G[3 * a], G[3 * a + 1], G[3 * a + 2]));
    fo[3 * a] = fa.x(); fo[3 * a + 1] = fa.y(); fo[3 * a + 2] = fa.z();
  }
  if (as_form) {
    // assumed-strain form in the reference frame: the mode vectors pulled
    // back by the element's F, qt = F^-1 q (invariant under rotation), and
    // E = 1/2 sum_a qt_a^T M_a qt_a, M_a = A diag(k_a) A^T.  The forces are
    // its exact gradient, f_I = -sum_a F^-T M_a qt_a (gamma_aI - g_I . qt_a),
    // so the form conserves energy and is objective.
    const double* gm = &gamma_[32 * e];
    const double* mm0 = &hg_modes_[24 * e];
    for (int al = 0; al < 4; ++al) {
      const double* ga = gm + 8 * al;
      double q0 = 0.0, q1 = 0.0, q2 = 0.0;
      for (int a = 0; a < 8; ++a) {
        q0 += ga[a] * xe[3 * a]; q1 += ga[a] * xe[3 * a + 1]; q2 += ga[a] * xe[3 * a + 2];
      }
      const Vec3 qt = Finv * Vec3(q0, q1, q2);
      const double* mm = mm0 + 6 * al;
      const Vec3 mq(mm[0] * qt(0) + mm[3] * qt(1) + mm[5] * qt(2),
                    mm[3] * qt(0) + mm[1] * qt(1) + mm[4] * qt(2),
                    mm[5] * qt(0) + mm[4] * qt(1) + mm[2] * qt(2));
      ehg += 0.5 * qt.dot(mq);
      const Vec3 w = Finv.transpose() * mq;
      for (int a = 0; a < 8; ++a) {
        const double c = ga[a] - (G[3 * a] * qt(0) + G[3 * a + 1] * qt(1) + G[3 * a + 2] * qt(2));
        fo[3 * a] -= c * w(0); fo[3 * a + 1] -= c * w(1); fo[3 * a + 2] -= c * w(2);
      }
    }
  }
  // hourglass (total Lagrangian stiffness form)
  const double k = as_form ? 0.0 : khg_[e];
  if (k > 0.0) {
    const double* gm = &gamma_[32 * e];
    for (int al = 0; al < 4; ++al) {
      Vec3 q = Vec3::Zero();
      for (int a = 0; a < 8; ++a)
        q += gm[8 * al + a] * Vec3(xe[3 * a], xe[3 * a + 1], xe[3 * a + 2]);
      ehg += 0.5 * k * q.squaredNorm();
      for (int a = 0; a < 8; ++a)
        for (int c = 0; c < 3; ++c) fo[3 * a + c] -= k * gm[8 * al + a] * q(c);
    }
  }
  // stable-step update: smallest principal stretch and tangent growth,
  // every kDtRefresh evaluations (shapes change by ~1e-4 in that many steps)
  if (refresh_dt) {
    double lmin, lmax;
    extreme_eigenvalues(F.transpose() * F, lmin, lmax);
    const double smin = std::sqrt(std::max(lmin, 0.0));
    dt_now_[e] = dt_element0[e] * std::min(1.0, smin) / std::sqrt(mt->wave_speed_sq_ratio(F, lmax));
  }
  dtmin = std::min(dtmin, dt_now_[e]);
  for (int k = 0; k < 24; ++k) fslot[k * kHexLanes] = fo[k];
}

void FEBody::evaluate() {
  constexpr int W = kHexLanes;
  const bool as_form = params.hourglass_form == HourglassForm::AssumedStrain;
  const bool refresh_dt = (eval_count_++ % kDtRefresh) == 0;
  double eint = 0.0, ehg = 0.0;
  long long bad = -1;
  double badJ = 0.0;
  double dtmin = std::numeric_limits<double>::infinity();
  p_now_ = pressure_at(time_);
  const bool pressurised = !pface_.empty() && p_now_ != 0.0;
  const std::size_t nfaces = pface_.size() / 4;
  const auto& gr = params.gravity;
#pragma omp parallel if (ne_ >= kParallelMin)
  {
  // the pressure load depends on x only; its face pass needs no barrier of its
  // own (the element loop's barrier precedes the node gather that reads it)
  if (pressurised) {
#pragma omp for schedule(static) nowait
    for (std::size_t fc = 0; fc < nfaces; ++fc) pressure_face_forces(fc);
  }
  if (batched_) {
#pragma omp for reduction(+ : eint, ehg) reduction(min : dtmin) schedule(static)
    for (std::size_t b = 0; b < nb_; ++b) {
      const int32_t m = bmat_[b];
      HexBatchIn in{x.data(), &bnode_[b * 8 * W], &bg_[b * 24 * W], &bhx_[b * 12 * W],
                    &bhgm_[b * 24 * W], &bv0_[b * W], bkind_[b] == 2 ? &bcg_[b * 36 * W] : nullptr,
                    0.0, 0.0, 0.0, 0.0, refresh_dt};
      if (bkind_[b] == 1) {
        const Yeoh* y = yeoh_[m];
        in.c10 = y->c10(); in.c20 = y->c20(); in.c30 = y->c30(); in.bulk = y->bulk();
      }
      alignas(64) double Jb[W], en[W], eh[W], sg[6 * W], dtf[W];
      double* fo = &fe_[b * 24 * W];
      hex_batch_evaluate(in, HexBatchOut{fo, Jb, en, eh, sg, dtf});
      for (int l = 0; l < W; ++l) {
        const int64_t e = belem_[b * W + l];
        if (e < 0) continue;
        jacobian[e] = Jb[l];
        if (!(Jb[l] > 0.0)) {
#pragma omp critical(fe_inverted)
          if (bad < 0 || e < bad) { bad = e; badJ = Jb[l]; }
          for (int k = 0; k < 24; ++k) fo[k * W + l] = 0.0;
          continue;
        }
        element_energy[e] = en[l];
        eint += en[l];
        ehg += eh[l];
        for (int k = 0; k < 6; ++k) stress[6 * e + k] = sg[k * W + l];
        if (refresh_dt) dt_now_[e] = dt_element0[e] * dtf[l];
        dtmin = std::min(dtmin, dt_now_[e]);
      }
    }
  } else {
#pragma omp for reduction(+ : eint, ehg) reduction(min : dtmin) schedule(static)
    for (std::size_t e = 0; e < ne_; ++e) scalar_element(e, as_form, refresh_dt, eint, ehg, dtmin, bad, badJ);
  }
  // (implicit barrier: every element force is written before the gather)
#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n_; ++i) {
    double s[3] = {0.0, 0.0, 0.0};
    for (int64_t k = node_elem_start_[i]; k < node_elem_start_[i + 1]; ++k) {
      const double* fo = &fe_[node_elem_[k]];
      s[0] += fo[0]; s[1] += fo[W]; s[2] += fo[2 * W];
    }
    double fl[3] = {0.0, 0.0, 0.0};
    if (pressurised)
      for (int64_t k = pnode_start_[i]; k < pnode_start_[i + 1]; ++k) {
        const double* pf = &pface_force_[3 * pnode_corner_[k]];
        fl[0] += pf[0]; fl[1] += pf[1]; fl[2] += pf[2];
      }
    for (int c = 0; c < 3; ++c) f_load_[3 * i + c] = fl[c];
    for (int c = 0; c < 3; ++c) {
      f_int_[3 * i + c] = s[c];
      f[3 * i + c] = s[c] + f_ext[3 * i + c] + f_load_[3 * i + c] + mass[i] * gr[c];
    }
  }
  }  // omp parallel
  if (bad >= 0) {
    std::ostringstream os;
    os << "FE element " << bad << " inverted (J = " << badJ << ") at t = " << time_ << " s";
    throw DivergenceError(os.str());
  }
  e_int_ = eint;
  e_hg_ = ehg;
  dt_min_ = dtmin;
  evaluated_ = true;
}

void FEBody::compute_forces(double t, double /*dt_prev*/) {
  time_ = t;
  evaluate();
}

void FEBody::integrate(double dt_kick, double dt) {
  double wext = 0.0, ekn = 0.0, edmp = 0.0, wcon = 0.0;
  const double g0 = params.gravity[0], g1 = params.gravity[1], g2 = params.gravity[2];
  // v^n = v^(n-1/2) + (dt_prev / 2) a^n: the velocity at the force time, so
  // that kinetic_energy_at_forces() and internal_energy() refer to one instant
  const double half_prev = dt_kick - 0.5 * dt;
  const double alpha = params.mass_damping;
  // damping -alpha m v, implicit in v (unconditionally stable):
  // v+ = (v- (1 - alpha dt/2) + dt a) / (1 + alpha dt/2)
  const double dm = 1.0 - 0.5 * alpha * dt_kick, idp = 1.0 / (1.0 + 0.5 * alpha * dt_kick);
#pragma omp parallel for reduction(+ : wext, ekn, edmp, wcon) schedule(static) if (ne_ >= kParallelMin)
  for (std::size_t i = 0; i < n_; ++i) {
    if (is_rigid_[i]) continue;
    const double gi[3] = {g0, g1, g2};
    const double m = mass[i], im = 1.0 / m;  // mass is writable from Python: no cached inverse
    for (int c = 0; c < 3; ++c) {
      const std::size_t k = 3 * i + c;
      const double vold = v[k];
      double vnew;
      if (fixed_[k]) {
        vnew = vfix_[k];
        // the reaction's work: everything but the internal force
        wext += (m * (vnew - vold) / dt_kick - f_int_[k]) * vnew * dt;
        const double vn = 0.5 * (vold + vnew);
        ekn += 0.5 * m * vn * vn;
      } else {
        vnew = (vold * dm + dt_kick * f[k] * im) * idp;
        const double vmid = 0.5 * (vold + vnew);
        edmp += alpha * m * vmid * vmid * dt_kick;
        wext += (f[k] - f_int_[k]) * vnew * dt;
        // what the interactions added: everything but the body's own forces
        wcon += (f[k] - f_int_[k] - f_ext[k] - f_load_[k] - m * gi[c]) * vnew * dt;
        const double vn = vold + half_prev * (f[k] * im - alpha * vold);
        ekn += 0.5 * m * vn * vn;
      }
      v[k] = vnew;
      x[k] += dt * vnew;
    }
  }
  if (!rigid_nodes_.empty()) integrate_rigid(dt_kick, dt, wext, ekn);
  w_ext_ += wext;
  w_contact_ += wcon;
  e_damp_ += edmp;
  e_kin_n_ = ekn;
}

void FEBody::integrate_rigid(double dt_kick, double dt, double& wext, double& ekn) {
  // totals of the forces on the group nodes about the reference point
  const Vec3 c(rigid_center[0], rigid_center[1], rigid_center[2]);
  Vec3 F = Vec3::Zero(), M = Vec3::Zero(), Fo = Vec3::Zero(), Mo = Vec3::Zero();
  Vec3 I(rigid_extra_inertia_[0], rigid_extra_inertia_[1], rigid_extra_inertia_[2]);
  for (const int64_t i : rigid_nodes_) {
    const Vec3 r(x[3 * i] - c.x(), x[3 * i + 1] - c.y(), x[3 * i + 2] - c.z());
    const Vec3 fi(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
    const Vec3 fint(f_int_[3 * i], f_int_[3 * i + 1], f_int_[3 * i + 2]);
    F += fi;
    M += r.cross(fi);
    Fo += fi - fint;
    Mo += r.cross(fi - fint);
    const double m = mass[i];
    I += m * Vec3(r.y() * r.y() + r.z() * r.z(), r.z() * r.z() + r.x() * r.x(),
                  r.x() * r.x() + r.y() * r.y());
  }
  const double alpha = params.mass_damping;
  const double dm = 1.0 - 0.5 * alpha * dt_kick, dp = 1.0 + 0.5 * alpha * dt_kick;
  double vold[6], vnew[6], inertia[6], load[6];
  for (int d = 0; d < 3; ++d) {
    inertia[d] = rigid_mass_;
    inertia[3 + d] = I(d);
    load[d] = F(d);
    load[3 + d] = M(d);
  }
  double wreact = 0.0;
  for (int d = 0; d < 6; ++d) {
    vold[d] = rigid_velocity[d];
    if (rigid_prescribed[d]) {
      // the support takes the tire's whole load, plus the inertia of a
      // change of the prescribed velocity since the last step (set from
      // Python between steps: a speed or spin ramp); so its work includes
      // the kinetic energy it gives the rim
      vold[d] = rigid_v_last_[d];
      vnew[d] = rigid_velocity[d];
      rigid_reaction[d] = inertia[d] * (vnew[d] - vold[d]) / dt_kick - load[d];
    } else {
      // mass damping and the dashpot both centred (trapezoidal in v)
      const double c = 0.5 * rigid_damping[d] * dt_kick / inertia[d];
      vnew[d] = (vold[d] * (dm - c) + dt_kick * (load[d] + rigid_load[d]) / inertia[d]) / (dp + c);
      rigid_reaction[d] = rigid_load[d] - rigid_damping[d] * 0.5 * (vold[d] + vnew[d]);
    }
    rigid_tire_force[d] = load[d];
    rigid_reaction_impulse[d] += rigid_reaction[d] * dt_kick;
    rigid_tire_force_impulse[d] += load[d] * dt_kick;
    wreact += rigid_reaction[d] * vnew[d] * dt;
    rigid_velocity[d] = vnew[d];
    rigid_v_last_[d] = vnew[d];
    const double vn = 0.5 * (vold[d] + vnew[d]);
    if (d < 3) ekn += 0.5 * rigid_extra_mass_ * vn * vn;
    else ekn += 0.5 * rigid_extra_inertia_[d - 3] * vn * vn;
  }
  rigid_elapsed += dt_kick;
  wext += wreact + (Fo.dot(Vec3(vnew[0], vnew[1], vnew[2])) + Mo.dot(Vec3(vnew[3], vnew[4], vnew[5]))) * dt;
  // exact rigid update: c += V dt, R = exp(omega dt) R, x_i = c + R r0_i
  const Vec3 w(vnew[3], vnew[4], vnew[5]);
  const double th = w.norm() * dt;
  if (th > 0.0) rigid_rotation = Eigen::AngleAxisd(th, w.normalized()).toRotationMatrix() * rigid_rotation;
  for (int d = 0; d < 3; ++d) rigid_center[d] += vnew[d] * dt;
  const Vec3 cn(rigid_center[0], rigid_center[1], rigid_center[2]);
  for (std::size_t k = 0; k < rigid_nodes_.size(); ++k) {
    const int64_t i = rigid_nodes_[k];
    const Vec3 xn = cn + rigid_rotation * Vec3(rigid_r0_[3 * k], rigid_r0_[3 * k + 1], rigid_r0_[3 * k + 2]);
    for (int d = 0; d < 3; ++d) {
      const double vi = (xn(d) - x[3 * i + d]) / dt;
      const double vh = 0.5 * (v[3 * i + d] + vi);
      ekn += 0.5 * mass[i] * vh * vh;
      v[3 * i + d] = vi;
      x[3 * i + d] = xn(d);
    }
  }
}

void FEBody::set_rigid(const std::vector<int64_t>& nodes, double extra_mass,
                       std::array<double, 3> extra_inertia, std::array<double, 3> center) {
  if (!(extra_mass >= 0.0)) throw std::invalid_argument("rim mass must be >= 0");
  for (double I : extra_inertia)
    if (!(I >= 0.0)) throw std::invalid_argument("rim inertia must be >= 0");
  std::fill(is_rigid_.begin(), is_rigid_.end(), 0);
  rigid_nodes_.clear();
  rigid_r0_.clear();
  rigid_center = center;
  rigid_rotation = Mat3::Identity();
  rigid_v_last_ = rigid_velocity;
  rigid_mass_ = extra_mass;
  for (const int64_t i : nodes) {
    if (i < 0 || i >= static_cast<int64_t>(n_)) {
      std::ostringstream os;
      os << "rigid node " << i << " out of range (mesh has " << n_ << " nodes)";
      throw std::invalid_argument(os.str());
    }
    if (is_rigid_[i]) continue;
    for (int c = 0; c < 3; ++c)
      if (fixed_[3 * i + c]) {
        std::ostringstream os;
        os << "node " << i << " has prescribed DOFs and cannot join the rigid group";
        throw std::invalid_argument(os.str());
      }
    is_rigid_[i] = 1;
    rigid_nodes_.push_back(i);
    for (int c = 0; c < 3; ++c) rigid_r0_.push_back(x[3 * i + c] - center[c]);
    rigid_mass_ += mass[i];
  }
  rigid_extra_mass_ = extra_mass;
  rigid_extra_inertia_ = extra_inertia;
  rigid_reaction.fill(0.0);
  rigid_tire_force.fill(0.0);
}

void FEBody::set_pressure_faces(const std::vector<int64_t>& faces) {
  if (faces.size() % 4 != 0) throw std::invalid_argument("pressure faces must be F x 4");
  for (std::size_t k = 0; k < faces.size(); ++k)
    if (faces[k] < 0 || faces[k] >= static_cast<int64_t>(n_)) {
      std::ostringstream os;
      os << "pressure face " << k / 4 << " refers to node " << faces[k] << " (mesh has " << n_
         << " nodes)";
      throw std::invalid_argument(os.str());
    }
  pface_ = faces;
  const std::size_t nc = faces.size();
  pface_force_.assign(3 * nc, 0.0);
  pnode_start_.assign(n_ + 1, 0);
  for (std::size_t k = 0; k < nc; ++k) ++pnode_start_[faces[k] + 1];
  for (std::size_t i = 0; i < n_; ++i) pnode_start_[i + 1] += pnode_start_[i];
  pnode_corner_.assign(nc, 0);
  std::vector<int64_t> fill(pnode_start_.begin(), pnode_start_.end() - 1);
  for (std::size_t k = 0; k < nc; ++k) pnode_corner_[fill[faces[k]]++] = static_cast<int64_t>(k);
}

void FEBody::set_pressure(double pressure, double t_start, double t_ramp) {
  if (!std::isfinite(pressure) || pressure < 0.0) {
    std::ostringstream os;
    os << "pressure must be finite and >= 0 Pa, got " << pressure;
    throw std::invalid_argument(os.str());
  }
  if (!(t_ramp >= 0.0) || !std::isfinite(t_start)) throw std::invalid_argument("pressure ramp times must be finite, t_ramp >= 0");
  p_final_ = pressure;
  p_start_ = t_start;
  p_ramp_ = t_ramp;
}

double FEBody::pressure_at(double t) const {
  if (p_ramp_ <= 0.0) return t >= p_start_ ? p_final_ : 0.0;
  const double s = std::clamp((t - p_start_) / p_ramp_, 0.0, 1.0);
  return p_final_ * 0.5 * (1.0 - std::cos(M_PI * s));
}

void FEBody::pressure_face_forces(std::size_t fc) {
  const double gp = 1.0 / std::sqrt(3.0);
  const double xi[4] = {-1, 1, 1, -1}, eta[4] = {-1, -1, 1, 1};
  const int64_t* q = &pface_[4 * fc];
  double* out = &pface_force_[12 * fc];
  std::fill(out, out + 12, 0.0);
  Vec3 X[4];
  for (int a = 0; a < 4; ++a) X[a] = Vec3(x[3 * q[a]], x[3 * q[a] + 1], x[3 * q[a] + 2]);
  for (int g = 0; g < 4; ++g) {
    const double s = xi[g] * gp, t = eta[g] * gp;
    Vec3 xs = Vec3::Zero(), xt = Vec3::Zero();
    double N[4];
    for (int a = 0; a < 4; ++a) {
      N[a] = 0.25 * (1 + xi[a] * s) * (1 + eta[a] * t);
      xs += 0.25 * xi[a] * (1 + eta[a] * t) * X[a];
      xt += 0.25 * eta[a] * (1 + xi[a] * s) * X[a];
    }
    const Vec3 nda = xs.cross(xt);  // outward area element (unit Gauss weights)
    for (int a = 0; a < 4; ++a)
      for (int c = 0; c < 3; ++c) out[3 * a + c] -= p_now_ * N[a] * nda(c);
  }
}

double FEBody::kinetic_energy() const {
  double e = 0.0;
  for (int d = 0; d < 3; ++d)
    e += 0.5 * rigid_extra_mass_ * rigid_velocity[d] * rigid_velocity[d] +
         0.5 * rigid_extra_inertia_[d] * rigid_velocity[3 + d] * rigid_velocity[3 + d];
#pragma omp parallel for reduction(+ : e) if (ne_ >= kParallelMin)
  for (std::size_t i = 0; i < n_; ++i)
    e += 0.5 * mass[i] * (v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]);
  return e;
}

}  // namespace snowtire::fem
