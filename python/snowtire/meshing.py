"""Structured hexahedral meshes for FE bodies (blocks, slabs, test specimens)."""
from __future__ import annotations

import numpy as np

from ._validate import InputError


def box_mesh(lower, upper, divisions, axes=None):
    """8-node hexahedra (VTK order, positive Jacobian) filling [lower, upper] (m).

    Args:
        lower, upper: (3,) corners (m).
        divisions: (3,) elements along x, y, z.
        axes: optional list of three 1D arrays of node coordinates (m) that
            replace the uniform spacing (graded meshes); their ends must be the
            box's.
    Returns:
        nodes (N, 3) m, hexes (E, 8) node ids, and index (nx+1, ny+1, nz+1) of
        the node id at each lattice point.
    """
    lo, hi = np.asarray(lower, float).reshape(3), np.asarray(upper, float).reshape(3)
    if not np.all(hi > lo):
        raise InputError(f"upper {hi.tolist()} must exceed lower {lo.tolist()} in every axis")
    n = [int(k) for k in np.asarray(divisions).reshape(3)]
    if min(n) < 1:
        raise InputError(f"divisions must be >= 1 along every axis, got {n}")
    if axes is None:
        axes = [np.linspace(lo[d], hi[d], n[d] + 1) for d in range(3)]
    axes = [np.asarray(a, float) for a in axes]
    for d, a in enumerate(axes):
        if a.shape != (n[d] + 1,) or np.any(np.diff(a) <= 0.0):
            raise InputError(f"axes[{d}] must hold {n[d] + 1} increasing coordinates")
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(X.size).reshape(n[0] + 1, n[1] + 1, n[2] + 1)
    c = [idx[:-1, :-1, :-1], idx[1:, :-1, :-1], idx[1:, 1:, :-1], idx[:-1, 1:, :-1],
         idx[:-1, :-1, 1:], idx[1:, :-1, 1:], idx[1:, 1:, 1:], idx[:-1, 1:, 1:]]
    hexes = np.column_stack([a.ravel() for a in c])
    return nodes, hexes, idx
