"""The scene builder: declare every body and interaction, then ``finalize()``
into one :class:`snowtire.Simulation`.

>>> scene = Scene()
>>> scene.add_snow(bed)
>>> scene.add_tire(tire)
>>> scene.add_pavement((0, -0.2, -0.05), (3.0, 0.2, 0.0))
>>> scene.add_contact("snow", "tire")
>>> sim = scene.finalize()

Bodies are built first and interactions after them, whatever the order of the
calls, so a contact may be declared before the bodies it names; unknown names,
a body paired with itself and overlapping bodies raise InputError at
``finalize()``.
"""
from __future__ import annotations

from ._validate import InputError
from .simulation import Simulation

_BODY_CALLS = ("add_snow", "add_fe_body", "add_tire", "add_rigid_surface", "add_pavement")
_INTERACTION_CALLS = ("add_contact", "add_plane", "add_box", "add_container",
                      "add_symmetry_plane")


class Scene:
    """Builder of a Simulation.  Takes the Simulation constructor's keyword
    arguments (gravity, dt_scale, fixed_dt, multi_rate, max_ratio, dim); every
    ``add_*`` method of Simulation is available and is replayed at finalize()."""

    def __init__(self, **simulation_options):
        self.options = dict(simulation_options)
        self._calls: list[tuple[str, tuple, dict]] = []
        self._finalized = False

    def __getattr__(self, name):
        if name in _BODY_CALLS or name in _INTERACTION_CALLS or name == "force_ratio":
            def record(*args, **kw):
                if self._finalized:
                    raise InputError("the scene is finalized; change the Simulation instead")
                self._calls.append((name, args, kw))
                return self
            record.__doc__ = getattr(Simulation, name).__doc__
            return record
        raise AttributeError(name)

    def finalize(self) -> Simulation:
        """Build the bodies, then the interactions, and return the Simulation."""
        dims = {getattr(a[0], "dim", None) for n, a, _ in self._calls if n == "add_snow" and a}
        dims.discard(None)
        opts = dict(self.options)
        if dims and "dim" not in opts:
            opts["dim"] = dims.pop()
        sim = Simulation(**opts)
        order = ([c for c in self._calls if c[0] in _BODY_CALLS]
                 + [c for c in self._calls if c[0] not in _BODY_CALLS])
        for name, args, kw in order:
            getattr(sim, name)(*args, **kw)
        self._finalized = True
        return sim
