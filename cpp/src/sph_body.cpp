#include "snowtire/sph/sph_body.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "snowtire/core/sym3.hpp"
#include "snowtire/solver/stepper.hpp"

#ifdef SNOWTIRE_HAVE_OPENMP
#include <omp.h>
#endif

namespace snowtire::sph {

namespace {
using clock_t_ = std::chrono::steady_clock;
inline double seconds_since(clock_t_::time_point t0) {
  return std::chrono::duration<double>(clock_t_::now() - t0).count();
}
inline double ipow(double b, double e) {
  // integer exponents by multiplication (no pow per pair)
  const double r = std::round(e);
  if (std::abs(r - e) < 1e-12 && r >= 0 && r <= 8) {
    double out = 1.0;
    for (int k = 0; k < static_cast<int>(r); ++k) out *= b;
    return out;
  }
  return std::pow(b, e);
}
// dW/dr / r of a pair at squared distance r2 whose support radius is
// hs = h_i + h_j = 2 h_ij; 0 outside the support (skin pairs).  Single
// precision, as stored in the pair lists (neighbors.hpp).
template <int DIM>
inline float kernel_grad_factor(KernelType kt, double sigma, double r2, double hs) {
  if (r2 >= hs * hs || r2 == 0.0) return 0.0f;
  const double r = std::sqrt(r2);
  const double ih = 2.0 / hs;
  double w, dw;
  kernel_shape(kt, r * ih, w, dw);
  double ihd = ih * ih;
  if (DIM == 3) ihd *= ih;
  return static_cast<float>(sigma * ihd * ih * dw / r);
}
// y = Q x (+ b): a ghost's position (b given) or velocity (b null) from its parent's
inline void mirror_apply(const double* Q, const double* b, const double* x, double* y) {
  for (int a = 0; a < 3; ++a)
    y[a] = Q[3 * a] * x[0] + Q[3 * a + 1] * x[1] + Q[3 * a + 2] * x[2] + (b ? b[a] : 0.0);
}
// Equivalent (von Mises) strain rate sqrt(2/3 D':D') (1/s) of a rate of
// deformation D (Voigt, tensor shear components: D[XY] = D_xy), the measure
// UpdateContext::strain_rate carries (the material-point driver's nominal rate
// is the same measure of its imposed D).
inline double equivalent_strain_rate(const double D[6]) {
  const double m = (D[XX] + D[YY] + D[ZZ]) * (1.0 / 3.0);
  const double a = D[XX] - m, b = D[YY] - m, c = D[ZZ] - m;
  const double dd = a * a + b * b + c * c + 2.0 * (D[XY] * D[XY] + D[YZ] * D[YZ] + D[ZX] * D[ZX]);
  return std::sqrt(2.0 / 3.0 * dd);
}
// below this many particles the loops run on one thread (OpenMP overhead
// exceeds the work, and idle spinning threads hurt when cores are shared)
constexpr std::size_t kParallelMin = 4096;
}  // namespace

void initial_internal_variables(const ConstitutiveModel& model, const double sigma[6],
                                double* q) {
  if (model.n_internal() <= 0) return;
  model.init_internal(q);
  const auto* snow = dynamic_cast<const SnowModel*>(&model);
  if (!snow) return;
  const SnowMechanisms& mech = snow->mechanisms();
  const double lam = mech.cap_max_compaction, py = mech.cap_pressure;
  const double p0 = -(sigma[XX] + sigma[YY] + sigma[ZZ]) / 3.0;
  if (!(lam > 0.0) || !(p0 > 0.0) || !std::isfinite(p0)) return;
  double ec = lam * p0 / (p0 + py);   // p_c(ec) = p0: on the cap (theory: e_c = p_c^-1(p0))
  // Round-off of lam - ec may leave p_c(ec) a hair below p0 (p0 >> p_y): step
  // ec up by ulps until the start is on or inside the cap, so the first
  // update sees no violation (it never moves ec by more than a few ulps).
  for (int k = 0; k < 64 && snow->cap_pressure(ec) < p0 && ec < lam; ++k)
    ec = std::nextafter(ec, lam);
  q[1] = ec;
}

SPHBody::SPHBody(ParticleStore store, std::vector<ModelPtr> models, SPHParams params,
                 std::vector<double> material_temperature)
    : p_(std::move(store)), models_(std::move(models)), prm_(params),
      kernel_(params.kernel, params.dim), temperature_(std::move(material_temperature)) {
  if (models_.empty()) throw std::invalid_argument("SPH body needs at least one material model");
  for (const auto& mdl : models_)
    if (!mdl) throw std::invalid_argument("SPH body: a material model is null");
  if (temperature_.empty())
    temperature_.assign(models_.size(), std::numeric_limits<double>::quiet_NaN());
  if (temperature_.size() != models_.size())
    throw std::invalid_argument("SPH body: material_temperature needs one value (deg C) per "
                                "material model: got " + std::to_string(temperature_.size()) +
                                " for " + std::to_string(models_.size()) + " models");
  for (double t : temperature_)
    if (std::isinf(t))
      throw std::invalid_argument("SPH body: a material temperature is infinite (deg C; NaN "
                                  "means unknown)");
  for (std::size_t i = 0; i < p_.n; ++i) {
    if (p_.material[i] < 0 || p_.material[i] >= static_cast<int32_t>(models_.size()))
      throw std::invalid_argument("particle material id out of range");
    if (!(p_.mass[i] > 0.0)) throw std::invalid_argument("particle mass must be > 0");
    if (!(p_.rho[i] > 0.0)) throw std::invalid_argument("particle density must be > 0");
    if (!(p_.h[i] > 0.0)) throw std::invalid_argument("particle smoothing length must be > 0");
    if (p_.h0[i] <= 0.0) p_.h0[i] = p_.h[i];
  }
  if (prm_.dim == 2) {
    for (std::size_t i = 0; i < p_.n; ++i) { p_.x[3 * i + 2] = 0.0; p_.v[3 * i + 2] = 0.0; }
    prm_.gravity[2] = 0.0;
  }
  Kmat_.resize(models_.size());
  Gmat_.resize(models_.size());
  inv_2G_.resize(models_.size());
  inv_3K_.resize(models_.size());
  varying_.assign(models_.size(), 0);
  for (std::size_t m = 0; m < models_.size(); ++m) {
    Kmat_[m] = models_[m]->bulk_modulus();
    Gmat_[m] = models_[m]->shear_modulus();
    inv_2G_[m] = 0.5 / Gmat_[m];
    inv_3K_[m] = 1.0 / (3.0 * Kmat_[m]);
    varying_[m] = models_[m]->state_dependent_moduli() ? 1 : 0;
    any_varying_ = any_varying_ || varying_[m];
  }
  double w, dw;
  kernel_shape(prm_.kernel, prm_.as_q_spacing, w, dw);
  w_spacing_ = w;
  // initialise internal variables at each particle's initial stress (on the
  // compaction cap where a model has one: initial_internal_variables)
  for (std::size_t i = 0; i < p_.n; ++i) {
    const auto& mdl = models_[p_.material[i]];
    if (mdl->n_internal() > p_.n_internal)
      throw std::invalid_argument("particle store has too few internal variables for " + mdl->name());
    if (mdl->n_internal() > 0)
      initial_internal_variables(*mdl, &p_.sigma[6 * i], &p_.internal[i * p_.n_internal]);
  }
  sound_.resize(p_.n);
  s_over_rho2_.resize(6 * p_.n);
}

double SPHBody::material_temperature(int m) const {
  if (m < 0 || m >= static_cast<int>(temperature_.size()))
    throw std::out_of_range("no material " + std::to_string(m));
  return temperature_[m];
}

void SPHBody::set_material_temperature(int m, double celsius) {
  if (m < 0 || m >= static_cast<int>(temperature_.size()))
    throw std::out_of_range("no material " + std::to_string(m));
  if (std::isinf(celsius))
    throw std::invalid_argument("material temperature must be finite (deg C) or NaN (unknown)");
  temperature_[m] = celsius;
}

UpdateContext SPHBody::context(std::size_t i, double dt) const {
  UpdateContext ctx;
  ctx.dt = dt;
  ctx.density = p_.rho[i];
  ctx.temperature = temperature_[p_.material[i]];
  double D[6];
  sym_part(&p_.L[9 * i], D);
  ctx.strain_rate = equivalent_strain_rate(D);
  return ctx;
}

double SPHBody::wave_modulus(std::size_t i) const {
  const int m = p_.material[i];
  if (!varying_[m]) return Kmat_[m] + 4.0 / 3.0 * Gmat_[m];
  const int nint = p_.n_internal;
  return models_[m]->wave_modulus(nint > 0 ? &p_.internal[i * nint] : nullptr, context(i, 0.0));
}

int SPHBody::threads() const {
#ifdef SNOWTIRE_HAVE_OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

double SPHBody::kinetic_energy() const {
  double e = 0.0;
#pragma omp parallel for reduction(+ : e) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
    const double* v = &p_.v[3 * i];
    e += 0.5 * p_.mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  return e;
}

void SPHBody::check_finite(double t) const {
  // Diverged: a non-finite value, a non-positive density, or a speed above
  // 10x the largest elastic wave speed (no physical snow flow gets there:
  // particles ejected by a tire move at a few times the tire speed, << c).
  double rho_min = 1e300;
#pragma omp parallel for reduction(min : rho_min) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) rho_min = std::min(rho_min, p_.rho[i]);
  double cmax = 0.0;
  for (std::size_t m = 0; m < Kmat_.size(); ++m)
    if (!varying_[m])
      cmax = std::max(cmax, std::sqrt((Kmat_[m] + 4.0 / 3.0 * Gmat_[m]) / std::max(rho_min, 1e-30)));
  if (any_varying_) {
    // state-dependent moduli: the largest wave speed any particle has now (its
    // own modulus at its own density; a non-finite state is caught below)
    double cv = 0.0;
#pragma omp parallel for reduction(max : cv) if (p_.n >= kParallelMin)
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
      if (!varying_[p_.material[i]]) continue;
      const double c = std::sqrt(wave_modulus(i) / std::max(p_.rho[i], 1e-30));
      if (c > cv) cv = c;
    }
    cmax = std::max(cmax, cv);
  }
  const double vlim2 = std::pow(10.0 * cmax, 2);
  long long bad = -1;
#pragma omp parallel for reduction(max : bad) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
    double s = p_.x[3 * i] + p_.x[3 * i + 1] + p_.x[3 * i + 2] + p_.rho[i] + p_.h[i];
    for (int c = 0; c < 6; ++c) s += p_.sigma[6 * i + c];
    const double* v = &p_.v[3 * i];
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (!std::isfinite(s) || !(v2 <= vlim2) || !(p_.rho[i] > 0.0)) bad = std::max<long long>(bad, i);
  }
  if (bad >= 0) {
    std::ostringstream os;
    os << "SPH state diverged at t = " << t << " s (step " << step_ << "): particle id "
       << p_.id[bad] << " at (" << p_.x[3 * bad] << ", " << p_.x[3 * bad + 1] << ", "
       << p_.x[3 * bad + 2] << ") m has velocity (" << p_.v[3 * bad] << ", " << p_.v[3 * bad + 1]
       << ", " << p_.v[3 * bad + 2] << ") m/s, density " << p_.rho[bad] << " kg/m^3";
    throw solver::DivergenceError(os.str());
  }
}

