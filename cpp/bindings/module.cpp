#include "common.hpp"

#ifdef SNOWTIRE_HAVE_OPENMP
#include <omp.h>
#endif

PYBIND11_MODULE(_core, m) {
  m.doc() = "snowtire C++ core: SPH snow, constitutive models, the explicit stepper";
  m.def("openmp_threads", []() {
#ifdef SNOWTIRE_HAVE_OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
  }, "Number of OpenMP threads the core will use (1 without OpenMP).");
  m.def("set_threads", [](int n) {
#ifdef SNOWTIRE_HAVE_OPENMP
    omp_set_num_threads(n);
#else
    (void)n;
#endif
  }, pybind11::arg("n"), "Set the number of OpenMP threads.");
  snowtire::bind::bind_solver(m);
  snowtire::bind::bind_sph(m);
  snowtire::bind::bind_material_point(m);
  snowtire::bind::bind_fem(m);
  snowtire::bind::bind_contact(m);
}
