"""Constitutive material-point driver: the C++ constitutive code (the same
update the SPH step calls) along lab-style paths.

Inside: tension positive, logarithmic strain increments.  Outputs here are
lab-style, compression positive: axial/lateral stress, deviator
q = sigma_a - sigma_r, axial and volumetric strains, both logarithmic and
engineering (dL/L0, dV/V0).  Axis 2 (z) is the specimen axis.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import (
    InputError,
    _show,
    choice,
    finite_array,
    in_range,
    integer,
    non_negative,
    positive,
)

STRAIN, STRESS = 0, 1


@dataclass
class PathResult:
    """Result of a material-point path (arrays of shape (n+1,) unless noted).

    stress: (n+1, 6) Voigt stress, Pa, tension positive (raw).
    strain: (n+1, 6) logarithmic strain, extension positive (tensor shear).
    eps_p: equivalent plastic strain.
    iterations: (n,) Newton iterations per increment.
    """

    stress: np.ndarray
    strain: np.ndarray
    eps_p: np.ndarray
    iterations: np.ndarray
    plastic: np.ndarray
    internal: np.ndarray
    #: row from which the strain outputs below are measured (lab practice: the
    #: start of shearing, after consolidation); raw `strain` is from row 0
    reference_row: int = 0

    def __post_init__(self):
        self.stress = finite_array("stress", self.stress, shape=(None, 6), unit="Pa")
        rows = self.stress.shape[0]
        if rows < 1:
            raise InputError("stress must have at least one row (the initial state), got "
                             f"shape {self.stress.shape}")
        self.strain = finite_array("strain", self.strain, shape=(rows, 6))
        self.eps_p = finite_array("eps_p", self.eps_p, shape=(rows,))
        self.internal = finite_array("internal", self.internal, shape=(rows, None))
        for name in ("iterations", "plastic"):
            a = np.asarray(getattr(self, name))
            if a.dtype.kind not in "iub" or a.shape != (rows - 1,):
                raise InputError(f"{name} must be an integer array of shape ({rows - 1},) "
                                 f"(one per increment), got {_show(getattr(self, name))}")
            setattr(self, name, a)
        self.reference_row = integer("reference_row", self.reference_row, 0, rows - 1)

    def _eps(self) -> np.ndarray:
        return self.strain - self.strain[self.reference_row]

    # lab-style (compression positive) views, axis z
    @property
    def axial_stress(self) -> np.ndarray:
        """sigma_a (Pa), compression positive."""
        return -self.stress[:, 2]

    @property
    def radial_stress(self) -> np.ndarray:
        """sigma_r (Pa), compression positive (mean of xx and yy)."""
        return -0.5 * (self.stress[:, 0] + self.stress[:, 1])

    @property
    def deviator(self) -> np.ndarray:
        """q = sigma_a - sigma_r (Pa), compression positive."""
        return self.axial_stress - self.radial_stress

    @property
    def mean_stress(self) -> np.ndarray:
        """p = -tr(sigma)/3 (Pa), compression positive."""
        return -self.stress[:, :3].sum(axis=1) / 3.0

    @property
    def axial_strain_log(self) -> np.ndarray:
        """-ln(L/L0) (-), compression positive."""
        return -self._eps()[:, 2]

    @property
    def axial_strain(self) -> np.ndarray:
        """Engineering axial strain -(L - L0)/L0 (-), compression positive."""
        return -np.expm1(self._eps()[:, 2])

    @property
    def volumetric_strain_log(self) -> np.ndarray:
        """-ln(V/V0) (-), compression positive."""
        return -self._eps()[:, :3].sum(axis=1)

    @property
    def volumetric_strain(self) -> np.ndarray:
        """Engineering -(V - V0)/V0 (-), compression positive."""
        return -np.expm1(self._eps()[:, :3].sum(axis=1))


#: increments per path: a row stores about 30 doubles, so 1e6 rows are ~0.25 GB
MAX_INCREMENTS = 1_000_000
#: largest stress a lab path takes (Pa): 10 GPa, far above any snow or soil test;
#: beyond it the strains of the path lose their precision
MAX_STRESS = 1.0e10


def _count(name: str, value) -> int:
    return integer(name, value, minimum=1, maximum=MAX_INCREMENTS)


def _stress(name: str, value) -> float:
    return in_range(name, value, 0.0, MAX_STRESS, "Pa")


def _model(material, dim: int = 3) -> _core.ConstitutiveModel:
    """The C++ model of a material (SnowMaterial, ElasticMaterial, or a model itself)."""
    if isinstance(material, _core.ConstitutiveModel):
        return material
    make = getattr(material, "model", None)
    if callable(make) and not isinstance(material, (str, bytes, type)):
        m = make(dim)
        if isinstance(m, _core.ConstitutiveModel):
            return m
    raise InputError("material must be a SnowMaterial, ElasticMaterial or "
                     f"_core.ConstitutiveModel, got {_show(material)}")


#: mode names; "0" / "1" too, as numpy turns a list mixing 0 and "stress" into strings
_MODE_NAMES = {"strain": STRAIN, "stress": STRESS, "0": STRAIN, "1": STRESS}


def _modes(mode, n: int) -> np.ndarray:
    """(n, 6) int32 modes from 0/1 (or STRAIN/STRESS) or the strings 'strain'/'stress'."""
    try:
        m = np.asarray(mode)
    except Exception:  # noqa: BLE001 - ragged nesting etc.
        m = np.asarray(None)
    if m.dtype.kind in "USO":
        if m.shape != (n, 6):
            raise InputError(f"mode must be an ({n}, 6) array of 0 / 'strain' and 1 / 'stress', "
                             f"got {_show(mode) if m.ndim == 0 else f'shape {m.shape}'}")
        out = np.empty((n, 6), np.int32)
        for idx, v in np.ndenumerate(m):
            if isinstance(v, str):
                v = str(v)
                if v.lower() in _MODE_NAMES:
                    out[idx] = _MODE_NAMES[v.lower()]
                    continue
            elif not isinstance(v, (bool, np.bool_)) and v in (STRAIN, STRESS):
                out[idx] = int(v)
                continue
            raise InputError("mode entries must be 0 or 'strain' (STRAIN), 1 or 'stress' "
                             f"(STRESS), got {v!r} at index {idx}")
        return out
    if m.dtype.kind == "b":
        m = m.astype(np.int32)
    mf = finite_array("mode", m if m.dtype.kind in "iuf" else mode, shape=(n, 6))
    bad = ~np.isin(mf, (STRAIN, STRESS))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InputError("mode entries must be 0 or 'strain' (STRAIN), 1 or 'stress' (STRESS), "
                         f"got {mf[idx]:g} at index {idx}")
    return np.ascontiguousarray(mf, dtype=np.int32)


def _density(material) -> float:
    return float(getattr(material, "density", 0.0))


def run_path(material, dL, mode, target, *, sigma0=None, density: float | None = None,
             dt: float = 1.0, strain_rate: float | None = None,
             temperature: float | None = None) -> PathResult:
    """General mixed stress/strain control.

    Args:
        material: SnowMaterial / ElasticMaterial, or a _core.ConstitutiveModel.
        dL: (n, 3, 3) or (n, 9) velocity-gradient increments L dt (-): the symmetric
            part is the prescribed strain increment where mode == STRAIN; the skew
            part is the spin (always prescribed).
        mode: (n, 6) per Voigt component (xx, yy, zz, xy, yz, zx): STRAIN (0) or STRESS (1),
            or the strings "strain" / "stress".
        target: (n, 6) stress (Pa, tension positive) at the end of each increment
            where mode == STRESS.
        sigma0: (6,) initial stress (Pa, tension positive), default zero (also for a
            cohesionless material: the driver handles the cone apex).
        density: kg/m^3 (>= 0) passed to density-dependent models; default the
            material's density (0 for a bare ConstitutiveModel).
        dt: time per increment (s, > 0), for rate-dependent models.
        strain_rate: the lab's nominal equivalent strain rate (1/s, > 0) that
            rate terms read; None: unknown (their reference rate).
        temperature: deg C that temperature terms read; None: the material's
            ``temperature`` if it has one, else unknown (their reference).

    Raises InputError for a bad input (naming the field and the value), and
    RuntimeError where the driver does not converge (a stress target the
    model cannot reach, e.g. outside the yield surface).
    """
    model = _model(material)
    dL = finite_array("dL", dL)
    if not (dL.ndim == 2 and dL.shape[1] == 9) and not (dL.ndim == 3 and dL.shape[1:] == (3, 3)):
        raise InputError(f"dL must have shape (n, 9) or (n, 3, 3), got shape {dL.shape}")
    dL = np.ascontiguousarray(dL.reshape(-1, 9))
    n = dL.shape[0]
    mode = _modes(mode, n)
    target = np.ascontiguousarray(finite_array("target", target, shape=(n, 6), unit="Pa"))
    s0 = np.zeros(6) if sigma0 is None else finite_array("sigma0", sigma0, shape=(6,),
                                                         unit="Pa")
    rho = _density(material) if density is None else non_negative("density", density, "kg/m^3")
    dt = positive("dt", dt, "s")
    rate = -1.0 if strain_rate is None else positive("strain_rate", strain_rate, "1/s")
    if temperature is None:
        temperature = getattr(material, "temperature", None)
    temp = math.nan if temperature is None else in_range("temperature", temperature, -90.0,
                                                          0.0, "deg C")
    out = _core.run_material_point(model, s0, dL, mode, target, rho, dt, strain_rate=rate,
                                   temperature=temp)
    return PathResult(out["stress"], out["strain"], out["eps_p"], out["iterations"],
                      out["plastic"], out["internal"])


def _consolidate(sigma_c: float, n: int):
    """Isotropic consolidation to -sigma_c (tension positive), stress-controlled."""
    dL = np.zeros((n, 9))
    mode = np.ones((n, 6), np.int32)
    target = np.zeros((n, 6))
    ramp = np.linspace(0.0, 1.0, n + 1)[1:]
    target[:, :3] = -sigma_c * ramp[:, None]
    return dL, mode, target


def triaxial(material, confining_pressure: float, axial_strain: float, n_points: int = 100,
             *, kind: str = "compression", consolidation_points: int = 5) -> PathResult:
    """Drained triaxial test after isotropic consolidation.

    Args:
        confining_pressure: sigma_3 (Pa), compression positive, >= 0.
        axial_strain: final engineering axial strain (-), > 0: shortening for
            "compression", lengthening for "extension".
        n_points: axial-strain increments (uniform in engineering strain).
        kind: "compression" or "extension".
    Returns:
        PathResult; rows 0..consolidation_points are the consolidation stage, and
        the strain outputs are measured from the consolidated state.
    """
    model = _model(material)
    sc = _stress("confining_pressure", confining_pressure)
    axial_strain = positive("axial_strain", axial_strain)
    n_points = _count("n_points", n_points)
    choice("kind", kind, ("compression", "extension"))
    if kind == "compression" and axial_strain >= 1.0:
        raise InputError(f"axial_strain must be < 1 in compression, got {axial_strain!r}")
    nc = _count("consolidation_points", consolidation_points)
    dL0, m0, t0 = _consolidate(sc, nc)
    e = np.linspace(0.0, axial_strain, n_points + 1)
    sign = -1.0 if kind == "compression" else 1.0
    dez = np.diff(np.log1p(sign * e))          # log strain increments along z
    dL1 = np.zeros((n_points, 9))
    dL1[:, 8] = dez
    m1 = np.zeros((n_points, 6), np.int32)
    m1[:, 0] = m1[:, 1] = STRESS               # lateral stresses held
    t1 = np.zeros((n_points, 6))
    t1[:, 0] = t1[:, 1] = -sc
    r = run_path(model, np.vstack([dL0, dL1]), np.vstack([m0, m1]), np.vstack([t0, t1]),
                 density=_density(material))
    r.reference_row = nc
    return r


def oedometer(material, axial_strain: float, n_points: int = 100) -> PathResult:
    """Confined compression: lateral strains zero, axial engineering strain to `axial_strain`."""
    model = _model(material)
    axial_strain = positive("axial_strain", axial_strain)
    n_points = _count("n_points", n_points)
    if axial_strain >= 1.0:
        raise InputError(f"axial_strain must be < 1, got {axial_strain!r}")
    e = np.linspace(0.0, axial_strain, n_points + 1)
    dL = np.zeros((n_points, 9))
    dL[:, 8] = np.diff(np.log1p(-e))
    return run_path(model, dL, np.zeros((n_points, 6), np.int32), np.zeros((n_points, 6)),
                    density=_density(material))


def simple_shear(material, normal_stress: float, shear_strain: float, n_points: int = 100,
                 *, consolidation_points: int = 5) -> PathResult:
    """Simple shear at constant normal stress.

    Shear in x on planes normal to z: v_x = gamma_dot z, so L_xz = d(gamma); the
    normal stress sigma_zz = -normal_stress is held, x and y strains are zero.
    The spin of simple shear co-rotates the stress (Jaumann).

    Args:
        normal_stress: Pa, compression positive.
        shear_strain: final engineering shear strain gamma (-).
    """
    model = _model(material)
    sn = _stress("normal_stress", normal_stress)
    shear_strain = positive("shear_strain", shear_strain)
    n_points = _count("n_points", n_points)
    nc = _count("consolidation_points", consolidation_points)
    # 1D consolidation under the normal stress (oedometric), then shear
    dL0 = np.zeros((nc, 9))
    m0 = np.zeros((nc, 6), np.int32)
    m0[:, 2] = STRESS
    t0 = np.zeros((nc, 6))
    t0[:, 2] = -sn * np.linspace(0, 1, nc + 1)[1:]
    dL1 = np.zeros((n_points, 9))
    dL1[:, 2] = shear_strain / n_points          # L_xz
    m1 = np.zeros((n_points, 6), np.int32)
    m1[:, 2] = STRESS
    t1 = np.zeros((n_points, 6))
    t1[:, 2] = -sn
    r = run_path(model, np.vstack([dL0, dL1]), np.vstack([m0, m1]), np.vstack([t0, t1]),
                 density=_density(material))
    r.reference_row = nc
    return r
