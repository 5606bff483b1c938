#include "snowtire/sph/particles.hpp"

#include <algorithm>

namespace snowtire::sph {

void ParticleStore::resize(std::size_t n_, int n_int) {
  n = n_;
  n_internal = n_int;
  x.assign(3 * n, 0.0); v.assign(3 * n, 0.0); a.assign(3 * n, 0.0);
  mass.assign(n, 0.0); rho.assign(n, 0.0); drho.assign(n, 0.0);
  h.assign(n, 0.0); h0.assign(n, 0.0);
  sigma.assign(6 * n, 0.0); eps_p.assign(n, 0.0); w_p.assign(n, 0.0);
  L.assign(9 * n, 0.0);
  internal.assign(std::max<std::size_t>(1, n * std::max(n_int, 0)), 0.0);
  material.assign(n, 0); id.resize(n); motion.assign(n, Free);
  for (std::size_t i = 0; i < n; ++i) id[i] = static_cast<int64_t>(i);
}

namespace {
template <class T>
void permute_field(std::vector<T>& f, const std::vector<int64_t>& perm, std::size_t stride,
                   std::vector<T>& scratch) {
  if (stride == 0) return;
  scratch.resize(f.size());
  const std::size_t n = perm.size();
#pragma omp parallel for schedule(static) if (n >= 4096)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(n); ++k)
    for (std::size_t c = 0; c < stride; ++c) scratch[k * stride + c] = f[perm[k] * stride + c];
  // copy back so the buffer (and any numpy view of it) keeps its address
  std::copy(scratch.begin(), scratch.begin() + n * stride, f.begin());
}
}  // namespace

void ParticleStore::permute(const std::vector<int64_t>& perm) {
  std::vector<double> sd;
  permute_field(x, perm, 3, sd); permute_field(v, perm, 3, sd); permute_field(a, perm, 3, sd);
  permute_field(mass, perm, 1, sd); permute_field(rho, perm, 1, sd);
  permute_field(drho, perm, 1, sd); permute_field(h, perm, 1, sd);
  permute_field(h0, perm, 1, sd); permute_field(sigma, perm, 6, sd);
  permute_field(eps_p, perm, 1, sd); permute_field(w_p, perm, 1, sd);
  permute_field(L, perm, 9, sd);
  permute_field(internal, perm, static_cast<std::size_t>(n_internal), sd);
  std::vector<int32_t> si; permute_field(material, perm, 1, si);
  std::vector<int64_t> sl; permute_field(id, perm, 1, sl);
  std::vector<int8_t> sm; permute_field(motion, perm, 1, sm);
  for (std::size_t k = 0; k < aux.size(); ++k)
    permute_field(aux[k], perm, static_cast<std::size_t>(aux_stride[k]), sd);
}

}  // namespace snowtire::sph
