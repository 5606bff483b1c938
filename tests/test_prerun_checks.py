"""Divergence causes caught before the run, and named after it (issue 12).

Before the run: a step factor above its stable limit (SPH cfl * dt_scale >
SPH_COURANT_LIMIT, FE dt_safety * dt_scale > FE_STEP_LIMIT), walls overlapping
the particles, a plane every particle lies behind.  After a divergence the
DivergenceError keeps the core's where-and-when and adds the likely cause:
time step, contact or material.  Small 64-125 particle beds; < 5 s."""
import warnings

import numpy as np
import pytest

import snowtire as st
from snowtire import fem
from snowtire.simulation import FE_STEP_LIMIT, SPH_COURANT_LIMIT

ELASTIC = st.ElasticMaterial(400.0, 2e6, 0.25)
CUBE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float) * 0.01


def bed(cfl=0.2, size=0.05, velocity=(0, 0, 0), material=ELASTIC):
    b = st.SnowBed(dim=3, settings=st.SPHSettings(cfl=cfl))
    b.add_block(material, (0, 0, 0), (size,) * 3, 0.01, velocity=velocity)
    return b


def block():
    return fem.FEBody(CUBE, np.arange(8)[None, :], [0], [fem.YeohMaterial.preset("tread")])


# ------------------------------------------------------------- before the run
def test_courant_limit_is_on_the_product():
    assert SPH_COURANT_LIMIT == 0.3 and FE_STEP_LIMIT == 1.0
    with pytest.raises(st.InputError, match=r"dt_scale=50.0 .*cfl=0.2 .*limit 0.3"):
        st.Simulation(bed(), dt_scale=50)
    # dt_scale > 1 is fine where the Courant factor leaves room: 0.1 x 2.5 = 0.25
    small = st.Simulation(bed(cfl=0.1), dt_scale=2.5)
    ref = st.Simulation(bed(cfl=0.1))
    assert small.stable_dt() == pytest.approx(2.5 * ref.stable_dt())
    with pytest.raises(st.InputError, match="dt_scale=3.5"):
        st.Simulation(bed(cfl=0.1), dt_scale=3.5)
    # fixed_dt bypasses dt_scale: no check, but the two together are refused
    with pytest.raises(st.InputError, match="no effect with fixed_dt"):
        st.Simulation(bed(), dt_scale=2.0, fixed_dt=1e-6)


def test_fe_step_limit():
    sim = st.Simulation(dim=3, gravity=(0, 0, 0), dt_scale=1.1)   # 0.9 x 1.1 = 0.99
    sim.add_fe_body(block(), "a")
    with pytest.raises(st.InputError, match=r"dt_scale=1.2 .*dt_safety=0.9"):
        st.Simulation(dim=3, dt_scale=1.2).add_fe_body(block(), "b")


def test_walls_overlapping_the_bed_are_refused():
    sim = st.Simulation(bed())
    with pytest.raises(st.InputError, match=r"overlap at the start: .* inside box 'plate'"):
        sim.add_box((0.02, 0.02, 0.03), (0.03, 0.03, 0.1), name="plate")
    with pytest.raises(st.InputError, match=r"overlap at the start: .* behind plane 'cut'"):
        sim.add_plane((0, 0, 0.02), (0, 0, 1), name="cut")
    with pytest.raises(st.InputError, match=r"every point of 'snow' .*normal \[0.0, 0.0, -1.0\]"):
        sim.add_plane((0, 0, 0), (0, 0, -1), name="floor")
    with pytest.raises(st.InputError, match="'wall_xmax'"):
        sim.add_container((0, 0, 0), (0.04, 0.05, 0.05))
    assert not sim.walls                       # nothing half-built
    # touching is not overlapping: the demo's plate sits on the surface
    sim.add_box((0.02, 0.02, 0.05), (0.03, 0.03, 0.07), name="plate")
    sim.add_container((0, 0, 0), (0.05, 0.05, 0.05), floor_friction=0.6, symmetry=True)
    sim.advance(steps=3)


# -------------------------------------------------------- after a divergence
def _diverge(sim, steps=3000):
    with pytest.raises(st.DivergenceError) as info:
        sim.advance(steps=steps)
    return str(info.value)


def test_time_step_cause_fixed_dt(tmp_path):
    sim = st.Simulation(bed(), gravity=(0, 0, -9.81))
    sim.add_plane((0, 0, 0), (0, 0, 1), name="floor")
    hist = st.HistoryWriter(tmp_path / "h.h5", sim)
    sim.add_output(hist, every=1e-4)
    sim.advance(steps=20)
    # a fixed step below the stable limit passes silently ...
    sim.stepper.fixed_dt = 0.5 * sim.stable_dt()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.advance(steps=5)
    # ... one above it is announced before the run diverges
    sim.stepper.fixed_dt = 50 * sim.stable_dt()
    with pytest.warns(UserWarning, match=r"fixed_dt=.* 'snow' .* times its stable limit"):
        msg = _diverge(sim)
    assert "t = " in msg and "particle id" in msg           # the core's where and when
    assert "likely cause: time step: fixed_dt=" in msg and "'snow'" in msg
    arrays, units, _ = st.read_history(tmp_path / "h.h5")  # output stays readable
    assert len(arrays["time"]) >= 1 and units["time"] == "s"


def test_time_step_cause_dt_scale_set_on_the_stepper():
    sim = st.Simulation(bed(), gravity=(0, 0, -9.81))
    sim.add_plane((0, 0, 0), (0, 0, 1), name="floor")
    sim.advance(steps=20)
    sim.stepper.dt_scale = 50.0
    assert "likely cause: time step: dt_scale=50.0" in _diverge(sim)


def test_contact_cause_impact_on_a_wall():
    sim = st.Simulation(bed(size=0.04, velocity=(0, 0, -200.0), material=st.SnowMaterial()))
    sim.add_plane((0, 0, 0), (0, 0, 1), name="floor")
    msg = _diverge(sim)
    assert "likely cause: contact: particle id" in msg and "plane 'floor'" in msg


def test_material_cause_away_from_walls():
    sim = st.Simulation(bed(size=0.04, material=st.SnowMaterial()), gravity=(0, 0, 0))
    i = int(np.flatnonzero(sim.snow.id == 30)[0])
    sim.snow.velocities[i] = (0.0, 0.0, 5000.0)   # far beyond 10 c: diverged
    msg = _diverge(sim)
    assert "particle id 30" in msg
    assert "likely cause: material: particle id 30 (material 0: SnowMaterial)" in msg
