#include <pybind11/stl.h>

#include <limits>

#include "common.hpp"
#include "snowtire/material_point/driver.hpp"

namespace snowtire::bind {

void bind_material_point(py::module_& m) {
  using darr = py::array_t<double, py::array::c_style | py::array::forcecast>;
  using iarr = py::array_t<int, py::array::c_style | py::array::forcecast>;
  m.def(
      "run_material_point",
      [](const sph::ConstitutiveModel& model, darr sigma0, darr dL, iarr mode, darr target,
         double density, double dt, int max_iterations, double tolerance,
         double strain_rate, double temperature) {
        const int n = static_cast<int>(mode.size() / 6);
        if (sigma0.size() != 6) throw std::invalid_argument("sigma0: expected 6 values");
        if (dL.size() != 9 * n) throw std::invalid_argument("dL: expected n x 9 values");
        if (target.size() != 6 * n) throw std::invalid_argument("target: expected n x 6 values");
        material_point::PathResult r;
        {
          py::gil_scoped_release release;
          r = material_point::run_path(model, sigma0.data(), nullptr, n, dL.data(), mode.data(),
                                       target.data(), density, dt, max_iterations, tolerance,
                                       strain_rate, temperature);
        }
        const int nq = std::max(1, model.n_internal());
        auto arr2 = [](std::vector<double>& v, py::ssize_t rows, py::ssize_t cols) {
          py::array_t<double> a({rows, cols});
          std::copy(v.begin(), v.begin() + rows * cols, a.mutable_data());
          return a;
        };
        py::dict out;
        out["stress"] = arr2(r.stress, n + 1, 6);
        out["strain"] = arr2(r.strain, n + 1, 6);
        out["internal"] = arr2(r.internal, n + 1, nq);
        out["eps_p"] = py::array_t<double>(n + 1, r.eps_p.data());
        out["iterations"] = py::array_t<int>(n, r.iterations.data());
        out["plastic"] = py::array_t<int8_t>(n, r.plastic.data());
        return out;
      },
      py::arg("model"), py::arg("sigma0"), py::arg("dL"), py::arg("mode"), py::arg("target"),
      py::arg("density") = 0.0, py::arg("dt") = 1.0, py::arg("max_iterations") = 50,
      py::arg("tolerance") = 1e-10, py::arg("strain_rate") = -1.0,
      py::arg("temperature") = std::numeric_limits<double>::quiet_NaN(),
      "Run a constitutive model along a mixed stress/strain path (see snowtire.material_point).");
}

}  // namespace snowtire::bind