double SPHBody::stable_dt() const {
  double dtmin = 1e300;
  const int dim = prm_.dim;
#pragma omp parallel for reduction(min : dtmin) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
    const int m = p_.material[i];
    // the particle's own sound speed where its model's moduli vary with the state
    const double M = varying_[m] ? wave_modulus(i) : Kmat_[m] + 4.0 / 3.0 * Gmat_[m];
    const double c = std::sqrt(M / p_.rho[i]);
    const double* v = &p_.v[3 * i];
    const double vm = std::sqrt(v[0] * v[0] + v[1] * v[1] + (dim == 3 ? v[2] * v[2] : 0.0));
    const double dt = p_.h[i] / (c + vm);
    if (!(dt >= 0.0)) dtmin = -1.0;  // NaN -> reported by check_finite
    else dtmin = std::min(dtmin, dt);
  }
  if (!(dtmin > 0.0)) check_finite(last_time_);
  return prm_.cfl * dtmin;
}

void SPHBody::update_neighbours() {
  if (any_frozen_) {
    frozen_mask_.resize(p_.n);
    for (std::size_t i = 0; i < p_.n; ++i) frozen_mask_[i] = p_.motion[i] == Frozen ? 1 : 0;
  }
  double hmax = 0.0;
  for (std::size_t i = 0; i < p_.n; ++i) hmax = std::max(hmax, p_.h[i]);
  skin_ = prm_.neighbour_skin * 2.0 * hmax;
  build_pairs(prm_.dim, p_.n, p_.x.data(), p_.h.data(), 2.0, skin_, 8 * threads(), grid_, pairs_,
              any_frozen_ ? frozen_mask_.data() : nullptr);
  lists_dirty_ = false;
  x_build_ = p_.x;
  h_build_ = p_.h;
  build_ghosts(hmax);
  ++n_rebuilds_;
}

std::array<long long, 2> SPHBody::set_active_window(int axis, double lo, double hi) {
  if (axis < 0 || axis >= prm_.dim)
    throw std::invalid_argument("active window axis must be 0, 1 (or 2 in 3D), got " + std::to_string(axis));
  if (std::isnan(lo) || std::isnan(hi) || !(lo <= hi))
    throw std::invalid_argument("active window needs lo <= hi (m), both not NaN");
  long long changed = 0, frozen = 0;
  double ek = 0.0;
  for (std::size_t i = 0; i < p_.n; ++i) {
    const double c = p_.x[3 * i + axis];
    const bool inside = c >= lo && c <= hi;
    int8_t& mo = p_.motion[i];
    if (mo == Free && !inside) {
      double* v = &p_.v[3 * i];
      ek += 0.5 * p_.mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      v[0] = v[1] = v[2] = 0.0;
      p_.drho[i] = 0.0;
      for (int k = 0; k < 9; ++k) p_.L[9 * i + k] = 0.0;
      mo = Frozen;
      ++changed;
    } else if (mo == Frozen && inside) {
      mo = Free;
      ++changed;
    }
    frozen += mo == Frozen;
  }
  e_frozen_ += ek;
  any_frozen_ = frozen > 0;
  if (changed) {
    lists_dirty_ = true;
    ++activity_epoch_;
  }
  return {frozen, changed};
}

void SPHBody::set_external_force(const std::vector<double>& f) {
  const std::size_t n = p_.n;
  if (f.size() != 3 * n)
    throw std::invalid_argument("external force must have " + std::to_string(n) +
                                " rows of 3 (N), got " + std::to_string(f.size()) + " values");
  for (std::size_t k = 0; k < f.size(); ++k)
    if (!std::isfinite(f[k]))
      throw std::invalid_argument("external force must be finite, got a non-finite value in row " +
                                  std::to_string(k / 3));
  if (ext_slot_ < 0) ext_slot_ = p_.add_aux(3);
  double* dst = p_.aux[ext_slot_].data();
  for (std::size_t i = 0; i < n; ++i) {
    dst[3 * i] = f[3 * i];
    dst[3 * i + 1] = f[3 * i + 1];
    dst[3 * i + 2] = prm_.dim == 3 ? f[3 * i + 2] : 0.0;
  }
}

void SPHBody::clear_external_force() {
  if (ext_slot_ >= 0) std::fill(p_.aux[ext_slot_].begin(), p_.aux[ext_slot_].end(), 0.0);
}

long long SPHBody::n_frozen() const {
  long long c = 0;
  for (std::size_t i = 0; i < p_.n; ++i) c += p_.motion[i] == Frozen;
  return c;
}

int SPHBody::add_symmetry_plane(std::array<double, 3> point, std::array<double, 3> normal) {
  if (planes_.size() >= 16) throw std::invalid_argument("at most 16 symmetry planes");
  if (prm_.dim == 2) { point[2] = 0.0; if (normal[2] != 0.0)
    throw std::invalid_argument("symmetry plane normal must lie in the x-y plane in 2D"); }
  const double len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (!(len > 0.0) || !std::isfinite(len)) throw std::invalid_argument("symmetry plane normal must be non-zero");
  for (double& c : normal) c /= len;
  SymmetryPlane sp;
  sp.point = point;
  sp.normal = normal;
  for (std::size_t i = 0; i < p_.n; ++i) {
    const double d = sp.distance(&p_.x[3 * i]);
    if (d < 0.0) {
      std::ostringstream os;
      os << "particle id " << p_.id[i] << " at (" << p_.x[3 * i] << ", " << p_.x[3 * i + 1] << ", "
         << p_.x[3 * i + 2] << ") m lies " << -d << " m behind the symmetry plane";
      throw std::invalid_argument(os.str());
    }
  }
  planes_.push_back(sp);
  pairs_.blocks.clear();   // rebuild lists (and ghosts) at the next evaluation
  return static_cast<int>(planes_.size()) - 1;
}

