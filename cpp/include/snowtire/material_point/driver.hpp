// Constitutive material-point driver: runs a ConstitutiveModel (the same
// code the SPH stepper calls) along a prescribed mixed stress/strain path.
//
// For every increment and every symmetric component c (Voigt xx..zx) either
// the strain increment is prescribed (mode 0: sym(dL)_c) or the stress at the
// end of the increment is (mode 1: target_c).  The unknown strain increments
// are found by a globalised Newton iteration:
//   - start from the better of the previous increment's strains and the
//     elastic solution of the increment (exact when the increment is elastic);
//   - each iteration tries the Newton step on a forward finite-difference
//     Jacobian (least squares where it is rank deficient) and the elastic
//     (initial-stiffness) step, and takes the one that decreases |residual|
//     more; failing that, a backtracking line search;
//   - where the residual is flat (a cohesionless Drucker-Prager cone, c = 0:
//     every tensile trial state returns to the apex, so the finite-difference
//     Jacobian is zero there) the step is expanded until the response changes
//     and |residual| is minimised along it (golden section).
// Convergence: max |sigma_c - target_c| <= tolerance * max(1 Pa, |sigma_start|,
// |targets|, |elastic stress of the prescribed strains|).  The spin skew(dL)
// co-rotates the stress (Jaumann), as in the SPH step.  Strain increments are
// logarithmic (rate of deformation times dt).  The context of every update
// carries the density rho0 exp(-tr(strain)) (rho0 = density; 0: none), the
// lab's nominal strain rate and temperature; the elastic guess uses the moduli
// the model reports at the start of each increment.
#pragma once
#include <limits>
#include <vector>

#include "snowtire/sph/constitutive.hpp"

namespace snowtire::material_point {

struct PathResult {
  std::vector<double> stress;      // (n+1) x 6, Pa, tension positive
  std::vector<double> strain;      // (n+1) x 6, logarithmic, extension positive (tensor shear)
  std::vector<double> eps_p;       // (n+1)
  std::vector<double> internal;    // (n+1) x n_internal
  std::vector<int> iterations;     // n
  std::vector<int8_t> plastic;     // n
};

// dL: n x 9 velocity-gradient increments (row-major 3x3); mode, target: n x 6.
PathResult run_path(const sph::ConstitutiveModel& model, const double sigma0[6],
                    const double* q0, int n, const double* dL, const int* mode,
                    const double* target, double density, double dt_per_increment,
                    int max_iterations = 50, double tolerance = 1e-10,
                    double strain_rate = -1.0,
                    double temperature = std::numeric_limits<double>::quiet_NaN());

}  // namespace snowtire::material_point
