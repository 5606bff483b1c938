// Helpers shared by the binding files: zero-copy numpy views of C++ buffers.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <vector>

namespace snowtire::bind {
namespace py = pybind11;

// View of a std::vector owned by `owner` (kept alive as the array's base);
// shape (n) when cols == 0, else (n, cols).  No copy: an empty base would copy.
template <class T>
py::array view(std::vector<T>& buf, std::size_t n, std::size_t cols, py::handle owner) {
  if (cols == 0)
    return py::array_t<T>({static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(T))},
                          buf.data(), owner);
  return py::array_t<T>({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(cols)},
                        {static_cast<py::ssize_t>(cols * sizeof(T)), static_cast<py::ssize_t>(sizeof(T))},
                        buf.data(), owner);
}

void bind_sph(py::module_& m);
void bind_solver(py::module_& m);
void bind_material_point(py::module_& m);
void bind_fem(py::module_& m);
void bind_contact(py::module_& m);

}  // namespace snowtire::bind
