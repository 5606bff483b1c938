// Particle storage: plain structure-of-arrays, one contiguous buffer per
// field, capacity fixed at construction so numpy views stay valid.
// Vectors are N x 3 row-major; stress is N x 6 Voigt (xx, yy, zz, xy, yz, zx),
// tension-positive; internal variables are N x n_internal.
#pragma once
#include <cstdint>
#include <vector>

namespace snowtire::sph {

// Free: integrated.  Kinematic: velocity held (clamps, rigs).  Frozen: out
// of the active domain (SPHBody::set_active_window): at rest and skipped by
// every pass, but still a neighbour of the active particles near it.
enum Motion : int8_t { Free = 0, Kinematic = 1, Frozen = 2 };

struct ParticleStore {
  std::size_t n = 0;
  int n_internal = 0;
  std::vector<double> x, v, a;      // position (m), velocity (m/s), acceleration (m/s^2)
  std::vector<double> mass;         // kg
  std::vector<double> rho, drho;    // density (kg/m^3) and its rate (kg/m^3/s)
  std::vector<double> h, h0;        // smoothing length and its reference value (m)
  std::vector<double> sigma;        // Cauchy stress (Pa), tension positive
  std::vector<double> eps_p;        // equivalent plastic strain (-)
  std::vector<double> w_p;          // cumulative plastic work (J; J/m in 2D): the
                                    // particle's share of SPHBody::plastic_dissipation
  std::vector<double> L;            // velocity gradient dv_a/dx_b (1/s), N x 9
  std::vector<double> internal;     // model internal variables, N x n_internal
  std::vector<int32_t> material;    // index into the body's model list
  std::vector<int64_t> id;          // original (build) index; storage is re-sorted by cell
  std::vector<int8_t> motion;       // Free, Kinematic (velocity held: clamps, rigs) or Frozen
  // Per-particle state owned by interactions (e.g. a wall's tangential stick
  // springs): permuted with the particles, so it survives the re-sorting.
  std::vector<std::vector<double>> aux;
  std::vector<int> aux_stride;
  int add_aux(int stride) {
    aux.emplace_back(n * static_cast<std::size_t>(stride), 0.0);
    aux_stride.push_back(stride);
    return static_cast<int>(aux.size()) - 1;
  }

  ParticleStore() = default;
  ParticleStore(std::size_t n_, int n_int) { resize(n_, n_int); }
  void resize(std::size_t n_, int n_int);
  // Apply a permutation: new index k takes old index perm[k].
  void permute(const std::vector<int64_t>& perm);
};

}  // namespace snowtire::sph
