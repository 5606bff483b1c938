#include <pybind11/stl.h>

#include "common.hpp"
#include "snowtire/fem/fe_body.hpp"
#include "snowtire/fem/rigid_surface.hpp"
#include "snowtire/fem/fe_material.hpp"

namespace snowtire::bind {
using namespace snowtire::fem;

namespace {
using darr = py::array_t<double, py::array::c_style | py::array::forcecast>;
using larr = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;
using iarr = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;
template <class T, class A>
std::vector<T> vec(const A& a) { return std::vector<T>(a.data(), a.data() + a.size()); }
Mat3 mat3(const darr& a, const char* name) {
  if (a.size() != 9) throw std::invalid_argument(std::string(name) + " must be 3 x 3");
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = a.data()[3 * r + c];
  return m;
}
py::array_t<double> to_np(const Mat3& m) {
  py::array_t<double> out({3, 3});
  auto o = out.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o(r, c) = m(r, c);
  return out;
}
}  // namespace

void bind_fem(py::module_& m) {
  py::class_<FEMaterial, std::shared_ptr<FEMaterial>>(m, "FEMaterial")
      .def_property_readonly("name", &FEMaterial::name)
      .def_property_readonly("density", &FEMaterial::density)
      .def("cauchy",
           [](const FEMaterial& mt, darr F, darr fibre) {
             auto fv = vec<double>(fibre);
             if (fv.size() != 3) throw std::invalid_argument("fibre must be 3 values");
             return to_np(mt.cauchy(mat3(F, "F"), fibre_frame(Vec3(fv[0], fv[1], fv[2]))));
           },
           py::arg("F"), py::arg("fibre"), "Cauchy stress (Pa) at the deformation gradient F.")
      .def("strain_energy",
           [](const FEMaterial& mt, darr F, darr fibre) {
             auto fv = vec<double>(fibre);
             Mat3 P;
             double W;
             mt.piola(mat3(F, "F"), fibre_frame(Vec3(fv[0], fv[1], fv[2])), P, W);
             return W;
           },
           py::arg("F"), py::arg("fibre"), "Strain energy per reference volume (J/m^3).")
      .def("small_strain_stiffness",
           [](const FEMaterial& mt, darr fibre) {
             auto fv = vec<double>(fibre);
             Mat6 C = mt.small_strain_stiffness(fibre_frame(Vec3(fv[0], fv[1], fv[2])));
             py::array_t<double> out({6, 6});
             auto o = out.mutable_unchecked<2>();
             for (int r = 0; r < 6; ++r)
               for (int c = 0; c < 6; ++c) o(r, c) = C(r, c);
             return out;
           },
           py::arg("fibre"), "Voigt (xx yy zz xy yz zx, engineering shear) small-strain stiffness (Pa).");
  py::class_<Yeoh, FEMaterial, std::shared_ptr<Yeoh>>(m, "Yeoh")
      .def(py::init<double, double, double, double, double>(), py::arg("c10"), py::arg("c20"),
           py::arg("c30"), py::arg("bulk_modulus"), py::arg("density"))
      .def("incompressible_stress", &yeoh_incompressible_stress, py::arg("mode"), py::arg("stretch"))
      .def("incompressible_slope", &yeoh_incompressible_slope, py::arg("mode"), py::arg("stretch"));
  py::class_<Orthotropic, FEMaterial, std::shared_ptr<Orthotropic>>(m, "Orthotropic")
      .def(py::init<double, double, double, double, double, double, double, double, double, double>(),
           py::arg("ea"), py::arg("eb"), py::arg("ec"), py::arg("nu_ba"), py::arg("nu_ca"),
           py::arg("nu_cb"), py::arg("gab"), py::arg("gbc"), py::arg("gca"), py::arg("density"));
  m.def("fibre_frame", [](darr a) {
    auto v = vec<double>(a);
    if (v.size() != 3) throw std::invalid_argument("fibre must be 3 values");
    return to_np(fibre_frame(Vec3(v[0], v[1], v[2])));
  }, py::arg("a"), "Orthonormal frame (columns a, b, c) from a fibre direction.");

  py::enum_<HourglassForm>(m, "HourglassForm")
      .value("flanagan_belytschko", HourglassForm::FlanaganBelytschko)
      .value("assumed_strain", HourglassForm::AssumedStrain);
  py::class_<FEParams>(m, "FEParams")
      .def(py::init<>())
      .def_readwrite("hourglass_coefficient", &FEParams::hourglass_coefficient)
      .def_readwrite("hourglass_form", &FEParams::hourglass_form)
      .def_readwrite("dt_safety", &FEParams::dt_safety)
      .def_readwrite("gravity", &FEParams::gravity)
      .def_readwrite("mass_damping", &FEParams::mass_damping)
      .def_readwrite("mass_scaling_dt", &FEParams::mass_scaling_dt)
      .def_readwrite("vectorised", &FEParams::vectorised);

  py::class_<FEBody, solver::Body, std::shared_ptr<FEBody>>(m, "FEBody")
      .def(py::init([](darr nodes, larr hexes, iarr material, darr fibre,
                       std::vector<FEMaterialPtr> mats, FEParams prm) {
             return std::make_shared<FEBody>(vec<double>(nodes), vec<int64_t>(hexes),
                                             vec<int32_t>(material), vec<double>(fibre),
                                             std::move(mats), prm);
           }),
           py::arg("nodes"), py::arg("hexes"), py::arg("material"), py::arg("fibre"),
           py::arg("materials"), py::arg("params"))
      .def_property_readonly("n_nodes", &FEBody::n_nodes)
      .def_property_readonly("n_elements", &FEBody::n_elements)
      .def_property_readonly("vectorised", &FEBody::vectorised)
#define FE_VIEW(NAME, COUNT, COLS)                                                  \
  .def_property_readonly(#NAME, [](py::object self) {                              \
    auto& b = self.cast<FEBody&>();                                                 \
    return view(b.NAME, b.COUNT(), COLS, self);                                     \
  })
      FE_VIEW(x, n_nodes, 3) FE_VIEW(v, n_nodes, 3) FE_VIEW(f, n_nodes, 3)
      FE_VIEW(f_ext, n_nodes, 3) FE_VIEW(mass, n_nodes, 0) FE_VIEW(x0, n_nodes, 3)
      FE_VIEW(stress, n_elements, 6) FE_VIEW(volume0, n_elements, 0)
      FE_VIEW(jacobian, n_elements, 0) FE_VIEW(dt_element0, n_elements, 0)
      FE_VIEW(element_energy, n_elements, 0) FE_VIEW(mass_scale, n_elements, 0)
#undef FE_VIEW
      .def_readwrite("params", &FEBody::params)
      .def("internal_energy", &FEBody::internal_energy)
      .def("kinetic_energy_at_forces", &FEBody::kinetic_energy_at_forces)
      .def("hourglass_energy", &FEBody::hourglass_energy)
      .def("external_work", &FEBody::external_work)
      .def("contact_work", &FEBody::contact_work,
           "Part of external_work done by the interactions on the free nodes (J).")
      .def("evaluate", &FEBody::evaluate)
      .def("set_prescribed",
           [](FEBody& b, larr nodes, darr vel, std::array<bool, 3> dofs) {
             b.set_prescribed(vec<int64_t>(nodes), vec<double>(vel), dofs);
           },
           py::arg("nodes"), py::arg("velocity"), py::arg("dofs") = std::array<bool, 3>{true, true, true})
      .def("damping_energy", &FEBody::damping_energy)
      .def_property_readonly("physical_mass", &FEBody::physical_mass)
      .def_property_readonly("added_mass", &FEBody::added_mass)
      .def("set_pressure_faces", [](FEBody& b, larr faces) { b.set_pressure_faces(vec<int64_t>(faces)); },
           py::arg("faces"))
      .def("set_pressure", &FEBody::set_pressure, py::arg("pressure"), py::arg("t_start"), py::arg("t_ramp"))
      .def("pressure_at", &FEBody::pressure_at, py::arg("t"))
      .def_property_readonly("pressure", &FEBody::pressure)
      .def_property_readonly("n_pressure_faces", &FEBody::n_pressure_faces)
      .def("set_rigid",
           [](FEBody& b, larr nodes, double m, std::array<double, 3> I, std::array<double, 3> c) {
             b.set_rigid(vec<int64_t>(nodes), m, I, c);
           },
           py::arg("nodes"), py::arg("extra_mass"), py::arg("extra_inertia"), py::arg("center"))
      .def_property_readonly("rigid_nodes", [](const FEBody& b) {
        return py::array_t<int64_t>(b.rigid_nodes().size(), b.rigid_nodes().data());
      })
      .def_property_readonly("rigid_mass", &FEBody::rigid_mass)
      .def_property_readonly("has_rigid", &FEBody::has_rigid, "True when a rigid group (rim) is set.")
      .def_readwrite("rigid_prescribed", &FEBody::rigid_prescribed)
      .def_readwrite("rigid_velocity", &FEBody::rigid_velocity)
      .def_readwrite("rigid_load", &FEBody::rigid_load)
      .def_readonly("rigid_reaction", &FEBody::rigid_reaction)
      .def_readonly("rigid_tire_force", &FEBody::rigid_tire_force)
      .def_readwrite("rigid_damping", &FEBody::rigid_damping,
                     "Dashpots on the free rigid DOFs (N s/m, N m s/rad); their force is in rigid_reaction.")
      .def_readonly("rigid_reaction_impulse", &FEBody::rigid_reaction_impulse,
                    "Running sum of rigid_reaction * dt_kick (N s, N m s): interval means.")
      .def_readonly("rigid_tire_force_impulse", &FEBody::rigid_tire_force_impulse,
                    "Running sum of rigid_tire_force * dt_kick (N s, N m s).")
      .def_readonly("rigid_elapsed", &FEBody::rigid_elapsed, "Sum of dt_kick of the rigid updates (s).")
      .def_readonly("rigid_center", &FEBody::rigid_center)
      .def_property_readonly("rigid_rotation", [](const FEBody& b) { return to_np(b.rigid_rotation); })
      .def("clear_prescribed", &FEBody::clear_prescribed);

