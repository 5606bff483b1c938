"""snowtire: a tire driving on snow — SPH snow, explicit FE tire, friction contact.

SI units everywhere (m, kg, s, N, Pa); stresses tension-positive inside.
"""
from . import _core, fem, material_point, pavement, tire
from ._core import DivergenceError
from ._validate import InputError
from .calibration.diagnosis import diagnose
from .handles import BodyHandle, ContactHandle, Wall
from .io import HistoryWriter, ParticleSeriesWriter, read_history
from .materials import ElasticMaterial, SnowMaterial, densifying_snow
from .scene import Scene
from .simulation import Simulation
from .sph import (
    SnowBed,
    SPHSettings,
    kernel_dwdr,
    kernel_value,
    lattice,
    lattice_spacings,
    road_bed,
)
from .views import FEView, RigidView, SnowView

__version__ = "0.1.0"


def set_threads(n: int) -> None:
    """Number of OpenMP threads the C++ core uses: a whole number in [1, 1024]."""
    from ._validate import integer
    _core.set_threads(integer("n", n, minimum=1, maximum=1024))


__all__ = [
    "DivergenceError", "InputError", "SnowMaterial", "ElasticMaterial", "densifying_snow",
    "SnowBed", "SPHSettings",
    "Simulation", "Scene", "SnowView", "FEView", "RigidView", "Wall", "BodyHandle",
    "ContactHandle", "pavement", "HistoryWriter", "ParticleSeriesWriter", "read_history",
    "kernel_value", "kernel_dwdr", "lattice", "lattice_spacings", "road_bed", "material_point",
    "tire", "fem", "set_threads", "diagnose", "__version__",
]
