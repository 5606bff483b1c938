"""The FE tire's mesh: construction data, 2D section, revolved hex mesh, quality, export.

>>> from snowtire.tire import TIRE_600_12, paper_tread, build_tire_mesh
>>> mesh = build_tire_mesh(TIRE_600_12, paper_tread("radial", 0.017))
"""
from .export import surface_to_meshio, to_meshio, write_vtu
from .fe_model import TIRE_ROAD_MU_KINETIC, TIRE_ROAD_MU_STATIC, FETire
from .geometry import (
    PAPER_TREAD_HEIGHTS,
    TIRE_175_65R14,
    TIRE_600_12,
    TIRES,
    TREAD_KINDS,
    TREAD_POLISHED,
    TireConstruction,
    TreadPattern,
    paper_tread,
)
from .mesh import (
    DEFAULT_ELEMENT_SIZE,
    TireMesh,
    boundary_faces,
    build_tire_mesh,
    cylindrical_frame,
    face_normals,
    lug_centreline,
)
from .quality import MeshQuality, aspect_ratios, check_mesh_quality, scaled_jacobians
from .section import CORD_REGIONS, REGION_MATERIAL, OuterProfile, Region, Section, build_section

__all__ = [
    "TireConstruction", "TreadPattern", "TIRE_175_65R14", "TIRE_600_12", "TIRES",
    "TREAD_KINDS", "TREAD_POLISHED", "PAPER_TREAD_HEIGHTS", "paper_tread",
    "Region", "REGION_MATERIAL", "CORD_REGIONS", "Section", "OuterProfile", "build_section",
    "TireMesh", "build_tire_mesh", "DEFAULT_ELEMENT_SIZE", "boundary_faces", "face_normals",
    "cylindrical_frame", "lug_centreline",
    "MeshQuality", "check_mesh_quality", "scaled_jacobians", "aspect_ratios",
    "to_meshio", "surface_to_meshio", "write_vtu",
    "FETire", "TIRE_ROAD_MU_STATIC", "TIRE_ROAD_MU_KINETIC",
]
