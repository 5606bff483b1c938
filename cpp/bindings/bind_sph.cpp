#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "common.hpp"
#include "snowtire/sph/constitutive.hpp"
#include "snowtire/sph/kernels.hpp"
#include "snowtire/sph/sph_body.hpp"

namespace snowtire::bind {
using namespace snowtire::sph;

namespace {
template <class T>
std::vector<T> to_vec(const py::array_t<T, py::array::c_style | py::array::forcecast>& a,
                      std::size_t expected, const char* name) {
  if (static_cast<std::size_t>(a.size()) != expected)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(expected) +
                                " values, got " + std::to_string(a.size()));
  return std::vector<T>(a.data(), a.data() + a.size());
}
using darr = py::array_t<double, py::array::c_style | py::array::forcecast>;
}  // namespace

void bind_sph(py::module_& m) {
  py::enum_<KernelType>(m, "KernelType")
      .value("cubic_spline", KernelType::CubicSpline)
      .value("wendland_c2", KernelType::WendlandC2);
  py::enum_<ConeMatching>(m, "ConeMatching")
      .value("compression", ConeMatching::Compression)
      .value("extension", ConeMatching::Extension)
      .value("plane_strain", ConeMatching::PlaneStrain);

  m.def("kernel_value",
        [](darr r, double h, KernelType k, int dim) {
          Kernel ker(k, dim);
          py::array_t<double> out(r.size());
          auto o = out.mutable_data();
          for (py::ssize_t i = 0; i < r.size(); ++i) o[i] = ker.value(r.data()[i], h);
          return out;
        },
        py::arg("r"), py::arg("h"), py::arg("kernel") = KernelType::CubicSpline, py::arg("dim") = 3,
        "Kernel W(r, h) (1/m^dim) for distances r (m), support 2h.");
  m.def("kernel_dwdr",
        [](darr r, double h, KernelType k, int dim) {
          Kernel ker(k, dim);
          py::array_t<double> out(r.size());
          auto o = out.mutable_data();
          for (py::ssize_t i = 0; i < r.size(); ++i) o[i] = ker.dwdr(r.data()[i], h);
          return out;
        },
        py::arg("r"), py::arg("h"), py::arg("kernel") = KernelType::CubicSpline, py::arg("dim") = 3,
        "Radial derivative dW/dr (1/m^(dim+1)).");

  m.def("drucker_prager_constants",
        [](double phi, double c, ConeMatching mt) {
          double a, k;
          drucker_prager_constants(phi, c, mt, a, k);
          return py::make_tuple(a, k);
        },
        py::arg("friction_angle"), py::arg("cohesion"), py::arg("matching"),
        "(alpha, k) of f = sqrt(J2) + alpha I1 - k for Mohr-Coulomb phi (rad), c (Pa).");

  py::class_<ConstitutiveModel, std::shared_ptr<ConstitutiveModel>>(m, "ConstitutiveModel")
      .def_property_readonly("name", &ConstitutiveModel::name)
      .def_property_readonly("n_internal", &ConstitutiveModel::n_internal)
      .def_property_readonly("bulk_modulus", &ConstitutiveModel::bulk_modulus)
      .def_property_readonly("shear_modulus", &ConstitutiveModel::shear_modulus)
      .def("yield_function",
           [](const ConstitutiveModel& mdl, darr s, py::object internal, double density,
              double temperature, double strain_rate) {
             auto v = to_vec<double>(s, 6, "sigma");
             std::vector<double> q;
             if (!internal.is_none()) {
               q = to_vec<double>(internal.cast<darr>(),
                                  static_cast<std::size_t>(mdl.n_internal()), "internal");
             } else if (mdl.n_internal() > 0) {
               q.assign(mdl.n_internal(), 0.0);
               mdl.init_internal(q.data());
             }
             UpdateContext ctx;
             ctx.density = density;
             ctx.temperature = temperature;
             ctx.strain_rate = strain_rate;
             return mdl.yield_function(v.data(), q.empty() ? nullptr : q.data(), ctx);
           },
           py::arg("sigma"), py::arg("internal") = py::none(), py::arg("density") = 0.0,
           py::arg("temperature") = std::numeric_limits<double>::quiet_NaN(),
           py::arg("strain_rate") = -1.0,
           "Yield function (Pa, <= 0 admissible) at a Voigt stress (Pa, tension positive), "
           "internal variables (n_internal values; None: their initial values), density "
           "(kg/m^3), temperature (deg C; NaN: the reference) and equivalent strain rate "
           "(1/s; < 0: the reference).")
      .def("wave_modulus",
           [](const ConstitutiveModel& mdl, py::object internal, double density,
              double temperature) {
             std::vector<double> q;
             if (!internal.is_none())
               q = to_vec<double>(internal.cast<darr>(),
                                  static_cast<std::size_t>(mdl.n_internal()), "internal");
             UpdateContext ctx;
             ctx.density = density;
             ctx.temperature = temperature;
             return mdl.wave_modulus(q.empty() ? nullptr : q.data(), ctx);
           },
           py::arg("internal") = py::none(), py::arg("density") = 0.0,
           py::arg("temperature") = std::numeric_limits<double>::quiet_NaN(),
           "P-wave modulus K + 4G/3 (Pa) at a state: the sound speed is sqrt(M / density).")
      .def_property_readonly("state_dependent_moduli", &ConstitutiveModel::state_dependent_moduli);
  py::class_<LinearElastic, ConstitutiveModel, std::shared_ptr<LinearElastic>>(m, "LinearElastic")
      .def(py::init<double, double>(), py::arg("youngs_modulus"), py::arg("poisson_ratio"));
  py::class_<DruckerPrager, LinearElastic, std::shared_ptr<DruckerPrager>>(m, "DruckerPrager")
      .def(py::init<double, double, double, double, double, ConeMatching>(),
           py::arg("youngs_modulus"), py::arg("poisson_ratio"), py::arg("friction_angle"),
           py::arg("cohesion"), py::arg("dilatancy_angle"), py::arg("matching"),
           "Angles in radians, moduli and cohesion in Pa.")
      .def_property_readonly("alpha", &DruckerPrager::alpha)
      .def_property_readonly("k", &DruckerPrager::k)
      .def_property_readonly("alpha_psi", &DruckerPrager::alpha_psi);

  py::class_<SnowMechanisms>(m, "SnowMechanisms")
      .def(py::init<>())
      .def_readwrite("cap_max_compaction", &SnowMechanisms::cap_max_compaction)
      .def_readwrite("cap_pressure", &SnowMechanisms::cap_pressure)
      .def_readwrite("rate_coefficient", &SnowMechanisms::rate_coefficient)
      .def_readwrite("rate_reference", &SnowMechanisms::rate_reference)
      .def_readwrite("peak_friction_increase", &SnowMechanisms::peak_friction_increase)
      .def_readwrite("peak_plastic_strain", &SnowMechanisms::peak_plastic_strain)
      .def_readwrite("peak_cohesion_increase", &SnowMechanisms::peak_cohesion_increase)
      .def_readwrite("softening_plastic_strain", &SnowMechanisms::softening_plastic_strain)
      .def_readwrite("envelope_curvature", &SnowMechanisms::envelope_curvature)
      .def_readwrite("envelope_reference_pressure", &SnowMechanisms::envelope_reference_pressure)
      .def_readwrite("modulus_density_exponent", &SnowMechanisms::modulus_density_exponent)
      .def_readwrite("density_reference", &SnowMechanisms::density_reference)
      .def_readwrite("modulus_temperature_coefficient",
                     &SnowMechanisms::modulus_temperature_coefficient)
      .def_readwrite("strength_temperature_coefficient",
                     &SnowMechanisms::strength_temperature_coefficient)
      .def_readwrite("temperature_reference", &SnowMechanisms::temperature_reference);
  py::class_<SnowModel, ConstitutiveModel, std::shared_ptr<SnowModel>>(m, "SnowModel")
      .def(py::init<double, double, double, double, double, ConeMatching, const SnowMechanisms&>(),
           py::arg("youngs_modulus"), py::arg("poisson_ratio"), py::arg("friction_angle"),
           py::arg("cohesion"), py::arg("dilatancy_angle"), py::arg("matching"),
           py::arg("mechanisms"),
           "Drucker-Prager snow plus mechanism terms (SnowMechanisms; angles in radians, "
           "pressures and moduli in Pa).  Internal variables: kappa (equivalent deviatoric "
           "plastic strain), e_c (plastic compaction on the cap).")
      .def("strength",
           [](const SnowModel& mdl, double p, double kappa, double density, double temperature,
              double strain_rate) {
             UpdateContext ctx;
             ctx.density = density;
             ctx.temperature = temperature;
             ctx.strain_rate = strain_rate;
             return mdl.strength(p, kappa, ctx);
           },
           py::arg("pressure"), py::arg("kappa") = 0.0, py::arg("density") = 0.0,
           py::arg("temperature") = std::numeric_limits<double>::quiet_NaN(),
           py::arg("strain_rate") = -1.0,
           "sqrt(J2) at yield (Pa) at mean pressure p (Pa, compression positive).")
      .def("cap_pressure", &SnowModel::cap_pressure, py::arg("e_c"),
           "Cap pressure (Pa) after plastic compaction e_c (inf: no cap).");

  // Batched helpers for the Python start checks (sph.py): one call over (n, 6)
  // stresses instead of n Python round trips (beds of ~1e5 particles).
  m.def("initial_internal",
        [](const ConstitutiveModel& mdl, darr sigma) {
          const py::ssize_t n = sigma.ndim() == 2 ? sigma.shape(0) : 0;
          if (sigma.ndim() != 2 || sigma.shape(1) != 6)
            throw std::invalid_argument("sigma: expected shape (n, 6) (Voigt, Pa)");
          const int nq = mdl.n_internal();
          py::array_t<double> out({n, static_cast<py::ssize_t>(std::max(nq, 0))});
          double* o = out.mutable_data();
          const double* s = sigma.data();
          for (py::ssize_t i = 0; i < n; ++i)
            initial_internal_variables(mdl, s + 6 * i, o + static_cast<py::ssize_t>(nq) * i);
          return out;
        },
        py::arg("model"), py::arg("sigma"),
        "Internal variables (n, n_internal) an SPH particle of this model starts with at "
        "each initial Voigt stress (n, 6) (Pa, tension positive): the model's initial "
        "values, with a SnowModel's cap compaction e_c = lambda p0 / (p0 + p_y) so that "
        "the initial mean pressure p0 (Pa) lies on the compaction cap.");
  m.def("yield_function_batch",
        [](const ConstitutiveModel& mdl, darr sigma, py::object internal, py::object density,
           double temperature, double strain_rate) {
          if (sigma.ndim() != 2 || sigma.shape(1) != 6)
            throw std::invalid_argument("sigma: expected shape (n, 6) (Voigt, Pa)");
          const py::ssize_t n = sigma.shape(0);
          const int nq = mdl.n_internal();
          std::vector<double> q0(static_cast<std::size_t>(std::max(nq, 0)), 0.0);
          if (nq > 0) mdl.init_internal(q0.data());
          darr qa;
          const bool has_q = !internal.is_none();
          if (has_q) {
            qa = internal.cast<darr>();
            if (qa.ndim() != 2 || qa.shape(0) != n || qa.shape(1) != nq)
              throw std::invalid_argument("internal: expected shape (" + std::to_string(n) +
                                          ", " + std::to_string(nq) + ") or None");
          }
          darr rho = density.cast<darr>();
          if (!(rho.ndim() == 0 || rho.size() == 1 || (rho.ndim() == 1 && rho.shape(0) == n)))
            throw std::invalid_argument("density: expected a number or shape (" +
                                        std::to_string(n) + ",) (kg/m^3)");
          const bool rho_each = rho.ndim() == 1 && rho.shape(0) == n && n != 1;
          py::array_t<double> out(n);
          double* o = out.mutable_data();
          const double* s = sigma.data();
          UpdateContext ctx;
          ctx.temperature = temperature;
          ctx.strain_rate = strain_rate;
          for (py::ssize_t i = 0; i < n; ++i) {
            ctx.density = rho.data()[rho_each ? i : 0];
            const double* q = nq <= 0 ? nullptr
                              : has_q ? qa.data() + static_cast<py::ssize_t>(nq) * i
                                   : q0.data();
            o[i] = mdl.yield_function(s + 6 * i, q, ctx);
          }
          return out;
        },
        py::arg("model"), py::arg("sigma"), py::arg("internal") = py::none(),
        py::arg("density") = 0.0,
        py::arg("temperature") = std::numeric_limits<double>::quiet_NaN(),
        py::arg("strain_rate") = -1.0,
        "The model's yield function (Pa, <= 0 admissible) at each Voigt stress (n, 6) (Pa, "
        "tension positive), with internal variables (n, n_internal) (None: the initial "
        "values), density (kg/m^3; a number or (n,)), temperature (deg C; NaN: the "
        "reference) and equivalent strain rate (1/s; < 0: the reference).");

  py::class_<SPHParams>(m, "SPHParams")
      .def(py::init<>())
      .def_readwrite("dim", &SPHParams::dim)
      .def_readwrite("kernel", &SPHParams::kernel)
      .def_readwrite("cfl", &SPHParams::cfl)
      .def_readwrite("av_alpha", &SPHParams::av_alpha)
      .def_readwrite("av_beta", &SPHParams::av_beta)
      .def_readwrite("artificial_stress", &SPHParams::artificial_stress)
      .def_readwrite("as_epsilon", &SPHParams::as_epsilon)
      .def_readwrite("as_n", &SPHParams::as_n)
      .def_readwrite("as_q_spacing", &SPHParams::as_q_spacing)
      .def_readwrite("variable_h", &SPHParams::variable_h)
      .def_readwrite("gradient_correction", &SPHParams::gradient_correction)
      .def_readwrite("correction_min_det", &SPHParams::correction_min_det)
      .def_readwrite("h_min", &SPHParams::h_min)
      .def_readwrite("h_max", &SPHParams::h_max)
      .def_readwrite("gravity", &SPHParams::gravity)
      .def_readwrite("velocity_damping", &SPHParams::velocity_damping)
      .def_readwrite("resort_interval", &SPHParams::resort_interval)
      .def_readwrite("neighbour_skin", &SPHParams::neighbour_skin);

  py::class_<SPHTimers>(m, "SPHTimers")
      .def_readonly("neighbours", &SPHTimers::neighbours)
      .def_readonly("rates", &SPHTimers::rates)
      .def_readonly("constitutive", &SPHTimers::constitutive)
      .def_readonly("forces", &SPHTimers::forces)
      .def_readonly("integrate", &SPHTimers::integrate)
      .def_readonly("steps", &SPHTimers::steps);

  py::class_<SPHBody, solver::Body, std::shared_ptr<SPHBody>>(m, "SPHBody")
      .def(py::init([](darr x, darr v, darr mass, darr rho, darr h, py::array_t<int32_t> material,
                       py::array_t<int8_t> motion, darr sigma, int n_internal,
                       std::vector<std::shared_ptr<ConstitutiveModel>> models, SPHParams prm,
                       std::optional<std::vector<double>> temperature) {
             const std::size_t n = static_cast<std::size_t>(mass.size());
             ParticleStore s(n, n_internal);
             s.x = to_vec<double>(x, 3 * n, "x");
             s.v = to_vec<double>(v, 3 * n, "v");
             s.mass = to_vec<double>(mass, n, "mass");
             s.rho = to_vec<double>(rho, n, "rho");
             s.h = to_vec<double>(h, n, "h");
             s.h0 = s.h;
             s.material = to_vec<int32_t>(material, n, "material");
             s.motion = to_vec<int8_t>(motion, n, "motion");
             s.sigma = to_vec<double>(sigma, 6 * n, "sigma");
             std::vector<ModelPtr> ms(models.begin(), models.end());
             return std::make_shared<SPHBody>(std::move(s), std::move(ms), prm,
                                              temperature.value_or(std::vector<double>{}));
           }),
           py::arg("x"), py::arg("v"), py::arg("mass"), py::arg("rho"), py::arg("h"),
           py::arg("material"), py::arg("motion"), py::arg("sigma"), py::arg("n_internal"),
           py::arg("models"), py::arg("params"), py::arg("material_temperature") = py::none(),
           "material_temperature: one temperature (deg C; NaN: unknown, the models' "
           "reference) per model, handed to it in the update context; None: all unknown.  "
           "Internal variables start at initial_internal(model, sigma).")
      .def_property_readonly("n", [](SPHBody& b) { return b.particles().n; })
      .def_property_readonly("n_internal", [](SPHBody& b) { return b.particles().n_internal; })
#define SNOWTIRE_VIEW(NAME, COLS)                                                      \
  .def_property_readonly(#NAME, [](py::object self) {                                 \
    auto& p = self.cast<SPHBody&>().particles();                                      \
    return view(p.NAME, p.n, COLS, self);                                             \
  })
      SNOWTIRE_VIEW(x, 3) SNOWTIRE_VIEW(v, 3) SNOWTIRE_VIEW(a, 3) SNOWTIRE_VIEW(mass, 0)
      SNOWTIRE_VIEW(rho, 0) SNOWTIRE_VIEW(drho, 0) SNOWTIRE_VIEW(h, 0) SNOWTIRE_VIEW(h0, 0)
      SNOWTIRE_VIEW(sigma, 6) SNOWTIRE_VIEW(eps_p, 0) SNOWTIRE_VIEW(w_p, 0) SNOWTIRE_VIEW(L, 9)
      SNOWTIRE_VIEW(material, 0) SNOWTIRE_VIEW(id, 0) SNOWTIRE_VIEW(motion, 0)
