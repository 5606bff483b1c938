"""Documented numpy views of every body's state (zero-copy where the core
stores the field; SI units).  ``Simulation.bodies[name].view`` is one of:

* :class:`SnowView` — SPH particles (storage order; re-sorted during a run),
* :class:`FEView` — nodes and elements of an FE body (tire, pavement slab),
* :class:`RigidView` — nodes of a rigid surface with prescribed motion.
"""
from __future__ import annotations

import numpy as np

from . import _core
from ._validate import InputError, choice, index_array, instance, integer, number, text

__all__ = ["SnowView", "FEView", "RigidView"]


class SnowView:
    """Zero-copy numpy views of the SPH particle store (storage order).

    Storage is re-sorted by cell for locality during the run: ``id`` gives each
    row's build index, and :meth:`by_id` returns a field in build order.
    Views stay valid for the simulation's lifetime (capacity is fixed).
    """

    #: the per-particle fields by_id can reorder
    FIELDS = ("positions", "velocities", "accelerations", "masses", "density",
              "smoothing_length", "stress", "plastic_strain", "plastic_work",
              "velocity_gradient", "internal", "material", "id", "motion", "part")

    def __init__(self, body, part: np.ndarray):
        """body: the core's SPHBody; part: (N,) part index of each particle in build
        order (Simulation.add_snow makes it)."""
        self._body = instance("body", body, _core.SPHBody, "snowtire._core.SPHBody")
        self._part_by_id = index_array("part", part, shape=(body.n,))

    @property
    def n(self) -> int:
        return self._body.n

    positions = property(lambda s: s._body.x, doc="(N, 3) positions (m).")
    velocities = property(lambda s: s._body.v, doc="(N, 3) velocities (m/s).")
    accelerations = property(lambda s: s._body.a, doc="(N, 3) accelerations (m/s^2).")
    masses = property(lambda s: s._body.mass, doc="(N,) masses (kg; kg/m in 2D).")
    density = property(lambda s: s._body.rho, doc="(N,) density (kg/m^3).")
    smoothing_length = property(lambda s: s._body.h, doc="(N,) smoothing length h (m).")
    stress = property(lambda s: s._body.sigma,
                      doc="(N, 6) Cauchy stress, Voigt xx,yy,zz,xy,yz,zx (Pa), tension positive.")
    plastic_strain = property(lambda s: s._body.eps_p, doc="(N,) equivalent plastic strain (-).")
    plastic_work = property(
        lambda s: s._body.w_p,
        doc="(N,) cumulative plastic work of each particle (J; J/m in 2D), >= 0: its share "
            "of energies()['plastic'], which is their sum (V sigma_new : de_p per step).")
    velocity_gradient = property(lambda s: s._body.L, doc="(N, 9) dv_a/dx_b row-major (1/s).")
    internal = property(lambda s: s._body.internal, doc="(N, n_internal) model variables.")
    material = property(lambda s: s._body.material, doc="(N,) material index.")
    id = property(lambda s: s._body.id, doc="(N,) build index of each stored particle.")
    motion = property(lambda s: s._body.motion,
                      doc="(N,) 0 free, 1 kinematic, 2 frozen (outside the active window).")

    def set_active_window(self, lo: float, hi: float, axis: int = 0) -> tuple[int, int]:
        """Active domain: freeze the free particles whose coordinate ``axis``
        (0 x, 1 y, 2 z) lies outside [lo, hi] (m), and free the frozen ones
        inside.  A frozen particle is set at rest and skipped by every pass
        (its position, density and stress stay as they are), but it remains a
        neighbour of the active particles near it, so the active snow still
        sees the bed around it.  Use it where the snow outside the window is
        at rest or no longer matters (the bed far ahead of and behind a
        tire).  Returns (particles frozen now, particles changed by this call).
        Energy terms: ``energies()["frozen_kinetic"]`` (kinetic energy
        removed by freezing) and ``["frozen_boundary_work"]``."""
        vals = []
        for name, val in (("lo", lo), ("hi", hi)):           # +-inf: an open end
            v = number(f"active window {name}", val, "m")
            if v != v:
                raise InputError(f"active window {name} must be a number (m), got {val!r}")
            vals.append(v)
        if vals[0] > vals[1]:
            raise InputError(f"active window needs lo <= hi, got lo = {lo!r} m, hi = {hi!r} m")
        axis = choice("active window axis", integer("active window axis", axis), (0, 1, 2))
        frozen, changed = self._body.set_active_window(axis, vals[0], vals[1])
        return int(frozen), int(changed)

    @property
    def n_frozen(self) -> int:
        """Particles outside the active window (frozen)."""
        return int(self._body.n_frozen)

    @property
    def part(self) -> np.ndarray:
        """(N,) part index of each stored particle (storage order)."""
        return self._part_by_id[self._body.id]

    def by_id(self, name: str) -> np.ndarray:
        """A copy of field `name` (one of FIELDS, e.g. "positions") in build order."""
        name = choice("name", str(text("name", name)), self.FIELDS)
        arr = np.asarray(getattr(self, name))
        out = np.empty_like(arr)
        out[self._body.id] = arr
        return out

    def pressure(self) -> np.ndarray:
        """(N,) mean pressure p = -tr(sigma)/3 (Pa), compression positive."""
        return -self.stress[:, :3].sum(axis=1) / 3.0

    def energies(self) -> dict:
        """Energies of the particles (J; J/m in 2D), each accumulated on its own
        (docs/theory.md section 24): kinetic (at the last force instant), elastic
        (stored, change since the start), plastic and viscous (artificial
        viscosity) dissipation (>= 0) and gravity work.  Without walls or contact:
        kinetic + elastic + plastic + viscous - gravity_work = initial kinetic.
        With an active window (set_active_window) two more terms enter:
        frozen_kinetic (kinetic energy removed by freezing, J) and
        frozen_boundary_work (work of the frozen particles' stresses on the
        active ones, J): kinetic + elastic + plastic + viscous + frozen_kinetic
        - gravity_work - frozen_boundary_work = initial kinetic."""
        b = self._body
        return {"kinetic": b.kinetic_energy_at_forces(), "elastic": b.elastic_energy(),
                "plastic": b.plastic_dissipation(), "viscous": b.viscous_dissipation(),
                "gravity_work": b.gravity_work(), "frozen_kinetic": b.frozen_kinetic_energy(),
                "frozen_boundary_work": b.frozen_boundary_work()}