void SPHBody::build_ghosts(double hmax) {
  ghost_parent_.clear(); ghost_Q_.clear(); ghost_b_.clear();
  ghost_mask_.clear(); ghost_last_.clear();
  const std::size_t n = p_.n;
  gp_start_.assign(n + 1, 0);
  gp_j_.clear(); gp_F_.clear();
  if (planes_.empty()) { ghost_x_.clear(); return; }
  // A (particle, ghost) pair can come within the support h_i + h_g only if the
  // ghost's parent is within 2 h_max + skin of the plane (same skin argument as
  // the real pairs: both move with real particles).
  const double R = 2.0 * hmax + skin_;
  const double tiny = 1e-9 * R;
  ghost_x_.clear();
  for (std::size_t k = 0; k < planes_.size(); ++k) {
    const auto& P = planes_[k];
    const double* nn = P.normal.data();
    double Qp[9], bp[3];
    const double pn = P.point[0] * nn[0] + P.point[1] * nn[1] + P.point[2] * nn[2];
    for (int a = 0; a < 3; ++a) {
      for (int c = 0; c < 3; ++c) Qp[3 * a + c] = (a == c ? 1.0 : 0.0) - 2.0 * nn[a] * nn[c];
      bp[a] = 2.0 * pn * nn[a];
    }
    auto add = [&](int32_t parent, const double* Q0, const double* b0, uint32_t mask) {
      double Q[9], b[3], y[3];
      for (int a = 0; a < 3; ++a) {
        b[a] = bp[a];
        for (int c = 0; c < 3; ++c) {
          double s = 0.0;
          for (int e = 0; e < 3; ++e) s += Qp[3 * a + e] * Q0[3 * e + c];
          Q[3 * a + c] = s;
          b[a] += Qp[3 * a + c] * b0[c];
        }
      }
      mirror_apply(Q, b, &p_.x[3 * static_cast<std::size_t>(parent)], y);
      ghost_parent_.push_back(parent);
      ghost_Q_.insert(ghost_Q_.end(), Q, Q + 9);
      ghost_b_.insert(ghost_b_.end(), b, b + 3);
      ghost_x_.insert(ghost_x_.end(), y, y + 3);
      ghost_mask_.push_back(mask | (1u << k));
      ghost_last_.push_back(static_cast<uint8_t>(k));
    };
    const std::size_t n_before = ghost_parent_.size();
    static const double I9[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, Z3[3] = {0, 0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      const double d = P.distance(&p_.x[3 * i]);
      if (d > tiny && d < R) add(static_cast<int32_t>(i), I9, Z3, 0u);
    }
    for (std::size_t g = 0; g < n_before; ++g) {   // images of earlier planes' ghosts
      const double d = P.distance(&ghost_x_[3 * g]);
      if (d > tiny && d < R) {
        const double Q0[9] = {ghost_Q_[9 * g], ghost_Q_[9 * g + 1], ghost_Q_[9 * g + 2],
                              ghost_Q_[9 * g + 3], ghost_Q_[9 * g + 4], ghost_Q_[9 * g + 5],
                              ghost_Q_[9 * g + 6], ghost_Q_[9 * g + 7], ghost_Q_[9 * g + 8]};
        const double b0[3] = {ghost_b_[3 * g], ghost_b_[3 * g + 1], ghost_b_[3 * g + 2]};
        add(ghost_parent_[g], Q0, b0, ghost_mask_[g]);
      }
    }
  }
  const std::size_t ng = ghost_parent_.size();
  ghost_v_.assign(3 * ng, 0.0);
  if (ng == 0) return;
  // ghosts binned on a sorted cell-key list; each particle near a plane looks
  // up the 27 (9 in 2D) cells around it
  const int dim = prm_.dim;
  double lo[3] = {1e300, 1e300, 1e300};
  for (std::size_t g = 0; g < ng; ++g)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], ghost_x_[3 * g + a]);
  auto cell_of = [&](const double* y, int64_t c[3]) {
    for (int a = 0; a < 3; ++a) c[a] = a < dim ? static_cast<int64_t>(std::floor((y[a] - lo[a]) / R)) : 0;
  };
  constexpr int64_t kSpan = 1 << 20;    // cells per axis in the key (offset keeps keys positive)
  auto key = [&](const int64_t c[3]) { return ((c[2] + 2) * kSpan + (c[1] + 2)) * kSpan + (c[0] + 2); };
  std::vector<std::pair<int64_t, int32_t>> keyed(ng);
  for (std::size_t g = 0; g < ng; ++g) {
    int64_t c[3];
    cell_of(&ghost_x_[3 * g], c);
    keyed[g] = {key(c), static_cast<int32_t>(g)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::vector<int32_t>> near(n);
  const double* x = p_.x.data();
  const double* h = p_.h.data();
#pragma omp parallel for schedule(dynamic, 256) if (n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    if (p_.motion[i] == Frozen) continue;   // a frozen particle needs no sums
    bool close = false;
    for (const auto& P : planes_) close = close || P.distance(&x[3 * i]) < R;
    if (!close) continue;
    int64_t c[3];
    cell_of(&x[3 * i], c);
    const int rz = dim == 3 ? 1 : 0;
    for (int dz = -rz; dz <= rz; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int64_t cc[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
          if (cc[0] < -1 || cc[1] < -1 || cc[2] < -1) continue;
          const int64_t kk = key(cc);
          auto it = std::lower_bound(keyed.begin(), keyed.end(), std::make_pair(kk, int32_t(-1)));
          for (; it != keyed.end() && it->first == kk; ++it) {
            const int32_t g = it->second;
            const double* y = &ghost_x_[3 * static_cast<std::size_t>(g)];
            double r2 = 0.0;
            for (int a = 0; a < 3; ++a) r2 += (x[3 * i + a] - y[a]) * (x[3 * i + a] - y[a]);
            const double lim = h[i] + h[ghost_parent_[g]] + skin_;
            if (r2 < lim * lim) near[i].push_back(g);
          }
        }
  }
  for (std::size_t i = 0; i < n; ++i) gp_start_[i + 1] = gp_start_[i] + static_cast<int32_t>(near[i].size());
  gp_j_.resize(gp_start_[n]);
  gp_F_.assign(gp_start_[n], 0.0f);
  for (std::size_t i = 0; i < n; ++i) std::copy(near[i].begin(), near[i].end(), gp_j_.begin() + gp_start_[i]);
}

void SPHBody::refresh_ghost_kinematics() {
  const std::size_t ng = ghost_parent_.size();
  ghost_x_.resize(3 * ng);
  ghost_v_.resize(3 * ng);
  for (std::size_t g = 0; g < ng; ++g) {
    const double* Q = &ghost_Q_[9 * g];
    const std::size_t pg = static_cast<std::size_t>(ghost_parent_[g]);
    mirror_apply(Q, &ghost_b_[3 * g], &p_.x[3 * pg], &ghost_x_[3 * g]);
    mirror_apply(Q, nullptr, &p_.v[3 * pg], &ghost_v_[3 * g]);
  }
}

namespace {
// o = Q A Q^T for a 3x3 matrix A (row-major)
inline void rotate_full(const double* Q, const double* A, double* o) {
  double T[9];
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) T[3 * a + c] = Q[3 * a] * A[c] + Q[3 * a + 1] * A[3 + c] + Q[3 * a + 2] * A[6 + c];
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) o[3 * a + c] = T[3 * a] * Q[3 * c] + T[3 * a + 1] * Q[3 * c + 1] + T[3 * a + 2] * Q[3 * c + 2];
}
inline void rotate_voigt(const double* Q, const double* s, double* o) {
  const double A[9] = {s[XX], s[XY], s[ZX], s[XY], s[YY], s[YZ], s[ZX], s[YZ], s[ZZ]};
  double B[9];
  rotate_full(Q, A, B);
  o[XX] = B[0]; o[YY] = B[4]; o[ZZ] = B[8]; o[XY] = B[1]; o[YZ] = B[5]; o[ZX] = B[2];
}
}  // namespace

