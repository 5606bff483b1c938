"""The reduced tire of ``snowtire drive`` is a sound tire (docs/theory.md section 27).

The drive runs the 600-12 with 17 mm radial lugs at resolution 0.5 (3,210
hexes), 250 kPa, mass scaling to 2 us, at a wheel load of 4535 N.  A coarse
mesh can buckle: the 175/65R14 at resolution 0.5 and 260 kPa loses 272 N at
20.9 mm of deflection.  One radial rig run (flat rigid plate, the rig's
defaults: FESettings(mass_scaling_dt=2e-6), damping 250 1/s) checks that the
drive tire's load-deflection curve rises monotonically to 1.5x its deflection
at the wheel load, and that this deflection is plausible for the size.

The run: 30 mm stroke at 0.4 m/s (the rig default is 0.1 m/s).  Measured on
the same mesh to 45 mm: 0.2 vs 0.1 m/s differ by <= 1.1 % beyond 5 mm, 0.4 vs
0.1 m/s by <= 1.9 % (deflection at 4535 N 17.99 vs 17.90 mm); all three
curves are monotonic.  Wall time: see docs/theory.md section 27 (budget 90 s
on 2 cores).
"""
import numpy as np
import pytest

from snowtire.tire import TIRE_600_12, build_tire_mesh, paper_tread
from snowtire.tire.rigs import radial_stiffness

#: the drive's wheel load (N), paper section 4.2 (SPEC.md studies)
WHEEL_LOAD = 4535.0
#: the drive's inflation pressure (Pa)
PRESSURE = 250e3
#: the drive's mesh resolution (3,210 hexes)
RESOLUTION = 0.5
#: a dip is a force below the running maximum of the curve by more than this
#: fraction of it.  The curve's noise: the rim and plate forces of one sample
#: differ by a median 0.3 % (<= 1.1 %) above 2 kN at 0.1 m/s, and the 0.1 and
#: 0.2 m/s curves by <= 1.1 %; the measured curves have no dip at all (every
#: 1 mm sample gains >= 68 N).  The 175/65R14 buckle this guards against loses
#: 272 N; the allowance is 97 N even at 19.4 kN, the largest force to 45 mm.
DIP_TOLERANCE = 0.005


def rhyne_stiffness(pressure, section_width, outer_diameter):
    """Vertical stiffness (N/m) of a belted radial tire by Rhyne's formula
    (T. B. Rhyne, "Development of a vertical stiffness relationship for
    belted radial tires", Tire Science and Technology 33(3), 136-155, 2005;
    as quoted in /work/shared/VALIDATION.md B5): K = 0.00028 p sqrt(SW OD)
    + 3.45 kgf/mm, p in kPa, SW and OD in mm."""
    k_kgf_mm = 0.00028 * (pressure / 1e3) * np.sqrt(section_width * 1e3 * outer_diameter * 1e3)
    return (k_kgf_mm + 3.45) * 9.80665 * 1e3


@pytest.fixture(scope="module")
def drive_tire_curve():
    """Radial curve of the drive tire at 250 kPa, 30 mm at 0.4 m/s, 1 mm samples."""
    mesh = build_tire_mesh(TIRE_600_12, paper_tread("radial", 0.017), resolution=RESOLUTION)
    assert len(mesh.hexes) == 3210
    return radial_stiffness(mesh, pressure=PRESSURE, deflection=0.030, speed=0.4,
                            n_samples=30)


def deflection_at(res, force):
    assert res.force.max() > force
    return float(np.interp(force, res.force, res.displacement))


def test_force_rises_monotonically_to_1_5x_the_drive_deflection(drive_tire_curve):
    """No dip beyond DIP_TOLERANCE up to 1.5x the deflection at the wheel load,
    and no plateau: a sound inflated tire's curve is linear to progressive, so
    F(1.5 d) >= 1.5 F(d) (measured: 2.2x)."""
    r = drive_tire_curve
    d_max = 1.5 * deflection_at(r, WHEEL_LOAD)
    assert r.displacement[-1] >= d_max
    upto = r.displacement <= d_max + 1e-3          # and the first sample past it
    f = r.force[upto]
    peak = np.maximum.accumulate(f)
    dips = f < peak - DIP_TOLERANCE * np.abs(peak)
    assert not dips.any(), (
        f"force dips below its running maximum at {r.displacement[upto][dips] * 1e3} mm "
        f"(by {(peak - f)[dips]} N)")
    assert r.force_at(d_max) >= 1.5 * WHEEL_LOAD
    # quasi-static and balanced: the plate force follows the rim force
    loaded = r.force > 0.25 * WHEEL_LOAD
    rel = (r.plate_force[loaded] - r.force[loaded]) / r.force[loaded]
    assert abs(np.median(rel)) < 0.03


def test_deflection_at_wheel_load_near_rhyne_estimate(drive_tire_curve):
    """The secant stiffness at 4535 N lies in the band VALIDATION B5 accepts
    around Rhyne's estimate for the 175/65R14 (150-300 N/mm around 227 N/mm:
    0.66-1.32x), applied to the 600-12 at 250 kPa (SW 150 mm, OD 600 mm over
    the lugs): 240 N/mm, deflection 18.9 mm, band 14.3-28.7 mm.  Rhyne's fit
    is for belted radials without deep lugs; the lugs' own compression on a
    rigid road adds compliance, and the 600-12's construction is partly
    invented (TIRE_GEOMETRY.md), hence the wide band.  No measured 6.00-12
    stiffness was found; the TMeasy rule needs a rated load, which the
    600-12 does not have.  Measured: 17.99 mm (252 N/mm)."""
    r = drive_tire_curve
    k_ref = rhyne_stiffness(PRESSURE, TIRE_600_12.section_width, TIRE_600_12.outer_diameter)
    assert k_ref == pytest.approx(239.8e3, rel=1e-3)
    k = WHEEL_LOAD / deflection_at(r, WHEEL_LOAD)
    assert 0.66 * k_ref <= k <= 1.32 * k_ref