class FEView:
    """Zero-copy numpy views of an FE body (8-node hexahedra, VTK order).

    Per node (N rows): positions, velocities, forces, external_forces, masses,
    reference_positions.  Per element (E rows): stress, jacobian,
    reference_volume, element_energy, stable_step, mass_scale.
    """

    def __init__(self, core):
        """core: the core's FEBody (snowtire.fem.FEBody.core)."""
        self._c = instance("core", core, _core.FEBody, "snowtire._core.FEBody")

    n_nodes = property(lambda s: s._c.n_nodes, doc="Number of nodes N.")
    n_elements = property(lambda s: s._c.n_elements, doc="Number of elements E.")
    positions = property(lambda s: s._c.x, doc="(N, 3) node positions (m).")
    reference_positions = property(lambda s: s._c.x0, doc="(N, 3) reference positions (m).")
    velocities = property(lambda s: s._c.v, doc="(N, 3) node velocities (m/s).")
    forces = property(lambda s: s._c.f,
                      doc="(N, 3) total nodal forces of the last step (N): internal, "
                          "pressure, gravity, external and contact.")
    external_forces = property(lambda s: s._c.f_ext,
                               doc="(N, 3) user-applied nodal forces (N), writable.")
    masses = property(lambda s: s._c.mass, doc="(N,) lumped nodal masses (kg).")
    stress = property(lambda s: s._c.stress,
                      doc="(E, 6) Cauchy stress, Voigt xx,yy,zz,xy,yz,zx (Pa), tension positive.")
    jacobian = property(lambda s: s._c.jacobian, doc="(E,) volume ratio J = det F (-).")
    reference_volume = property(lambda s: s._c.volume0, doc="(E,) reference volume (m^3).")
    element_energy = property(lambda s: s._c.element_energy, doc="(E,) strain energy (J).")
    stable_step = property(lambda s: s._c.dt_element0,
                           doc="(E,) reference stable-step bound (s) before dt_safety.")
    mass_scale = property(lambda s: s._c.mass_scale,
                          doc="(E,) density factor from mass scaling (1 = none).")

    @property
    def displacements(self) -> np.ndarray:
        """(N, 3) displacements from the reference (m), a copy."""
        return np.asarray(self._c.x) - np.asarray(self._c.x0)

    def energies(self) -> dict:
        """Energies (J): kinetic, internal (strain), hourglass, damping (dissipated by
        mass damping) and external_work (all non-internal forces and the constraint
        reactions).  Balance: kinetic + internal + hourglass + damping = external_work."""
        c = self._c
        return {"kinetic": c.kinetic_energy(), "internal": c.internal_energy(),
                "hourglass": c.hourglass_energy(), "damping": c.damping_energy(),
                "external_work": c.external_work()}


class RigidView:
    """Views of a rigid surface: positions (N, 3) m, reference_positions (N, 3) m,
    quads (F, 4), nodal contact forces (N, 3) N; force (3,) N and moment (3,) N m
    of the contacts on it in the last step; displacement (3,) m."""

    def __init__(self, core):
        """core: the core's RigidSurface (Simulation.add_rigid_surface makes it)."""
        self._c = instance("core", core, _core.RigidSurface, "snowtire._core.RigidSurface")

    positions = property(lambda s: s._c.x, doc="(N, 3) node positions (m).")
    reference_positions = property(lambda s: s._c.x0, doc="(N, 3) reference positions (m).")
    quads = property(lambda s: s._c.quads, doc="(F, 4) quads, right-hand normal outward.")
    forces = property(lambda s: s._c.f, doc="(N, 3) contact forces on the nodes, last step (N).")
    force = property(lambda s: np.array(s._c.force), doc="(3,) resultant contact force (N).")
    moment = property(lambda s: np.array(s._c.moment), doc="(3,) moment about the reference (N m).")
    displacement = property(lambda s: np.array(s._c.displacement), doc="(3,) displacement (m).")

    def energies(self) -> dict:
        return {"kinetic": 0.0}