template <int NS>
void SPHBody::refresh_ghost_stress() {
  const std::size_t ng = ghost_parent_.size();
  ghost_sr_.resize(NS * ng);
  const bool art = prm_.artificial_stress;
  ghost_art_.resize(art ? 6 * ng : 0);
  for (std::size_t g = 0; g < ng; ++g) {
    const double* Q = &ghost_Q_[9 * g];
    const std::size_t pg = static_cast<std::size_t>(ghost_parent_[g]);
    if constexpr (NS == 9) rotate_full(Q, &s_over_rho2_[9 * pg], &ghost_sr_[9 * g]);
    else rotate_voigt(Q, &s_over_rho2_[6 * pg], &ghost_sr_[6 * g]);
    if (art) rotate_voigt(Q, &art_[6 * pg], &ghost_art_[6 * g]);
  }
}

void SPHBody::reflect_through_planes() {
  const std::size_t n = p_.n;
  for (const auto& P : planes_) {
    const double* nn = P.normal.data();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
      if (p_.motion[i] != Free) continue;
      double* x = &p_.x[3 * i];
      double* v = &p_.v[3 * i];
      const double d = P.distance(x);
      if (d >= 0.0) continue;
      const double vn = v[0] * nn[0] + v[1] * nn[1] + v[2] * nn[2];
      for (int a = 0; a < 3; ++a) {
        x[a] -= 2.0 * d * nn[a];
        if (vn < 0.0) v[a] -= 2.0 * vn * nn[a];
      }
    }
  }
}

bool SPHBody::lists_need_rebuild() const {
  if (lists_dirty_ || pairs_.blocks.empty() || x_build_.size() != p_.x.size()) return true;
  // A pair can enter the support radius h_i + h_j only after the two particles
  // closed in by the skin: 2 max|dx| + 2 max(dh) >= skin.
  double d2max = 0.0, dhmax = 0.0;
  const bool par = p_.n >= kParallelMin;
#pragma omp parallel for reduction(max : d2max, dhmax) if (par)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
    double d2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double dx = p_.x[3 * i + d] - x_build_[3 * i + d];
      d2 += dx * dx;
    }
    d2max = std::max(d2max, d2);
    dhmax = std::max(dhmax, p_.h[i] - h_build_[i]);
  }
  return 2.0 * std::sqrt(d2max) + 2.0 * dhmax >= skin_;
}

std::pair<long long, long long> SPHBody::find_coincident(double tol) const {
  for (const auto& b : pairs_.blocks)
    for (std::size_t k = 0; k < b.i.size(); ++k) {
      const int32_t i = b.i[k];
      for (int32_t e = b.start[k]; e < b.start[k + 1]; ++e) {
        const int32_t j = b.j[e];
        double r2 = 0.0;
        for (int d = 0; d < 3; ++d) {
          const double dx = p_.x[3 * i + d] - p_.x[3 * j + d];
          r2 += dx * dx;
        }
        const double hm = std::min(p_.h[i], p_.h[j]);
        if (r2 < tol * tol * hm * hm) return {i, j};
      }
    }
  return {-1, -1};
}

template <class F>
void SPHBody::for_each_block_coloured(F&& f) {
  // Even chunks, then odd chunks: chunks of one parity never touch the same
  // particles (see neighbors.hpp), so both sides of a pair are written directly.
  const int nb = static_cast<int>(pairs_.blocks.size());
  const bool par = p_.n >= kParallelMin;
  for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for schedule(dynamic, 1) if (par)
    for (int b = colour; b < nb; b += 2) f(pairs_.blocks[b]);
  }
}

template <int DIM, int KT>
void SPHBody::rate_pass() {
  const std::size_t n = p_.n;
  double* drho = p_.drho.data();
  double* Lg = p_.L.data();
  const bool par = n >= kParallelMin;
  const bool corr = prm_.gradient_correction;
  Mcorr_.resize(corr ? 6 * n : 0);
  double* Mc = Mcorr_.data();
#pragma omp parallel for schedule(static) if (par)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    drho[i] = 0.0;
    for (int c = 0; c < 9; ++c) Lg[9 * i + c] = 0.0;
    if (corr) for (int c = 0; c < 6; ++c) Mc[6 * i + c] = 0.0;
  }
  const double* x = p_.x.data();
  const double* v = p_.v.data();
  const double* m = p_.mass.data();
  const double* rho = p_.rho.data();
  const double* h = p_.h.data();
  const double sig = kernel_.sigma;
  constexpr KernelType kt = static_cast<KernelType>(KT);
  vol_.resize(n);
  double* vol = vol_.data();
#pragma omp parallel for schedule(static) if (par)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) vol[i] = m[i] / rho[i];
  for_each_block_coloured([&](PairList::Block& blk) {
    for (std::size_t k = 0; k < blk.i.size(); ++k) {
      const int32_t i = blk.i[k];
      const double xi0 = x[3 * i], xi1 = x[3 * i + 1], xi2 = x[3 * i + 2];
      const double vi0 = v[3 * i], vi1 = v[3 * i + 1], vi2 = v[3 * i + 2];
      const double hi = h[i], mi = m[i], voli = vol[i];
      double dr_i = 0.0, Li[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, Mi[6] = {0, 0, 0, 0, 0, 0};
      for (int32_t e = blk.start[k]; e < blk.start[k + 1]; ++e) {
        const int32_t j = blk.j[e];
        const double dx0 = xi0 - x[3 * j], dx1 = xi1 - x[3 * j + 1];
        const double dx2 = DIM == 3 ? xi2 - x[3 * j + 2] : 0.0;
        const double r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2;
        const float Ff = kernel_grad_factor<DIM>(kt, sig, r2, hi + h[j]);
        blk.fgrad[e] = Ff;
        if (Ff == 0.0f) continue;                     // skin pair
        const double F = Ff;                          // grad_i W = F * (x_i - x_j)
        const double g0 = F * dx0, g1 = F * dx1, g2 = F * dx2;
        const double v0 = vi0 - v[3 * j], v1 = vi1 - v[3 * j + 1];
        const double v2 = DIM == 3 ? vi2 - v[3 * j + 2] : 0.0;
        const double vg = v0 * g0 + v1 * g1 + v2 * g2;
        const double mj = m[j], volj = vol[j];
        dr_i += mj * vg;
        drho[j] += mi * vg;
        double* Lj = Lg + 9 * static_cast<std::size_t>(j);
        // L_i -= vol_j (v_ij x grad_i W);  L_j -= vol_i (v_ij x grad_i W)
        if (DIM == 3) {
          const double G[9] = {v0 * g0, v0 * g1, v0 * g2, v1 * g0, v1 * g1,
                               v1 * g2, v2 * g0, v2 * g1, v2 * g2};
          for (int c = 0; c < 9; ++c) { Li[c] -= volj * G[c]; Lj[c] -= voli * G[c]; }
        } else {
          const double G00 = v0 * g0, G01 = v0 * g1, G10 = v1 * g0, G11 = v1 * g1;
          Li[0] -= volj * G00; Li[1] -= volj * G01; Li[3] -= volj * G10; Li[4] -= volj * G11;
          Lj[0] -= voli * G00; Lj[1] -= voli * G01; Lj[3] -= voli * G10; Lj[4] -= voli * G11;
        }
        if (corr) {
          // (x_j - x_i) (x) grad_i W = -F dx (x) dx, the same for i and j
          double* Mj = Mc + 6 * static_cast<std::size_t>(j);
          const double D[6] = {-dx0 * g0, -dx1 * g1, -dx2 * g2, -dx0 * g1, -dx1 * g2, -dx2 * g0};
          for (int c = 0; c < 6; ++c) { Mi[c] += volj * D[c]; Mj[c] += voli * D[c]; }
        }
      }
      drho[i] += dr_i;
      for (int c = 0; c < 9; ++c) Lg[9 * i + c] += Li[c];
      if (corr) for (int c = 0; c < 6; ++c) Mc[6 * i + c] += Mi[c];
    }
  });
  if (ghost_parent_.empty()) return;
  // (particle, ghost) pairs: one-sided, the ghost is not integrated
  const double* gx = ghost_x_.data();
  const double* gv = ghost_v_.data();
  const int32_t* gpar = ghost_parent_.data();
#pragma omp parallel for schedule(dynamic, 256) if (par)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    if (gp_start_[i] == gp_start_[i + 1]) continue;
    double dr_i = 0.0, Li[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, Mi[6] = {0, 0, 0, 0, 0, 0};
    for (int32_t e = gp_start_[i]; e < gp_start_[i + 1]; ++e) {
      const int32_t g = gp_j_[e];
      const int32_t j = gpar[g];
      const double dx0 = x[3 * i] - gx[3 * g], dx1 = x[3 * i + 1] - gx[3 * g + 1];
      const double dx2 = DIM == 3 ? x[3 * i + 2] - gx[3 * g + 2] : 0.0;
      const double r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2;
      const float Ff = kernel_grad_factor<DIM>(kt, sig, r2, h[i] + h[j]);
      gp_F_[e] = Ff;
      if (Ff == 0.0f) continue;
      const double F = Ff;
      const double g0 = F * dx0, g1 = F * dx1, g2 = F * dx2;
      const double v0 = v[3 * i] - gv[3 * g], v1 = v[3 * i + 1] - gv[3 * g + 1];
      const double v2 = DIM == 3 ? v[3 * i + 2] - gv[3 * g + 2] : 0.0;
      dr_i += m[j] * (v0 * g0 + v1 * g1 + v2 * g2);
      const double volj = vol[j];
      const double G[9] = {v0 * g0, v0 * g1, v0 * g2, v1 * g0, v1 * g1, v1 * g2, v2 * g0, v2 * g1, v2 * g2};
      for (int c = 0; c < 9; ++c) Li[c] -= volj * G[c];
      if (corr) {
        const double D[6] = {-dx0 * g0, -dx1 * g1, -dx2 * g2, -dx0 * g1, -dx1 * g2, -dx2 * g0};
        for (int c = 0; c < 6; ++c) Mi[c] += volj * D[c];
      }
    }
    drho[i] += dr_i;
    for (int c = 0; c < 9; ++c) Lg[9 * i + c] += Li[c];
    if (corr) for (int c = 0; c < 6; ++c) Mc[6 * i + c] += Mi[c];
  }
}

