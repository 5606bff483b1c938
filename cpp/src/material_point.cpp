#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "snowtire/core/sym3.hpp"
#include "snowtire/material_point/driver.hpp"

namespace snowtire::material_point {

namespace {

// at most 6 unknowns: fixed-capacity matrices, no heap allocation per increment
using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;

// Isotropic elastic stiffness d sigma_a / d de_b in the driver's Voigt
// convention (tensor shear: sigma_xy = 2 G de_xy).
double elastic_stiffness(int a, int b, double K, double G) {
  if (a < 3 && b < 3) return a == b ? K + 4.0 * G / 3.0 : K - 2.0 * G / 3.0;
  return a == b ? 2.0 * G : 0.0;
}

// One evaluated candidate strain increment.
struct Trial {
  double de[6];
  double sig[6];
  double ep;
  bool plastic;
  std::vector<double> q;
  Vec r;          // residual on the stress-controlled components (Pa)
  double r2;      // |r|^2
  double rmax;    // max |r_a|
};

}  // namespace

PathResult run_path(const sph::ConstitutiveModel& model, const double sigma0[6], const double* q0,
                    int n, const double* dL, const int* mode, const double* target,
                    double density, double dt, int max_iterations, double tolerance,
                    double strain_rate, double temperature) {
  if (n < 0) throw std::invalid_argument("number of increments must be >= 0");
  if (max_iterations < 1) throw std::invalid_argument("max_iterations must be >= 1");
  if (!(tolerance > 0.0)) throw std::invalid_argument("tolerance must be > 0");
  const int nq = model.n_internal();
  const int nqs = std::max(1, nq);
  PathResult r;
  r.stress.resize(6 * (n + 1));
  r.strain.assign(6 * (n + 1), 0.0);
  r.eps_p.assign(n + 1, 0.0);
  r.internal.assign(nqs * (n + 1), 0.0);
  r.iterations.assign(n, 0);
  r.plastic.assign(n, 0);

  double sig[6];
  std::copy(sigma0, sigma0 + 6, sig);
  std::vector<double> q(nqs, 0.0);
  if (nq > 0) {
    if (q0) std::copy(q0, q0 + nq, q.begin()); else model.init_internal(q.data());
  }
  double ep = 0.0;
  std::copy(sig, sig + 6, r.stress.begin());
  std::copy(q.begin(), q.begin() + nq, r.internal.begin());

  double K = model.bulk_modulus(), G = model.shear_modulus();
  double de_prev[6] = {0, 0, 0, 0, 0, 0};
  sph::UpdateContext ctx;
  ctx.dt = dt;
  ctx.density = density;
  ctx.strain_rate = strain_rate;
  ctx.temperature = temperature;
  double volume_strain = 0.0;   // tr(strain) at the start of the increment
  // work space: the current iterate, candidates, and a finite-difference probe
  Trial cur, cand[2], probe, gold[3], start;
  for (Trial* t : {&cur, &cand[0], &cand[1], &probe, &gold[0], &gold[1], &gold[2], &start})
    t->q.assign(nqs, 0.0);
  // The last Jacobian (finite-difference, then Broyden-updated) and the
  // stress components it belongs to: along a smooth path the tangent changes
  // little from one increment to the next, so a quasi-Newton step on it
  // usually converges without new probes.  It is only a first try: a step
  // that does not cut the residual tenfold falls back to a fresh
  // finite-difference Jacobian.
  Mat J_last;
  int U_last[6], nu_last = -1;

  for (int k = 0; k < n; ++k) {
    const double* L = dL + 9 * k;
    const double* tgt = target + 6 * k;
    if (density > 0.0) ctx.density = density * std::exp(-volume_strain);
    model.elastic_moduli(nq > 0 ? q.data() : nullptr, ctx, K, G);
    const double stiff = std::max(K + 4.0 * G / 3.0, 2.0 * G);
    sym_part(L, cur.de);
    int U[6], nu = 0;
    for (int c = 0; c < 6; ++c)
      if (mode[6 * k + c] == 1) { U[nu++] = c; cur.de[c] = de_prev[c]; }
    // rotated start-of-increment stress (spin is prescribed)
    double sig_rot[6];
    std::copy(sig, sig + 6, sig_rot);
    jaumann_rotate(sig_rot, L, 1.0);

    // One model update from the rotated start state and the accepted internal
    // variables (so trial evaluations never leak state), and its residual.
    auto evaluate = [&](Trial& t) {
      std::copy(sig_rot, sig_rot + 6, t.sig);
      std::copy(q.begin(), q.end(), t.q.begin());
      t.ep = ep;
      if (density > 0.0)
        ctx.density = density * std::exp(-(volume_strain + t.de[0] + t.de[1] + t.de[2]));
      t.plastic = model.update(t.sig, t.de, nq > 0 ? t.q.data() : nullptr, t.ep, ctx);
      t.r.resize(nu);
      t.rmax = 0.0;
      for (int a = 0; a < nu; ++a) {
        t.r[a] = t.sig[U[a]] - tgt[U[a]];
        t.rmax = std::max(t.rmax, std::abs(t.r[a]));
      }
      t.r2 = t.r.squaredNorm();
    };
    auto step = [&](Trial& t, const Vec& d, double s) {
      std::copy(cur.de, cur.de + 6, t.de);
      for (int a = 0; a < nu; ++a) t.de[U[a]] += s * d[a];
      evaluate(t);
    };
    double scale = 1.0;
    for (int c = 0; c < 6; ++c) scale = std::max(scale, std::abs(sig[c]));
    for (int c = 0; c < nu; ++c) scale = std::max(scale, std::abs(tgt[U[c]]));
    {
      // and the elastic stress of the prescribed strains: the return mapping
      // cannot resolve the stress better than the round-off of its trial
      // state (this matters near a cohesionless apex, where a trial stress of
      // kPa returns to a few Pa)
      double dp[6];
      std::copy(cur.de, cur.de + 6, dp);
      for (int a = 0; a < nu; ++a) dp[U[a]] = 0.0;
      for (int a = 0; a < 6; ++a) {
        double sa = 0.0;
        for (int b = 0; b < 6; ++b) sa += elastic_stiffness(a, b, K, G) * dp[b];
        scale = std::max(scale, std::abs(sa));
      }
    }
    const double tol = tolerance * scale;
    auto decreases = [&](const Trial& t, double s) { return t.r2 < (1.0 - 1e-4 * s) * cur.r2; };
    auto flat = [&](const Trial& t) {
      return (t.r - cur.r).cwiseAbs().maxCoeff() <= 1e-13 * cur.rmax;
    };

    evaluate(cur);
    int it = 0;
    bool have_J = nu > 0 && nu == nu_last && std::equal(U, U + nu, U_last);
    // quasi-Newton step on the last Jacobian; true where it was taken
    auto quasi_newton = [&]() {
      if (!have_J) return false;
      Eigen::FullPivLU<Mat> lu(J_last);
      lu.setThreshold(1e-10);
      if (lu.rank() != nu) return false;
      const Vec d = lu.solve(-cur.r);
      if (!d.allFinite() || !(d.squaredNorm() > 0.0)) return false;
      step(cand[0], d, 1.0);
      if (!(cand[0].rmax <= tol || cand[0].r2 < 1e-2 * cur.r2)) return false;
      const Vec dr = cand[0].r - cur.r;
      J_last += ((dr - J_last * d) * d.transpose()) / d.squaredNorm();
      std::swap(cur, cand[0]);
      return true;
    };
    // The safeguarded search (elastic second guess, finite-difference Newton,
    // line searches) for at most `budget` iterations in all; true once converged.
    auto search = [&](int budget) -> bool {
      // Elastic stiffness of the unknowns: the fallback Jacobian.  The
      // finite-difference Jacobian is singular where the response is flat,
      // e.g. at the apex of a cohesionless Drucker-Prager cone (c = 0): there
      // a tensile perturbation returns to the apex (zero stress), so its
      // column is zero.  The elastic stiffness is positive definite and
      // bounds the elastic-plastic tangent from above, so its step is a
      // safe (initial-stiffness) direction, and exact where the response is
      // elastic.
      Mat Ce(nu, nu);
      for (int a = 0; a < nu; ++a)
        for (int b = 0; b < nu; ++b) Ce(a, b) = elastic_stiffness(U[a], U[b], K, G);
      const Eigen::LDLT<Mat> Ce_ldlt(Ce);
      {
        // Second starting guess: the elastic solution of the increment (the
        // trial stress sigma_rot + C de hits the targets).  Exact for an
        // elastic increment, e.g. the first consolidation step from the apex.
        Vec rhs(nu);
        for (int a = 0; a < nu; ++a) {
          double sa = sig_rot[U[a]] - tgt[U[a]];
          for (int b = 0; b < 6; ++b)
            if (mode[6 * k + b] != 1) sa += elastic_stiffness(U[a], b, K, G) * cur.de[b];
          rhs[a] = -sa;
        }
        const Vec dg = Ce_ldlt.solve(rhs);
        Trial& t = cand[0];
        std::copy(cur.de, cur.de + 6, t.de);
        for (int a = 0; a < nu; ++a) t.de[U[a]] = dg[a];
        evaluate(t);
        if (t.r2 < cur.r2) std::swap(cur, t);
      }
      Mat J(nu, nu);
      Vec dirs[2];
      for (;; ++it) {
        if (cur.rmax <= tol) return true;
        if (it >= budget) return false;
        // forward finite-difference Jacobian
        for (int b = 0; b < nu; ++b) {
          std::copy(cur.de, cur.de + 6, probe.de);
          const double h = std::max(1e-10, 1e-7 * std::abs(cur.de[U[b]]));
          probe.de[U[b]] += h;
          evaluate(probe);
          for (int a = 0; a < nu; ++a) J(a, b) = (probe.r[a] - cur.r[a]) / h;
        }
        J_last = J;
        nu_last = nu;
        std::copy(U, U + nu, U_last);
        have_J = true;
        // Candidate directions: Newton on the FD Jacobian (least squares,
        // minimum norm, when it is rank deficient) unless it is degenerate
        // relative to the elastic stiffness, then the elastic step.
        int ndir = 0;
        if (J.cwiseAbs().maxCoeff() > 1e-10 * stiff) {
          Eigen::FullPivLU<Mat> lu(J);
          lu.setThreshold(1e-10);
          if (lu.rank() == nu) {
            dirs[0] = lu.solve(-cur.r);
          } else {
            Eigen::CompleteOrthogonalDecomposition<Mat> cod(J);
            cod.setThreshold(1e-10);
            dirs[0] = cod.solve(-cur.r);
          }
          if (dirs[0].allFinite()) ndir = 1;
        }
        dirs[ndir++] = Ce_ldlt.solve(-cur.r);
        const int ie = ndir - 1;  // index of the elastic direction

        // 1. Full steps: the Newton step if it converges, else the better of
        //    the Newton and the elastic step if it decreases |r|.
        Trial* next = nullptr;
        for (int d = 0; d < ndir; ++d) {
          step(cand[d], dirs[d], 1.0);
          if (cand[d].rmax <= tol) { next = &cand[d]; break; }
        }
        if (!next)
          for (int d = 0; d < ndir; ++d)
            if (decreases(cand[d], 1.0) && (!next || cand[d].r2 < next->r2)) next = &cand[d];
        // 2. Line search along each direction in turn.
        for (int d = 0; d < ndir && !next; ++d) {
          Trial& t = cand[d];
          const double dnorm = dirs[d].cwiseAbs().maxCoeff();
          if (!flat(t)) {
            // backtrack
            double s = 1.0;
            for (int ls = 0; ls < 30 && !next; ++ls) {
              s *= 0.5;
              step(t, dirs[d], s);
              if (decreases(t, s) || t.rmax <= tol) next = &t;
            }
            continue;
          }
          // The full step left the residual unchanged: the response is flat
          // there (the apex region of a cohesionless cone, where every trial
          // state returns to the apex).  Expand the step until the residual
          // changes, then minimise |r| between the last flat point and that
          // one (golden section); where no point there decreases |r|, still
          // step out of the flat region, where the Jacobian is informative.
          if (!(dnorm > 0.0)) continue;
          double s = 1.0;
          bool changed = false;
          while (s * dnorm < 10.0) {
            s *= 2.0;
            step(t, dirs[d], s);
            if (!flat(t)) { changed = true; break; }
          }
          if (!changed) continue;
          next = &t;
          if (decreases(t, 1.0)) break;
          const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
          double lo = 0.5 * s, hi = s;
          double m1 = hi - gr * (hi - lo), m2 = lo + gr * (hi - lo);
          Trial& f1 = gold[0];
          Trial& f2 = gold[1];
          Trial& bestg = gold[2];
          step(f1, dirs[d], m1);
          step(f2, dirs[d], m2);
          bestg = f1.r2 <= f2.r2 ? f1 : f2;
          for (int g = 0; g < 60 && bestg.rmax > tol; ++g) {
            if (f1.r2 < f2.r2) {  // minimum in [lo, m2]
              hi = m2;
              m2 = m1;
              std::swap(f1, f2);
              m1 = hi - gr * (hi - lo);
              step(f1, dirs[d], m1);
            } else {  // in [m1, hi]; a tie moves towards the changed end
              lo = m1;
              m1 = m2;
              std::swap(f1, f2);
              m2 = lo + gr * (hi - lo);
              step(f2, dirs[d], m2);
            }
            if (f1.r2 < bestg.r2) bestg = f1;
            if (f2.r2 < bestg.r2) bestg = f2;
          }
          if (decreases(bestg, 1.0) || bestg.rmax <= tol) next = &bestg;
        }
        // 3. No decrease found: take the full elastic (initial-stiffness) step.
        if (!next) {
          next = &cand[ie];
          step(*next, dirs[ie], 1.0);
        }
        std::swap(cur, *next);
      }
    };
    bool quasi_newton_moved = false;
    if (have_J && cur.rmax > tol) {
      start = cur;
      while (cur.rmax > tol && it < max_iterations && quasi_newton()) {
        ++it;
        quasi_newton_moved = true;
      }
    }
    if (nu > 0 && cur.rmax > tol) {
      // A partly converged quasi-Newton iterate usually needs one or two more
      // iterations; but it can sit where the search stalls (near the apex of
      // a cohesionless cone at 1 Pa), so after a few the search restarts from
      // the increment's own start, as without the quasi-Newton steps.
      bool ok = quasi_newton_moved && search(it + 8);
      if (!ok && quasi_newton_moved) {
        std::swap(cur, start);
        it = 0;
      }
      if (!ok && !search(max_iterations)) {
        std::ostringstream os;
        os << "material-point driver did not converge at increment " << k << " (residual "
           << cur.rmax << " Pa after " << it << " iterations)";
        throw std::runtime_error(os.str());
      }
    }
    // accept
    std::copy(cur.sig, cur.sig + 6, sig);
    std::copy(cur.q.begin(), cur.q.end(), q.begin());
    ep = cur.ep;
    std::copy(cur.de, cur.de + 6, de_prev);
    for (int c = 0; c < 6; ++c) r.strain[6 * (k + 1) + c] = r.strain[6 * k + c] + cur.de[c];
    volume_strain += cur.de[0] + cur.de[1] + cur.de[2];
    std::copy(sig, sig + 6, r.stress.begin() + 6 * (k + 1));
    r.eps_p[k + 1] = ep;
    if (nq > 0) std::copy(q.begin(), q.begin() + nq, r.internal.begin() + nq * (k + 1));
    r.iterations[k] = it;
    r.plastic[k] = cur.plastic ? 1 : 0;
  }
  return r;
}

}  // namespace snowtire::material_point
