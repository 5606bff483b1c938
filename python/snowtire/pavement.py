"""The pavement under the snow: rigid by default, an elastic FE slab as an option.

Material presets (isotropic linear elastic, small strain; written as an
orthotropic Saint Venant-Kirchhoff material with equal axes):

* ``ASPHALT``: hot-mix asphalt near 0 C, E = 10 GPa, nu = 0.35, rho = 2350 kg/m^3.
  HMA moduli run from about 1 GPa (hot) to 14 GPa (cold); pavement design
  guides (e.g. Huang, *Pavement Analysis and Design*, 2nd ed., 2004, ch. 7) give
  nu = 0.35 and 2300-2400 kg/m^3.  Winter temperatures sit at the stiff end.
* ``CONCRETE``: C30/37 concrete, E = 33 GPa (Eurocode 2, EN 1992-1-1, Table 3.1:
  E_cm), nu = 0.2 (EN 1992-1-1, 3.1.3), rho = 2400 kg/m^3.

The paper models the road as rigid; an elastic slab changes the snow results
only through its deflection, which is micrometres under a tire (measure it
with ``max displacement`` of the slab's view).
"""
from __future__ import annotations

import numpy as np

from ._validate import InputError, positive
from .fem import FEBody, FESettings, OrthotropicMaterial
from .meshing import box_mesh


def isotropic(E: float, nu: float, density: float, name: str) -> OrthotropicMaterial:
    """An isotropic elastic material (Pa, -, kg/m^3) as an orthotropic one."""
    G = E / (2.0 * (1.0 + nu))
    return OrthotropicMaterial(E, E, E, nu, nu, nu, G, G, G, density, name)


ASPHALT = isotropic(10.0e9, 0.35, 2350.0, "asphalt")
CONCRETE = isotropic(33.0e9, 0.20, 2400.0, "concrete")


def _divisions(length: float, size: float) -> int:
    return max(1, int(round(length / size)))


def top_surface(lower, upper, segment_size: float):
    """Nodes (N, 3) and quads (F, 4) of the top face z = upper[2] of the box,
    normal +z, about ``segment_size`` (m) each."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if not np.all(hi[:2] > lo[:2]):
        raise InputError(f"pavement upper {hi.tolist()} must exceed lower {lo.tolist()} in x and y")
    nx, ny = _divisions(hi[0] - lo[0], segment_size), _divisions(hi[1] - lo[1], segment_size)
    xs, ys = np.linspace(lo[0], hi[0], nx + 1), np.linspace(lo[1], hi[1], ny + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, hi[2])])
    idx = np.arange(X.size).reshape(nx + 1, ny + 1)
    q = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(),
                         idx[:-1, 1:].ravel()])
    return nodes, q


def elastic_slab(lower, upper, material, segment_size: float, layers: int) -> FEBody:
    """FE hex slab filling [lower, upper] (m), ``layers`` elements thick, bottom fixed."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if not np.all(hi > lo):
        raise InputError(f"pavement upper {hi.tolist()} must exceed lower {lo.tolist()}")
    positive("segment_size", segment_size, "m")
    if layers < 1:
        raise InputError(f"layers must be >= 1, got {layers}")
    n = [_divisions(hi[0] - lo[0], segment_size), _divisions(hi[1] - lo[1], segment_size), layers]
    nodes, hexes, idx = box_mesh(lo, hi, n)
    body = FEBody(nodes, hexes, np.zeros(len(hexes), dtype=np.int64), [material],
                  settings=FESettings())
    body.prescribe(idx[:, :, 0].ravel(), (0.0, 0.0, 0.0))
    return body


def top_faces(body: FEBody, z_top: float) -> np.ndarray:
    """(F, 4) boundary faces of the slab lying on z = z_top (outward: +z)."""
    faces = body.boundary_faces()
    z = np.asarray(body.core.x0)[faces][:, :, 2]
    return faces[np.all(np.abs(z - z_top) < 1e-9 * max(1.0, abs(z_top)), axis=1)]