void SPHBody::constitutive_update(double dt) {
  const std::size_t n = p_.n;
  const int nint = p_.n_internal;
  // Energy terms of the step (see sph_body.hpp):
  //   stress work  V sigma_mid : d,  sigma_mid = (sigma_rot + sigma_new) / 2, with
  //     sigma_rot the old stress after the Jaumann rotation (the rotation does
  //     no work) and V = 2 m / (rho_old + rho_new): trapezoidal, second order;
  //   plastic dissipation  V sigma_new : de_p,  de_p = d - C^-1 (sigma_new - sigma_rot)
  //     = C^-1 (sigma_trial - sigma_new), C the model's isotropic elastic
  //     moduli (K, G) (at the particle's state where they vary: the moduli
  //     of its elastic predictor).  Zero on elastic steps (not evaluated), and >= 0 for the
  //     Drucker-Prager return: sigma_new : de_p = dl (sqrt(J2) + alpha_psi I1)
  //     on the cone, >= 0 for alpha_psi <= alpha, c >= 0; p_apex tr(de_p) >= 0
  //     at the apex.  Round-off-sized negatives are clipped to 0.
  double wint = 0.0, wp = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : wint, wp) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    if (p_.motion[i] == Frozen) {   // state held; its partial pair sums are not rates
      p_.drho[i] = 0.0;
      for (int c = 0; c < 9; ++c) p_.L[9 * i + c] = 0.0;
      continue;
    }
    const double* L = &p_.L[9 * i];
    const double rho_old = p_.rho[i];
    p_.rho[i] += dt * p_.drho[i];
    double* s = &p_.sigma[6 * i];
    jaumann_rotate(s, L, dt);
    const double sr[6] = {s[0], s[1], s[2], s[3], s[4], s[5]};
    double d[6];
    sym_part(L, d);
    // the model's context: the step, the new density, the material's
    // temperature and the equivalent strain rate of this D (before the scaling)
    UpdateContext ctx;
    ctx.dt = dt;
    ctx.density = p_.rho[i];
    const int mt = p_.material[i];
    ctx.temperature = temperature_[mt];
    ctx.strain_rate = equivalent_strain_rate(d);
    for (double& c : d) c *= dt;
    const auto& mdl = models_[mt];
    double* q = nint > 0 ? &p_.internal[i * nint] : nullptr;
    double iG2 = inv_2G_[mt], i3K = inv_3K_[mt];
    if (varying_[mt]) {
      // C^-1 of the energy terms: the moduli the update uses (at the state
      // before it changes q: the elastic predictor's)
      double K, G;
      mdl->elastic_moduli(q, ctx, K, G);
      iG2 = 0.5 / G;
      i3K = 1.0 / (3.0 * K);
    }
    const bool plastic = mdl->update(s, d, q, p_.eps_p[i], ctx);
    const double vol = 2.0 * p_.mass[i] / (rho_old + p_.rho[i]);
    double sd = 0.0;   // (sigma_rot + sigma_new) : d  (tensor shear: counted twice)
    for (int c = 0; c < 3; ++c) sd += (sr[c] + s[c]) * d[c] + 2.0 * (sr[c + 3] + s[c + 3]) * d[c + 3];
    wint += 0.5 * vol * sd;
    if (plastic) {
      const double ds[6] = {s[0] - sr[0], s[1] - sr[1], s[2] - sr[2],
                            s[3] - sr[3], s[4] - sr[4], s[5] - sr[5]};
      // C^-1 ds = dev(ds) / (2G) + tr(ds) / (9K) I
      const double dm = (ds[XX] + ds[YY] + ds[ZZ]) * (1.0 / 3.0);
      const double vpart = dm * i3K;
      double de_el[6], w = 0.0;
      for (int c = 0; c < 6; ++c) {
        de_el[c] = c < 3 ? (ds[c] - dm) * iG2 + vpart : ds[c] * iG2;
        w += (c < 3 ? 1.0 : 2.0) * s[c] * (d[c] - de_el[c]);
      }
      if (w < 0.0) {   // clip the round-off of d - C^-1 ds (never more)
        double ref = 0.0;
        for (int c = 0; c < 6; ++c)
          ref += (c < 3 ? 1.0 : 2.0) * std::abs(s[c]) *
                 (std::abs(d[c]) + std::abs(de_el[c]) + std::abs(s[c]) * iG2);
        if (w > -1e-12 * ref) w = 0.0;
      }
      p_.w_p[i] += vol * w;
      wp += vol * w;
    }
  }
  w_int_ += wint;
  w_plastic_ += wp;
}

void SPHBody::smoothing_length_update(double dt) {
  // LS-DYNA variable h: dh/dt = h div(v) / dim, clamped to [HMIN h0, HMAX h0].
  // Done after the force pass so that both pair passes of a step use one h.
  if (!prm_.variable_h) return;
  const int dim = prm_.dim;
#pragma omp parallel for schedule(static) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
    if (p_.motion[i] == Frozen) continue;
    const double* L = &p_.L[9 * i];
    const double divv = L[0] + L[4] + (dim == 3 ? L[8] : 0.0);
    const double hn = p_.h[i] * (1.0 + dt * divv / dim);
    p_.h[i] = std::clamp(hn, prm_.h_min * p_.h0[i], prm_.h_max * p_.h0[i]);
  }
}