#undef SNOWTIRE_VIEW
      .def_property_readonly("internal", [](py::object self) {
        auto& p = self.cast<SPHBody&>().particles();
        return view(p.internal, p.n, static_cast<std::size_t>(std::max(p.n_internal, 1)), self);
      })
      .def_property_readonly("params", [](SPHBody& b) { return b.params(); },
                             "A copy of the body's settings (fixed at construction).")
      .def_property("gravity", [](SPHBody& b) { return b.params().gravity; }, &SPHBody::set_gravity,
                    "Gravity (m/s^2), settable between steps.")
      .def_property("velocity_damping", [](SPHBody& b) { return b.params().velocity_damping; },
                    &SPHBody::set_velocity_damping, "Mass-proportional damping (1/s).")
      .def("set_external_force",
           [](SPHBody& b, darr f) {
             const std::size_t n = b.particles().n;
             if (f.ndim() != 2 || static_cast<std::size_t>(f.shape(0)) != n || f.shape(1) != 3)
               throw py::value_error("external force must have shape (" + std::to_string(n) +
                                     ", 3) (N, one row per particle in storage order)");
             try {
               b.set_external_force(std::vector<double>(f.data(), f.data() + f.size()));
             } catch (const std::invalid_argument& e) { throw py::value_error(e.what()); }
           },
           py::arg("force"),
           "External force on each particle (N; N/m in 2D), (n, 3) in the present storage "
           "order (rows of x, id); each row then travels with its particle through the "
           "re-sorting.  Every step adds f/m to the free particles' acceleration, until set "
           "again or cleared (pressure boundaries, prescribed loads).")
      .def("clear_external_force", &SPHBody::clear_external_force,
           "Set every external force to zero.")
      .def_property_readonly("external_force",
                             [](const SPHBody& b) -> py::object {
                               const double* f = b.external_force();
                               if (!f) return py::none();
                               const auto n = static_cast<py::ssize_t>(b.particles().n);
                               py::array_t<double> out({n, static_cast<py::ssize_t>(3)});
                               std::copy(f, f + 3 * n, out.mutable_data());
                               return out;
                             },
                             "A copy (n, 3) of the external forces in storage order (N), or "
                             "None when none was set.")
      .def("external_work", &SPHBody::external_work,
           "Cumulative work of the external forces on the free particles (J; J/m in 2D).")
      .def("material_temperature", &SPHBody::material_temperature, py::arg("material"),
           "Temperature (deg C; NaN: unknown) of material k's particles.")
      .def("set_material_temperature", &SPHBody::set_material_temperature, py::arg("material"),
           py::arg("celsius"), "Set material k's temperature (deg C; NaN: unknown) between steps.")
      .def_property_readonly("state_dependent_moduli", &SPHBody::state_dependent_moduli,
                             "True when a material's moduli vary with the state (per-particle "
                             "sound speed).")
      .def("wave_modulus",
           [](const SPHBody& b) {
             const std::size_t n = b.particles().n;
             py::array_t<double> out(static_cast<py::ssize_t>(n));
             double* o = out.mutable_data();
             for (std::size_t i = 0; i < n; ++i) o[i] = b.wave_modulus(i);
             return out;
           },
           "P-wave modulus K + 4G/3 (Pa) of each particle at its present state: its sound "
           "speed is sqrt(M / rho), as the stable step and the viscosity use it.")
      .def_property_readonly("timers", [](SPHBody& b) { return b.timers(); })
      .def("reset_timers", [](SPHBody& b) { b.timers() = SPHTimers{}; })
      .def_property_readonly("n_pairs", [](SPHBody& b) { return b.pairs().n_pairs(); },
                             "Pairs in the Verlet lists (support + skin).")
      .def_property_readonly("n_interacting_pairs", &SPHBody::n_interacting_pairs,
                             "Pairs inside the kernel support at the last rate pass.")
      .def_property_readonly("n_list_rebuilds", &SPHBody::n_rebuilds)
      .def("kinetic_energy_at_forces", &SPHBody::kinetic_energy_at_forces,
           "Kinetic energy at the force instant t^n of the last step (v^n = v^(n-1/2) + "
           "dt_prev/2 a^n), the instant of the energy terms below (J; J/m in 2D); 0 before "
           "the first step.")
      .def("stress_work", &SPHBody::stress_work,
           "Cumulative stress work sum V sigma_mid : D dt since the start (J; J/m in 2D) = "
           "elastic_energy() + plastic_dissipation().")
      .def("elastic_energy", &SPHBody::elastic_energy,
           "Change of the stored elastic strain energy since the start, stress_work() - "
           "plastic_dissipation() (J; J/m in 2D).")
      .def("plastic_dissipation", &SPHBody::plastic_dissipation,
           "Cumulative plastic dissipation sum V sigma_new : de_p dt >= 0 (J; J/m in 2D).")
      .def("viscous_dissipation", &SPHBody::viscous_dissipation,
           "Cumulative energy removed by the Monaghan artificial viscosity, >= 0 "
           "(J; J/m in 2D).")
      .def("gravity_work", &SPHBody::gravity_work,
           "Cumulative work of gravity on the free particles, sum m g . v dt "
           "(J; J/m in 2D; either sign).")
      .def("frozen_kinetic_energy", &SPHBody::frozen_kinetic_energy,
           "Kinetic energy the particles had when set_active_window froze them (J; J/m in 2D).")
      .def("frozen_boundary_work", &SPHBody::frozen_boundary_work,
           "Cumulative work of the frozen particles' stresses on their active neighbours "
           "(J; J/m in 2D; either sign).")
      .def("set_active_window", [](SPHBody& b, int axis, double lo, double hi) {
             try { return b.set_active_window(axis, lo, hi); }
             catch (const std::invalid_argument& e) { throw py::value_error(e.what()); } },
           py::arg("axis"), py::arg("lo"), py::arg("hi"),
           "Active domain: freeze the free particles whose coordinate `axis` lies outside "
           "[lo, hi] m (at rest, skipped by every pass, still neighbours of the active ones) "
           "and free the frozen ones inside.  Returns (frozen now, changed).")
      .def_property_readonly("n_frozen", &SPHBody::n_frozen)
      .def("add_symmetry_plane", &SPHBody::add_symmetry_plane, py::arg("point"), py::arg("normal"),
           "Mirror-ghost symmetry plane (free-slip wall); returns its index.")
      .def("symmetry_plane_force", [](SPHBody& b, int k) {
             if (k < 0 || k >= static_cast<int>(b.symmetry_planes().size()))
               throw py::index_error("no symmetry plane " + std::to_string(k));
             return b.symmetry_planes()[k].force; }, py::arg("index"),
           "Force of the particles on symmetry plane k in the last step (N; N/m in 2D).")
      .def_property_readonly("n_ghosts", &SPHBody::n_ghosts)
      .def("update_neighbours", &SPHBody::update_neighbours,
           py::call_guard<py::gil_scoped_release>())
      .def("evaluate_rates", &SPHBody::evaluate_rates, py::call_guard<py::gil_scoped_release>(),
           "Neighbour search, then density rate and velocity gradient at the current state.")
      .def("evaluate_forces", &SPHBody::evaluate_forces, py::call_guard<py::gil_scoped_release>(),
           "Accelerations from the current stress (call evaluate_rates first).")
      .def("find_coincident", &SPHBody::find_coincident, py::arg("tol"),
           "First pair (storage indices) closer than tol*h, or (-1, -1); call after update_neighbours().");
}

}  // namespace snowtire::bind