  py::class_<RigidSurface, solver::Body, std::shared_ptr<RigidSurface>>(m, "RigidSurface",
      "Rigid surface of quads with a prescribed translation velocity (no dynamics).")
      .def(py::init([](darr nodes, larr quads, std::string name) {
             return std::make_shared<RigidSurface>(vec<double>(nodes), vec<int64_t>(quads), name);
           }),
           py::arg("nodes"), py::arg("quads"), py::arg("name") = "rigid")
      .def_property("velocity", &RigidSurface::velocity, &RigidSurface::set_velocity,
                    "Prescribed translation velocity (m/s).")
      .def_property_readonly("n_nodes", &RigidSurface::n_nodes)
      .def_property_readonly("x", [](py::object self) {
        auto& b = self.cast<RigidSurface&>();
        return view(b.x, b.n_nodes(), 3, self); }, "(N, 3) node positions (m).")
      .def_property_readonly("x0", [](py::object self) {
        auto& b = self.cast<RigidSurface&>();
        return view(b.x0, b.n_nodes(), 3, self); }, "(N, 3) reference positions (m).")
      .def_property_readonly("mass", [](py::object self) {
        auto& b = self.cast<RigidSurface&>();
        return view(b.mass, b.n_nodes(), 0, self); }, "(N,) node masses: +inf (rigid).")
      .def_property_readonly("f", [](py::object self) {
        auto& b = self.cast<RigidSurface&>();
        return view(b.f, b.n_nodes(), 3, self); }, "(N, 3) contact forces on the nodes, last step (N).")
      .def_property_readonly("quads", [](const RigidSurface& b) {
        return py::array_t<int64_t>({static_cast<py::ssize_t>(b.quads().size() / 4), py::ssize_t(4)}, b.quads().data()); })
      .def_readonly("force", &RigidSurface::force, "Resultant of the contact forces on it, last step (N).")
      .def_readonly("moment", &RigidSurface::moment, "Their moment about `reference` (N m).")
      .def_readwrite("reference", &RigidSurface::reference, "Moment reference point (m); moves with the surface.")
      .def_readonly("displacement", &RigidSurface::displacement, "Displacement since creation (m).");
}

}  // namespace snowtire::bind