template <int DIM, int KT, bool ART, bool CORR>
void SPHBody::force_pass() {
  // Momentum.  Standard (Monaghan):  a_i = sum m_j (s_i/rho_i^2 + s_j/rho_j^2) grad_i W
  // Corrected (CORR): the energy-consistent partner of L_i = L~_i B_i, B = M^-1:
  //   m_i a_i = sum V_i V_j (s_i B_i + s_j B_j) grad_i W
  //   =>  a_i = sum m_j (S_i/rho_j + S_j/rho_i) grad_i W,  S = s B / rho,
  // so that sum v.f = -sum V s:L exactly (no energy created by the correction)
  // and pair forces stay equal and opposite.  Viscosity and artificial stress
  // keep their standard form in both.
  const std::size_t n = p_.n;
  constexpr bool art = ART;
  const bool par = n >= kParallelMin;
  constexpr int NS = CORR ? 9 : 6;
  s_over_rho2_.resize(NS * n);
  art_.resize(art ? 6 * n : 0);
#pragma omp parallel for schedule(static) if (par)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    const double r = p_.rho[i], ir2 = 1.0 / (r * r);
    const double* sg = &p_.sigma[6 * i];
    if constexpr (CORR) {
      const double* B = &Mcorr_[6 * i];
      const double Sm[9] = {sg[XX], sg[XY], sg[ZX], sg[XY], sg[YY], sg[YZ], sg[ZX], sg[YZ], sg[ZZ]};
      const double Bm[9] = {B[XX], B[XY], B[ZX], B[XY], B[YY], B[YZ], B[ZX], B[YZ], B[ZZ]};
      double* o = &s_over_rho2_[9 * i];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          o[3 * a + b] = (Sm[3 * a] * Bm[b] + Sm[3 * a + 1] * Bm[3 + b] + Sm[3 * a + 2] * Bm[6 + b]) / r;
    } else {
      for (int c = 0; c < 6; ++c) s_over_rho2_[6 * i + c] = sg[c] * ir2;
    }
    const int mt = p_.material[i];
    // artificial viscosity: the particle's own sound speed where the moduli vary
    const double M = varying_[mt] ? wave_modulus(i) : Kmat_[mt] + 4.0 / 3.0 * Gmat_[mt];
    sound_[i] = std::sqrt(M / r);
    if (art) {
      const double* s = &p_.sigma[6 * i];
      Eigen::Matrix3d S;
      S << s[XX], s[XY], s[ZX], s[XY], s[YY], s[YZ], s[ZX], s[YZ], s[ZZ];
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(S);
      Eigen::Vector3d ev = es.eigenvalues();
      for (int c = 0; c < 3; ++c) ev[c] = ev[c] > 0.0 ? -prm_.as_epsilon * ev[c] * ir2 : 0.0;
      const Eigen::Matrix3d R = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
      double* a = &art_[6 * i];
      a[XX] = R(0, 0); a[YY] = R(1, 1); a[ZZ] = R(2, 2);
      a[XY] = R(0, 1); a[YZ] = R(1, 2); a[ZX] = R(0, 2);
    }
  }
  double* acc = p_.a.data();
  {
    const double gx = prm_.gravity[0], gy = prm_.gravity[1], gz = DIM == 3 ? prm_.gravity[2] : 0.0;
#pragma omp parallel for schedule(static) if (par)
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
      acc[3 * i] = gx; acc[3 * i + 1] = gy; acc[3 * i + 2] = gz;
    }
    if (const double* fe = external_force()) {    // set_external_force: a += f / m
      const double* mass = p_.mass.data();
#pragma omp parallel for schedule(static) if (par)
      for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
        const double im = 1.0 / mass[i];
        acc[3 * i] += fe[3 * i] * im;
        acc[3 * i + 1] += fe[3 * i + 1] * im;
        if (DIM == 3) acc[3 * i + 2] += fe[3 * i + 2] * im;
      }
    }
  }
  const double* x = p_.x.data();
  const double* v = p_.v.data();
  const double* m = p_.mass.data();
  const double* rho = p_.rho.data();
  const double* h = p_.h.data();
  const double* sr = s_over_rho2_.data();
  const double* cs = sound_.data();
  const double* ar = art_.data();
  const double alpha = prm_.av_alpha, beta = prm_.av_beta;
  const double as_n = prm_.as_n, inv_wsp = 1.0 / w_spacing_;
  constexpr KernelType kt = static_cast<KernelType>(KT);
  // T . grad_i W of one pair (stress, viscosity and artificial stress terms):
  // i is a particle, j a particle or a ghost.  q += wq Pi F (v_ij . x_ij), a
  // term >= 0 (Pi >= 0, F = dW/dr / r <= 0, v_ij . x_ij < 0): with wq = m_j it
  // sums to the power the viscosity removes from the pair (its forces
  // m_i m_j (-Pi grad_i W) on i and the opposite on j, dotted with v_i, v_j) / m_i.
  auto pair_force = [&](const double* si, const double* sj, double rhoi, double rhoj, double hi,
                        double hj, double ci, double cj, const double* Ri, const double* Rj,
                        double dx0, double dx1, double dx2, double v0, double v1, double v2,
                        double F, double f[3], double wq, double& q) {
    const double g0 = F * dx0, g1 = F * dx1, g2 = F * dx2;
    // T: symmetric (Txy = Tyx ...) in the standard form; general 3x3 when corrected
    double Txx, Tyy, Txy, Tyx, Tzz = 0, Tyz = 0, Tzy = 0, Tzx = 0, Txz = 0;
    if constexpr (CORR) {
      const double wi = 1.0 / rhoj, wj = 1.0 / rhoi;
      Txx = si[0] * wi + sj[0] * wj; Txy = si[1] * wi + sj[1] * wj;
      Tyx = si[3] * wi + sj[3] * wj; Tyy = si[4] * wi + sj[4] * wj;
      if (DIM == 3) {
        Txz = si[2] * wi + sj[2] * wj; Tyz = si[5] * wi + sj[5] * wj;
        Tzx = si[6] * wi + sj[6] * wj; Tzy = si[7] * wi + sj[7] * wj;
        Tzz = si[8] * wi + sj[8] * wj;
      }
    } else {
      Txx = si[XX] + sj[XX]; Tyy = si[YY] + sj[YY]; Txy = si[XY] + sj[XY]; Tyx = Txy;
      if (DIM == 3) {
        Tzz = si[ZZ] + sj[ZZ]; Tyz = si[YZ] + sj[YZ]; Tzy = Tyz;
        Tzx = si[ZX] + sj[ZX]; Txz = Tzx;
      }
    }
    const double vr = v0 * dx0 + v1 * dx1 + v2 * dx2;
    if (vr < 0.0) {
      const double hij = 0.5 * (hi + hj);
      const double r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2;
      const double mu = hij * vr / (r2 + 0.01 * hij * hij);
      const double Pi = (-alpha * 0.5 * (ci + cj) * mu + beta * mu * mu) / (0.5 * (rhoi + rhoj));
      Txx -= Pi; Tyy -= Pi; Tzz -= Pi;
      q += wq * (Pi * F * vr);
    }
    if constexpr (ART) {
      const double r = std::sqrt(dx0 * dx0 + dx1 * dx1 + dx2 * dx2);
      double w, dw;
      kernel_shape(kt, 2.0 * r / (hi + hj), w, dw);
      const double fa = ipow(w * inv_wsp, as_n);
      Txx += fa * (Ri[XX] + Rj[XX]); Tyy += fa * (Ri[YY] + Rj[YY]);
      const double fxy = fa * (Ri[XY] + Rj[XY]);
      Txy += fxy; Tyx += fxy;
      if (DIM == 3) {
        Tzz += fa * (Ri[ZZ] + Rj[ZZ]);
        const double fyz = fa * (Ri[YZ] + Rj[YZ]), fzx = fa * (Ri[ZX] + Rj[ZX]);
        Tyz += fyz; Tzy += fyz; Tzx += fzx; Txz += fzx;
      }
    }
    f[0] = Txx * g0 + Txy * g1 + Txz * g2;
    f[1] = Tyx * g0 + Tyy * g1 + Tyz * g2;
    f[2] = DIM == 3 ? Tzx * g0 + Tzy * g1 + Tzz * g2 : 0.0;
  };
  // viscous dissipation rate: one partial sum per pair block, added up in
  // block order (deterministic, whatever the thread schedule); the frozen
  // boundary power likewise (see frozen_boundary_work)
  blk_visc_.assign(pairs_.blocks.size(), 0.0);
  blk_bound_.assign(pairs_.blocks.size(), 0.0);
  const int8_t* mo = p_.motion.data();
  const bool bnd = any_frozen_;
  // (S w) g of the stress term S (Voigt / rho^2, or 3x3 row-major when corrected)
  auto stress_g = [](const double* S, double w, double g0, double g1, double g2, double out[3]) {
    if constexpr (CORR) {
      for (int a = 0; a < 3; ++a) out[a] = w * (S[3 * a] * g0 + S[3 * a + 1] * g1 + S[3 * a + 2] * g2);
    } else {
      out[0] = S[XX] * g0 + S[XY] * g1 + S[ZX] * g2;
      out[1] = S[XY] * g0 + S[YY] * g1 + S[YZ] * g2;
      out[2] = S[ZX] * g0 + S[YZ] * g1 + S[ZZ] * g2;
    }
  };
  for_each_block_coloured([&](PairList::Block& blk) {
    double qb = 0.0;
    for (std::size_t k = 0; k < blk.i.size(); ++k) {
      const int32_t i = blk.i[k];
      const double xi0 = x[3 * i], xi1 = x[3 * i + 1], xi2 = x[3 * i + 2];
      const double vi0 = v[3 * i], vi1 = v[3 * i + 1], vi2 = v[3 * i + 2];
      const double* si = sr + NS * i;
      const double* Ri = art ? ar + 6 * i : nullptr;
      const double hi = h[i], mi = m[i], rhoi = rho[i], ci = cs[i];
      double ai0 = 0, ai1 = 0, ai2 = 0, qi = 0;
      for (int32_t e = blk.start[k]; e < blk.start[k + 1]; ++e) {
        const double F = blk.fgrad[e];
        if (F == 0.0) continue;                      // outside the support (skin pair)
        const int32_t j = blk.j[e];
        const double dx2 = DIM == 3 ? xi2 - x[3 * j + 2] : 0.0;
        const double v2 = DIM == 3 ? vi2 - v[3 * j + 2] : 0.0;
        const double mj = m[j];
        double f[3];
        pair_force(si, sr + NS * j, rhoi, rho[j], hi, h[j], ci, cs[j], Ri,
                   art ? ar + 6 * j : nullptr, xi0 - x[3 * j], xi1 - x[3 * j + 1], dx2,
                   vi0 - v[3 * j], vi1 - v[3 * j + 1], v2, F, f, mj, qi);
        ai0 += mj * f[0]; ai1 += mj * f[1]; ai2 += mj * f[2];
        double* aj = acc + 3 * static_cast<std::size_t>(j);
        aj[0] -= mi * f[0]; aj[1] -= mi * f[1]; aj[2] -= mi * f[2];
      }
      acc[3 * i] += ai0; acc[3 * i + 1] += ai1; acc[3 * i + 2] += ai2;
      qb += mi * qi;
    }
    blk_visc_[static_cast<std::size_t>(&blk - pairs_.blocks.data())] = qb;
  });
  if (bnd) {
    // the frozen side's stress term acting on the active side of each
    // (active, frozen) pair: a separate pass, so that the pair loop above
    // stays as it is without an active domain
    const bool par2 = par;
    const int nb = static_cast<int>(pairs_.blocks.size());
#pragma omp parallel for schedule(dynamic, 1) if (par2)
    for (int b = 0; b < nb; ++b) {
      const PairList::Block& blk = pairs_.blocks[b];
      double pb = 0.0;
      for (std::size_t k = 0; k < blk.i.size(); ++k) {
        const int32_t i = blk.i[k];
        const bool fi = mo[i] == Frozen;
        for (int32_t e = blk.start[k]; e < blk.start[k + 1]; ++e) {
          const int32_t j = blk.j[e];
          const double F = blk.fgrad[e];
          if (F == 0.0 || fi == (mo[j] == Frozen)) continue;
          const double g0 = F * (x[3 * i] - x[3 * j]), g1 = F * (x[3 * i + 1] - x[3 * j + 1]);
          const double g2 = DIM == 3 ? F * (x[3 * i + 2] - x[3 * j + 2]) : 0.0;
          double Sg[3];
          if (fi) {
            stress_g(sr + NS * i, 1.0 / rho[j], g0, g1, g2, Sg);
            pb -= m[i] * m[j] * (Sg[0] * v[3 * j] + Sg[1] * v[3 * j + 1] + Sg[2] * v[3 * j + 2]);
          } else {
            stress_g(sr + NS * j, 1.0 / rho[i], g0, g1, g2, Sg);
            pb += m[i] * m[j] * (Sg[0] * v[3 * i] + Sg[1] * v[3 * i + 1] + Sg[2] * v[3 * i + 2]);
          }
        }
      }
      blk_bound_[b] = pb;
    }
  }
  p_visc_ = 0.0;
  for (double qb : blk_visc_) p_visc_ += qb;
  p_bound_ = 0.0;
  for (double pb : blk_bound_) p_bound_ += pb;
  g_force_ = {prm_.gravity[0], prm_.gravity[1], DIM == 3 ? prm_.gravity[2] : 0.0};
  if (planes_.empty()) return;
  // ghosts: stress terms mirrored from their parents; one-sided pairs.  The
  // force on the particles is the plane's reaction; it is split over the
  // planes of each ghost's chain by their normals (the remainder, zero for a
  // symmetric state, goes to the chain's last plane).
  refresh_ghost_stress<NS>();
  const std::size_t np = planes_.size();
  std::vector<double> wall(3 * np, 0.0);
  const double* gx = ghost_x_.data();
  const double* gv = ghost_v_.data();
  const double* gs = ghost_sr_.data();
  const double* ga = ghost_art_.data();
  // viscous dissipation of the (particle, ghost) pairs: each pair has its
  // mirror twin (the ghost's parent with the particle's ghost) in the list, and
  // the pair's power m_i m_j q is shared between the two real particles, so
  // each entry counts half of it (>= 0 like a real pair's)
  double qg = 0.0, pbg = 0.0;
#pragma omp parallel if (par) reduction(+ : qg, pbg)
  {
    std::vector<double> wl(3 * np, 0.0);
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
      if (gp_start_[i] == gp_start_[i + 1]) continue;
      const double* si = sr + NS * i;
      const double* Ri = art ? ar + 6 * i : nullptr;
      double ai[3] = {0, 0, 0};
      for (int32_t e = gp_start_[i]; e < gp_start_[i + 1]; ++e) {
        const double F = gp_F_[e];
        if (F == 0.0) continue;
        const int32_t g = gp_j_[e];
        const int32_t j = ghost_parent_[g];
        const double dx2 = DIM == 3 ? x[3 * i + 2] - gx[3 * g + 2] : 0.0;
        const double v2 = DIM == 3 ? v[3 * i + 2] - gv[3 * g + 2] : 0.0;
        double f[3];
        pair_force(si, gs + NS * g, rho[i], rho[j], h[i], h[j], cs[i], cs[j], Ri,
                   art ? ga + 6 * g : nullptr, x[3 * i] - gx[3 * g], x[3 * i + 1] - gx[3 * g + 1],
                   dx2, v[3 * i] - gv[3 * g], v[3 * i + 1] - gv[3 * g + 1], v2, F, f,
                   0.5 * m[i] * m[j], qg);
        if (bnd && mo[j] == Frozen) {   // a frozen parent's mirrored stress on i
          double Sg[3];
          stress_g(gs + NS * g, 1.0 / rho[i], F * (x[3 * i] - gx[3 * g]),
                   F * (x[3 * i + 1] - gx[3 * g + 1]), F * dx2, Sg);
          pbg += m[i] * m[j] * (Sg[0] * v[3 * i] + Sg[1] * v[3 * i + 1] + Sg[2] * v[3 * i + 2]);
        }
        double fi[3] = {m[i] * m[j] * f[0], m[i] * m[j] * f[1], m[i] * m[j] * f[2]};  // N
        for (int c = 0; c < 3; ++c) ai[c] += m[j] * f[c];
        const uint32_t mask = ghost_mask_[g];
        for (std::size_t k = 0; k < np; ++k) {
          if (!(mask & (1u << k)) || k == ghost_last_[g]) continue;
          const double* nn = planes_[k].normal.data();
          const double fn = fi[0] * nn[0] + fi[1] * nn[1] + fi[2] * nn[2];
          for (int c = 0; c < 3; ++c) { wl[3 * k + c] -= fn * nn[c]; fi[c] -= fn * nn[c]; }
        }
        for (int c = 0; c < 3; ++c) wl[3 * ghost_last_[g] + c] -= fi[c];
      }
      for (int c = 0; c < 3; ++c) acc[3 * i + c] += ai[c];
    }
#pragma omp critical
    for (std::size_t k = 0; k < 3 * np; ++k) wall[k] += wl[k];
  }
  for (std::size_t k = 0; k < np; ++k)
    for (int c = 0; c < 3; ++c) planes_[k].force[c] = wall[3 * k + c];
  p_visc_ += qg;
  p_bound_ += pbg;
}

void SPHBody::compute_forces(double t, double dt_prev) {
  last_time_ = t;
  dt_prev_ = dt_prev;
  if (step_ % 10 == 0) check_finite(t);
  auto t0 = clock_t_::now();
  if (lists_need_rebuild()) {
    if (prm_.resort_interval > 0 && step_ - last_sort_step_ >= prm_.resort_interval) {
      // re-sort storage by cell for locality (numpy views keep their buffers)
      double hmax = 0.0;
      for (std::size_t i = 0; i < p_.n; ++i) hmax = std::max(hmax, p_.h[i]);
      build_grid(prm_.dim, p_.n, p_.x.data(), 2.0 * hmax * (1.0 + prm_.neighbour_skin), grid_);
      std::vector<int64_t> perm(grid_.sorted.begin(), grid_.sorted.end());
      p_.permute(perm);
      last_sort_step_ = step_;
    }
    update_neighbours();
  }
  timers_.neighbours += seconds_since(t0);
  t0 = clock_t_::now();
  run_rate_pass();
  timers_.rates += seconds_since(t0);
  t0 = clock_t_::now();
  if (dt_prev > 0.0) constitutive_update(dt_prev);
  timers_.constitutive += seconds_since(t0);
  t0 = clock_t_::now();
  run_force_pass();
  // viscous work over [t^(n-1), t^n], trapezoidal in the dissipation rate
  // (p_visc_step_: this path's last rate; evaluate_forces() leaves it alone)
  if (dt_prev > 0.0) w_visc_ += 0.5 * dt_prev * (p_visc_step_ + p_visc_);
  p_visc_step_ = p_visc_;
  if (dt_prev > 0.0) w_bound_ += 0.5 * dt_prev * (p_bound_step_ + p_bound_);
  p_bound_step_ = p_bound_;
  if (dt_prev > 0.0) smoothing_length_update(dt_prev);
  timers_.forces += seconds_since(t0);
}

void SPHBody::run_rate_pass() {
  if (!ghost_parent_.empty()) refresh_ghost_kinematics();
  // compile-time dimension and kernel: the pair loop inlines one polynomial
  const bool cubic = prm_.kernel == KernelType::CubicSpline;
  if (prm_.dim == 3) cubic ? rate_pass<3, 0>() : rate_pass<3, 1>();
  else cubic ? rate_pass<2, 0>() : rate_pass<2, 1>();
  if (prm_.gradient_correction) apply_gradient_correction();
}

void SPHBody::apply_gradient_correction() {
  const int dim = prm_.dim;
  const double dmin = prm_.correction_min_det;
#pragma omp parallel for schedule(static) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(p_.n); ++i) {
    const double* M = &Mcorr_[6 * i];
    double* L = &p_.L[9 * i];
    // symmetric M in Voigt order (xx, yy, zz, xy, yz, zx); in 2D M_zz := 1
    const double a = M[XX], b = M[YY], c = dim == 3 ? M[ZZ] : 1.0;
    const double d = M[XY], e = dim == 3 ? M[YZ] : 0.0, f = dim == 3 ? M[ZX] : 0.0;
    const double c00 = b * c - e * e, c01 = f * e - d * c, c02 = d * e - b * f;
    const double det = a * c00 + d * c01 + f * c02;
    double* Bout = &Mcorr_[6 * i];           // becomes B = M^-1 (or I), used by the force pass
    if (!(det > dmin)) {                     // too few / degenerate neighbours: no correction
      Bout[XX] = Bout[YY] = Bout[ZZ] = 1.0;
      Bout[XY] = Bout[YZ] = Bout[ZX] = 0.0;
      continue;
    }
    const double id = 1.0 / det;
    const double inv[9] = {c00 * id, c01 * id, c02 * id,
                           c01 * id, (a * c - f * f) * id, (d * f - a * e) * id,
                           c02 * id, (d * f - a * e) * id, (a * b - d * d) * id};
    Bout[XX] = inv[0]; Bout[YY] = inv[4]; Bout[ZZ] = dim == 3 ? inv[8] : 1.0;
    Bout[XY] = inv[1]; Bout[YZ] = dim == 3 ? inv[5] : 0.0; Bout[ZX] = dim == 3 ? inv[2] : 0.0;
    double out[9];
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k)
        out[3 * r + k] = L[3 * r] * inv[k] + L[3 * r + 1] * inv[3 + k] + L[3 * r + 2] * inv[6 + k];
    for (int k = 0; k < 9; ++k) L[k] = out[k];
  }
}

template <int DIM, int KT>
void SPHBody::force_pass_dispatch() {
  const bool art = prm_.artificial_stress, corr = prm_.gradient_correction;
  if (corr) art ? force_pass<DIM, KT, true, true>() : force_pass<DIM, KT, false, true>();
  else art ? force_pass<DIM, KT, true, false>() : force_pass<DIM, KT, false, false>();
}

void SPHBody::run_force_pass() {
  const bool cubic = prm_.kernel == KernelType::CubicSpline;
  if (prm_.dim == 3) cubic ? force_pass_dispatch<3, 0>() : force_pass_dispatch<3, 1>();
  else cubic ? force_pass_dispatch<2, 0>() : force_pass_dispatch<2, 1>();
}

std::size_t SPHBody::n_interacting_pairs() const {
  std::size_t c = 0;
  for (const auto& b : pairs_.blocks)
    for (float f : b.fgrad) c += f != 0.0f;
  return c;
}

void SPHBody::evaluate_rates() {
  if (lists_need_rebuild()) update_neighbours();
  run_rate_pass();
}

void SPHBody::evaluate_forces() { run_force_pass(); }

void SPHBody::integrate(double dt_kick, double dt) {
  auto t0 = clock_t_::now();
  const std::size_t n = p_.n;
  const int dim = prm_.dim;
  const double damp = prm_.velocity_damping;
  // Velocity at the force instant t^n, v^n = v^(n-1/2) + (dt_prev / 2) a^n, for
  // the kinetic energy and gravity power at t^n (the instant of the stress and
  // viscous terms).  Over [t^(n-1), t^n] the leapfrog has v^n - v^(n-1) =
  // dt_prev (a^(n-1) + a^n) / 2, so the trapezoidal gravity work
  // dt_prev (g.P^(n-1) + g.P^n) / 2 (P: momentum of the free particles) is
  // exactly the gravity share of the kinetic-energy change for constant g.
  const double half_prev = 0.5 * dt_prev_;
  const double g0 = g_force_[0], g1 = g_force_[1], g2 = g_force_[2];
  const double* fe = external_force();
  double gp = 0.0, ekn = 0.0, ep = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : gp, ekn, ep) if (p_.n >= kParallelMin)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    double* v = &p_.v[3 * i];
    double* x = &p_.x[3 * i];
    const double* a = &p_.a[3 * i];
    if (p_.motion[i] == Free) {
      const double vn[3] = {v[0] + half_prev * a[0], v[1] + half_prev * a[1],
                            dim == 3 ? v[2] + half_prev * a[2] : v[2]};
      gp += p_.mass[i] * (g0 * vn[0] + g1 * vn[1] + g2 * vn[2]);
      if (fe) ep += fe[3 * i] * vn[0] + fe[3 * i + 1] * vn[1] + fe[3 * i + 2] * vn[2];
      ekn += p_.mass[i] * (vn[0] * vn[0] + vn[1] * vn[1] + vn[2] * vn[2]);
      for (int d = 0; d < dim; ++d) v[d] += dt_kick * a[d];
      if (damp > 0.0)  // implicit in v: unconditionally stable for any c dt
        for (int d = 0; d < dim; ++d) v[d] /= (1.0 + damp * dt_kick);
    } else {
      ekn += p_.mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
    for (int d = 0; d < dim; ++d) x[d] += dt * v[d];
  }
  w_grav_ += half_prev * (g_power_ + gp);
  g_power_ = gp;
  // external forces: trapezoidal, as gravity (a force changed between steps
  // makes it first order over that one step)
  w_ext_ += half_prev * (ext_power_ + ep);
  ext_power_ = ep;
  e_kin_n_ = 0.5 * ekn;
  if (!planes_.empty()) reflect_through_planes();
  ++step_;
  ++timers_.steps;
  timers_.integrate += seconds_since(t0);
}

}  // namespace snowtire::sph
