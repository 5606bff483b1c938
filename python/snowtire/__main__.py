"""Command line: ``snowtire drive`` (the main job) drives the 600-12 tire over
a snow bed on built-in defaults (a reduced version of paper section 4), prints
steady traction, sinkage and adhesion coefficient with units, and writes the
results file and a ParaView series.  ``snowtire demo`` presses a rigid plate
into a snow bed; ``snowtire rig`` runs the radial stiffness rig of the
175/65R14 (paper Fig. 5) and writes the force-deflection curve.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from ._validate import InputError, allocation


class _OptionError(InputError):
    """A bad command line: argparse's message, and the (sub)parser it came from."""

    def __init__(self, parser, message: str):
        super().__init__(message)
        self.parser = parser


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise _OptionError (main prints them
    argparse-style, with exit status 2; parse_args lets them through)."""

    def error(self, message):
        raise _OptionError(self, message)


class _Number:
    """argparse type of a numeric option: the value must be a finite number in
    range; the message names the option and the value as written."""

    def __init__(self, option: str, unit: str = "", low: float | None = None,
                 low_open: bool = True, high: float | None = None, high_open: bool = True):
        self.option, self.unit = option, unit
        self.low, self.low_open, self.high, self.high_open = low, low_open, high, high_open
        self.__name__ = option          # argparse names the type in its messages

    def parse(self, text: str) -> float:
        """The option's value; InputError naming the option and the value."""
        u = f" ({self.unit})" if self.unit else ""
        try:
            v = float(text)
        except (TypeError, ValueError):
            raise InputError(f"{self.option} must be a number{u}, got {text!r}") from None
        if not math.isfinite(v):
            raise InputError(f"{self.option} must be a finite number{u}, got {text!r}")
        lo_bad = self.low is not None and (v <= self.low if self.low_open else v < self.low)
        hi_bad = self.high is not None and (v >= self.high if self.high_open else v > self.high)
        if lo_bad or hi_bad:
            if self.high is None:
                want = f"{'>' if self.low_open else '>='} {self.low:g}"
            else:
                want = (f"in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}"
                        f"{')' if self.high_open else ']'}")
            raise InputError(f"{self.option} must be {want}{u}, got {text!r}")
        return v

    def __call__(self, text: str) -> float:
        try:
            return self.parse(text)
        except InputError as e:       # argparse puts "argument --option: " in front
            raise argparse.ArgumentTypeError(str(e)[len(self.option) + 1:]) from None


def _positive(option: str, unit: str = "") -> _Number:
    return _Number(option, unit, low=0.0)


def _non_negative(option: str, unit: str = "") -> _Number:
    return _Number(option, unit, low=0.0, low_open=False)


def demo(out: Path, spacing: float = 0.01, duration: float = 0.06, speed: float = 0.5,
         quiet: bool = False, settings=None, write: bool = True) -> dict:
    """Plate sinkage in a snow bed.

    A 0.30 x 0.30 x 0.10 m bed of default snow (SnowMaterial(): 350 kg/m^3,
    E 5 MPa, phi 22 deg, c 1.5 kPa) between frictionless symmetry-plane walls on a rough floor
    (mu 0.6, paper Table 5 SPH-road); a 0.10 x 0.10 m rigid plate starts on the
    surface and moves down at `speed` m/s.  `settings`: SPHSettings (default
    SPHSettings()); write=False skips the output files.  Returns a dict of final
    figures (SI) and the plate force history ("history": rows of time s,
    sinkage m, force N).
    """
    import numpy as np

    import snowtire as st

    snow = st.SnowMaterial()
    bed = st.SnowBed(dim=3, settings=settings or st.SPHSettings())
    L, H, B = 0.30, 0.10, 0.10
    bed.add_block(snow, (0, 0, 0), (L, L, H), spacing, geostatic_gravity=9.81)
    sim = st.Simulation(bed)
    # frictionless side walls as symmetry planes (exact free-slip walls: the bed
    # stands for a wider one), rough floor (paper Table 5 SPH-road 0.60 / 0.40)
    sim.add_container((0, 0, 0), (L, L, H), floor_friction=0.6, symmetry=True)
    c0 = 0.5 * (L - B)
    # The plate's lower face starts at the snow surface H: the top particles sit
    # spacing/2 below it, at the wall contact distance, so contact starts at t = 0
    # and the plate displacement is the sinkage.
    plate = sim.add_box((c0, c0, H), (c0 + B, c0 + B, H + 0.02), name="plate",
                        velocity=(0, 0, -speed), friction=0.3, friction_kinetic=0.15)
    hist = None
    if write:
        out.mkdir(parents=True, exist_ok=True)
        hist = st.HistoryWriter(out / "demo_history.h5", sim)
        sim.add_output(hist, every=duration / 30)
        sim.add_output(st.ParticleSeriesWriter(out / "particles", prefix="snow"),
                       every=duration / 6)
    if not quiet:
        print(f"snowtire demo: {sim.snow.n} particles, dt = {sim.stable_dt():.3e} s, "
              f"{duration} s of plate sinkage at {speed} m/s")
        print(f"{'time [s]':>10} {'sinkage [mm]':>13} {'plate force [N]':>16} "
              f"{'pressure [kPa]':>15}")
    t0 = time.perf_counter()
    rows = []

    def report(s):
        sink = -plate.displacement[2]
        fz = plate.force[2]          # the snow pushes the plate up: fz > 0
        rows.append((s.time, sink, fz))
        if not quiet and len(rows) % 20 == 0:
            print(f"{s.time:10.4f} {1e3 * sink:13.2f} {fz:16.1f} {fz / B**2 / 1e3:15.2f}")

    sim.advance(duration, record_every=25, callback=report)
    if hist is not None:
        hist.write(sim)
    wall = time.perf_counter() - t0
    sink = -plate.displacement[2]
    fz = float(np.mean([r[2] for r in rows[-10:]]))
    result = {"particles": sim.snow.n, "steps": sim.step_count, "wall_time_s": wall,
              "sinkage_m": sink, "plate_force_N": fz, "plate_pressure_Pa": fz / B**2,
              "max_plastic_strain": float(sim.snow.plastic_strain.max()),
              "history": rows}
    if not quiet and write:
        print(f"done in {wall:.1f} s ({sim.step_count} steps): sinkage {1e3 * sink:.1f} mm, "
              f"plate pressure {fz / B**2 / 1e3:.1f} kPa")
        print(f"results: {out / 'demo_history.h5'} (history, units, config), "
              f"{out / 'particles' / 'snow.pvd'} (ParaView)")
    return result


def rig(out: Path, resolution: float = 0.5, pressure: float = 220e3,
        deflection: float = 0.022, speed: float = 0.2, road: str = "plate") -> dict:
    """Radial stiffness rig of the 175/65R14 (paper Fig. 5): prints the secant
    stiffness at the rated load and writes the curve to ``out/radial_stiffness.csv``
    (deflection m, force N, contact area m^2, mean pressure Pa) and the whole
    record to ``out/radial_stiffness.h5`` (``RigResult.save``: the histories with
    units and the configuration, the format of every run; ``snowtire.read_history``).

    Args: resolution (mesh refinement; 0.5 = 2,170 hexes, ~30 s on 2 cores),
    pressure (Pa), deflection (m), speed (m/s), road ("plate": a rigid plane;
    "surface": a rigid pavement in node-to-surface contact).  Returns the summary dict.
    """
    import numpy as np

    from .tire import TIRE_175_65R14, build_tire_mesh
    from .tire.rigs import radial_stiffness

    mesh = build_tire_mesh(TIRE_175_65R14, resolution=resolution)
    r = radial_stiffness(mesh, pressure, deflection=deflection, speed=speed, road=road)
    rated = TIRE_175_65R14.rated_load * 9.81
    summary = {"elements": mesh.n_elements, "pressure_Pa": pressure, "road": road,
               "rated_load_N": rated, "wall_time_s": r.info["wall_time"],
               "radius_growth": r.info["radius_growth"]}
    if r.force.max() >= rated:
        summary["secant_stiffness_N_per_mm"] = rated / np.interp(rated, r.force,
                                                                 r.displacement) / 1e3
        summary["mean_contact_pressure_kPa"] = np.interp(rated, r.force, r.mean_pressure) / 1e3
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "radial_stiffness.csv",
               np.c_[r.displacement, r.force, r.contact_area, r.mean_pressure], delimiter=",",
               header="deflection_m,force_N,contact_area_m2,mean_pressure_Pa", comments="")
    r.save(out / "radial_stiffness.h5")
    for k, v in summary.items():
        print(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")
    print(f"curve: {out / 'radial_stiffness.csv'}; full record (HDF5, units): "
          f"{out / 'radial_stiffness.h5'}")
    return summary


def drive(args) -> dict:
    """Run ``snowtire drive`` from parsed options; prints the steady figures and
    returns DriveResult.summary()."""
    import math

    from .drive import DriveConfig, run_drive
    from .materials import SnowMaterial, densifying_snow

    slip = None if args.free_rolling else args.slip
    material = densifying_snow(args.final_density) if args.final_density > 0 else SnowMaterial()
    cfg = DriveConfig(material=material, tread=args.tread,
                      tread_height=args.tread_height * 1e-3, load=args.load,
                      pressure=args.pressure * 1e3, depth=args.depth * 1e-3, slip=slip,
                      slip_definition=args.slip_definition, speed=args.speed,
                      resolution=args.resolution, spacing=args.spacing * 1e-3,
                      steady_time=args.duration * 1e-3, radius=args.radius,
                      run_out_time=args.run_out * 1e-3)
    cfg.validate()
    print(f"snowtire drive: 600-12 tire, {cfg.tread} tread {args.tread_height:g} mm, "
          f"{cfg.pressure / 1e3:g} kPa, load {cfg.load:g} N, {cfg.speed:g} m/s, "
          + (f"slip {cfg.slip:g} ({cfg.slip_definition})" if slip is not None else "free rolling")
          + f"; snow {cfg.depth * 1e3:g} mm at {cfg.spacing * 1e3:g} mm spacing"
          + (f", densifying to {args.final_density:g} kg/m^3" if args.final_density > 0 else "")
          + "; " + ("up to " if cfg.run_out_time > 0 else "")
          + f"{cfg.duration * 1e3:g} ms simulated")
    r = run_drive(cfg, out=args.out, quiet=False, progress=not args.no_progress)
    st = r.steady
    info = r.info

    def line(name, key, unit, scale=1.0):
        m = st[key]
        se = "n/a" if math.isnan(m.se) else f"{m.se * scale:.3g}"
        print(f"  {name:<26} {m.mean * scale:10.4g} {unit:<4} (SE {se}, {m.n_batches} batches)")

    w = st["net_traction"].window
    print(f"steady means over {w[0] * 1e3:.1f}-{w[1] * 1e3:.1f} ms "
          "(standard errors from batch means over whole lug passages):")
    line("net traction (drawbar pull)", "net_traction", "N")
    line("gross traction (torque/R)", "gross_traction", "N")
    line("motion resistance", "motion_resistance", "N")
    line("vertical contact force", "vertical_force", "N")
    line("sinkage", "sinkage", "mm", 1e3)
    line("adhesion coefficient mu_L", "adhesion", "-")
    line("rim torque", "rim_torque", "N m")
    if "tractive_efficiency" in st:
        line("tractive efficiency", "tractive_efficiency", "-")
    into = st["contact_power"].mean
    if into > 0:
        shares = ", ".join(f"{name} {st[k].mean / into:.0%}" for name, k in (
            ("friction", "friction_power"), ("snow plastic work", "plastic_power"),
            ("artificial viscosity", "viscous_power"),
            ("contact damping", "contact_damping_power")))
        print(f"  {'power into the ground':<26} {into / 1e3:10.4g} kW   ({shares})")
    pm = r.plastic_map
    if pm and pm["total_power_W"] > 0:
        sh = pm["shares"]
        print(f"  {'where the snow yields':<26} {sh['ahead_of_axle']:10.0%}      ahead of the "
              f"axle, {sh['basal_layer']:.0%} within {pm['basal_layer_height_m'] * 1e3:.3g} mm "
              f"of the pavement, {sh['under_tread']:.0%} under the tread (plastic-work map)")
    ro = info["run_out"]
    rest = (f"at rest after a {ro['time_s'] * 1e3:.1f} ms run-out" if ro["settled"] else
            f"{ro['moving_fraction_steady']:.0%} still moving after a {ro['time_s'] * 1e3:.1f} "
            "ms run-out" if ro["settled"] is not None else
            f"{r.rut.get('moving_fraction_steady', float('nan')):.0%} of it still moving "
            "(--run-out lets it settle)")
    rse = r.rut.get("mean_depth_se", float("nan"))
    rse = "n/a" if math.isnan(rse) else f"{rse * 1e3:.3g}"
    print(f"  {'rut depth':<26} {r.rut.get('mean_depth', float('nan')) * 1e3:10.4g} mm   "
          f"(SE {rse}, {r.rut.get('mean_depth_batches', 0)} batches; {rest})")
    rr = info.get("rolling_radius_run") or {}
    kind = info["radius_kind"]
    slip = r.config.get("slip")
    if "radius_se" in rr and slip is not None:
        # the sweep's jackknife SE and the slip it moves: dS/dR = (1 - S)/R
        # (driving), (1 + S)/R (SAE)
        lever = 1.0 - slip if r.config.get("slip_definition") == "driving" else 1.0 + slip
        kind += (f"; SE {rr['radius_se'] * 1e3:.2g} mm, slip "
                 f"+-{lever * rr['radius_se'] / rr['radius']:.1g}")
    print(f"  {'effective radius':<26} {info['radius'] * 1e3:10.4g} mm ({kind})")
    steps = ", ".join(f"{n} {info['steps'][n]} x {info['dt_s'][n]:.3g} s"
                      for n in info["steps"] if n != "pavement")
    print(f"steps: {steps}; wall time {info['wall_time_s']:.1f} s")
    if args.out is not None:
        print(f"results: {args.out / 'drive.h5'} (series with units, steady means, rut profile, "
              f"plastic-work map, config); ParaView: {args.out / 'paraview' / 'snow.pvd'}, "
              f"{args.out / 'paraview' / 'tire.pvd'}")
    return r.summary()


def diagnose_command(folder, out, max_increment=2.5e-4, emulator=None, resolution_check=None,
                     holdout=None):
    """``snowtire diagnose FOLDER --out OUT [--emulator FILE]``: print the verdict
    and the mechanism table; write OUT/diagnosis.json and OUT/report.md.  With
    an emulator file (Emulator.save), plate/tire data go through the emulator
    route; ``resolution_check`` is a second emulator file at another particle
    resolution."""
    from .calibration.diagnosis import DiagnosisConfig, diagnose, write_diagnosis
    from .calibration.emulator import Emulator
    em = None if emulator is None else Emulator.load(emulator)
    check = None if resolution_check is None else Emulator.load(resolution_check)
    d = diagnose(folder, DiagnosisConfig(max_increment=max_increment), emulator=em,
                 resolution_check=check, holdout=holdout)
    paths = write_diagnosis(d, out)
    print(d.summary())
    print(f"written: {paths['json']}, {paths['report']}")
    return d


def _drive_parser(sub):
    from .drive import DriveConfig
    d = DriveConfig()
    p = sub.add_parser(
        "drive", help="tire-on-snow drive, reduced defaults (the main job)",
        description="Drive the 600-12 tire over an SPH snow bed on a rigid pavement (paper "
                    "section 4, reduced resolution) and print steady traction, sinkage and "
                    "adhesion coefficient.  Units are in each option's help.")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    p.add_argument("--tread", default=d.tread, choices=["polished", "radial", "s_shape"],
                   help="tread pattern (paper section 4.2.1)")
    p.add_argument("--tread-height", type=_non_negative("--tread-height", "mm"),
                   default=d.tread_height * 1e3,
                   help="lug height (mm; paper 0, 8, 17)")
    p.add_argument("--load", type=_positive("--load", "N"), default=d.load,
                   help="wheel load (N): total vertical force on the ground, tire and rim "
                        "weight included (paper 4535)")
    p.add_argument("--pressure", type=_positive("--pressure", "kPa"), default=d.pressure / 1e3,
                   help="inflation gauge pressure (kPa; paper 250)")
    p.add_argument("--depth", type=_positive("--depth", "mm"), default=d.depth * 1e3,
                   help="snow depth (mm; paper 37.5)")
    p.add_argument("--slip", type=_Number("--slip"), default=d.slip,
                   help="slip ratio (-; default 0.2, driving definition 1 - v/(omega R))")
    p.add_argument("--slip-definition", default=d.slip_definition, choices=["driving", "sae"],
                   help="driving: S = 1 - v/(omega R); sae: S = (omega R - v)/v")
    p.add_argument("--free-rolling", action="store_true",
                   help="free rolling: zero rim torque, spin free (ignores --slip)")
    p.add_argument("--radius", default="rolling", choices=["rolling", "unloaded"],
                   help="R of the slip: free-rolling effective radius on bare pavement "
                        "(computed once and cached) or the unloaded radius")
    p.add_argument("--speed", type=_positive("--speed", "m/s"), default=d.speed,
                   help="forward speed (m/s; paper 8.33)")
    p.add_argument("--resolution", type=_positive("--resolution"), default=d.resolution,
                   help="tire mesh refinement (-; 1 = the default 6,480-hex mesh, 0.5 = 3,210)")
    p.add_argument("--spacing", type=_positive("--spacing", "mm"), default=d.spacing * 1e3,
                   help="snow particle spacing (mm; the paper's bed is about 7)")
    p.add_argument("--duration", type=_positive("--duration", "ms"), default=d.steady_time * 1e3,
                   help="steady driving time (ms), after the settle and ramp phases")
    p.add_argument("--run-out", type=_non_negative("--run-out", "ms"),
                   default=d.run_out_time * 1e3,
                   help="run-out after the steady phase (ms; 0: none): the rim is brought to "
                        "rest and held while the thrown snow lands, so the rut is read at "
                        "rest; ends early once the rut is settled")
    p.add_argument("--final-density", type=_non_negative("--final-density", "kg/m^3"),
                   default=0.0,
                   help="snow with the densification cap, compacting up to this density "
                        "(kg/m^3; 500 is CRREL's under tire pressures, VALIDATION B3); 0: the "
                        "cap-less Drucker-Prager snow of the paper")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _check_drive(args) -> None:
    """Checks between drive options (InputError naming the options and values)."""
    # the mesh grows about as resolution^2 from ~6,500 hexes at 1 (a few kB each)
    allocation("--resolution", 6500.0 * max(args.resolution, 1.0) ** 2, 8192.0,
               f"--resolution {args.resolution:g} would mesh the tire too finely")
    if args.depth < args.spacing:
        raise InputError(f"--depth {args.depth:g} mm is below one --spacing ({args.spacing:g} mm)")
    if args.final_density > 0:
        from .materials import densifying_snow
        try:
            densifying_snow(args.final_density)
        except InputError as e:
            raise InputError(f"--final-density {args.final_density:g} kg/m^3: {e}") from None
    if args.free_rolling:
        return
    s = args.slip
    if args.slip_definition == "driving" and not -1.0 < s < 1.0:
        raise InputError(f"--slip must lie in (-1, 1) under --slip-definition driving "
                         f"(S = 1 - v/(omega R)), got {s:g}")
    if args.slip_definition == "sae" and s <= -1.0:
        raise InputError(f"--slip must exceed -1 under --slip-definition sae "
                         f"(S = (omega R - v)/v), got {s:g}")


#: the demo bed (m): 0.30 x 0.30 x 0.10 (see demo())
_DEMO_BED = (0.30, 0.30, 0.10)


def _parser() -> _Parser:
    p = _Parser(prog="snowtire", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd")
    d = sub.add_parser("demo", help="small snow demo on built-in defaults (default job)")
    d.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    d.add_argument("--spacing", type=_Number("--spacing", "m", 0.0, True, _DEMO_BED[2], True),
                   default=0.01, help="particle spacing (m; below the 0.10 m bed depth)")
    d.add_argument("--duration", type=_positive("--duration", "s"), default=0.06,
                   help="simulated time (s)")
    r = sub.add_parser("rig", help="radial stiffness rig of the 175/65R14 (paper Fig. 5)")
    r.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    r.add_argument("--resolution", type=_positive("--resolution"), default=0.5,
                   help="mesh refinement (1 = default)")
    r.add_argument("--pressure", type=_positive("--pressure", "Pa"), default=220e3,
                   help="inflation pressure (Pa)")
    r.add_argument("--deflection", type=_positive("--deflection", "m"), default=0.022,
                   help="plate travel (m)")
    r.add_argument("--speed", type=_positive("--speed", "m/s"), default=0.2,
                   help="plate speed (m/s)")
    r.add_argument("--road", default="plate", choices=["plate", "surface"],
                   help="rigid plane, or rigid pavement in node-to-surface contact")
    g = sub.add_parser(
        "diagnose", help="model-discrepancy diagnosis of measured lab data",
        description="Calibrate the baseline snow on a measured-data folder (experiments.csv + "
                    "observations.csv, docs/measured_data.md), test every catalogued mechanism "
                    "for the residual's signature, fit the best, measure the held-out gain, "
                    "and write OUT/diagnosis.json and OUT/report.md.")
    g.add_argument("folder", type=Path, help="measured-data folder")
    g.add_argument("--out", type=Path, default=Path("diagnosis"), help="output folder")
    g.add_argument("--max-increment", type=_positive("--max-increment"), default=2.5e-4,
                   help="longest strain step of a lab path (-; default 2.5e-4)")
    g.add_argument("--emulator", type=Path, default=None,
                   help="emulator JSON file (Emulator.save) for plate_sinkage/tire_traction "
                        "data: the emulator route (docs/discrepancy.md)")
    g.add_argument("--resolution-check", type=Path, default=None,
                   help="a second emulator JSON file at another particle resolution: the "
                        "numerical check before any mechanism is blamed")
    g.add_argument("--holdout", default=None,
                   choices=["load_N", "snow_depth_m", "inflation_Pa"],
                   help="covariate whose levels are the held-out folds of the emulator "
                        "route (default load_N, else snow_depth_m)")
    p.commands = {"demo": d, "rig": r, "drive": _drive_parser(sub), "diagnose": g}
    return p


def parse_args(argv):
    """Parse and check a command line (the arguments after ``snowtire``).

    Returns the argparse namespace; raises InputError whose message names the
    option and the value (``main`` prints it argparse-style, exit status 2).
    """
    if isinstance(argv, (str, bytes)) or not isinstance(argv, (list, tuple)):
        raise InputError(f"argv must be a list of strings (the words of the command line), "
                         f"got {argv!r}"[:200])
    for i, a in enumerate(argv):
        if not isinstance(a, str):
            raise InputError(f"argv[{i}] must be a string, got {a!r}")
    p = _parser()
    args = p.parse_args(list(argv))
    out = getattr(args, "out", None)
    if out is not None and out.exists() and not out.is_dir():
        raise _OptionError(p.commands[args.cmd], f"--out {str(out)!r} is a file, not a folder")
    if args.cmd == "diagnose" and not args.folder.is_dir():
        raise _OptionError(p.commands["diagnose"],
                           f"folder {str(args.folder)!r} is not a folder (it must hold "
                           "experiments.csv and observations.csv)")
    if args.cmd == "diagnose":
        for opt in ("emulator", "resolution_check"):
            f = getattr(args, opt)
            if f is not None and not f.is_file():
                raise _OptionError(p.commands["diagnose"],
                                   f"--{opt.replace('_', '-')} {str(f)!r} is not a file (it "
                                   f"must be an emulator JSON written by Emulator.save)")
    if args.cmd == "drive":
        try:
            _check_drive(args)
        except InputError as e:
            raise _OptionError(p.commands["drive"], str(e)) from None
    if args.cmd == "rig":
        try:    # the mesh grows about as resolution^2 from ~2,200 hexes at 0.5 (kB each)
            allocation("--resolution", 8700.0 * max(args.resolution, 1.0) ** 2, 8192.0,
                       f"--resolution {args.resolution:g} would mesh the tire too finely")
        except InputError as e:
            raise _OptionError(p.commands["rig"], str(e)) from None
    if args.cmd == "demo":
        budget = 4e6              # particles: about 4 GB of SPH state at ~1 kB each
        volume = _DEMO_BED[0] * _DEMO_BED[1] * _DEMO_BED[2]
        n = volume / args.spacing ** 3
        if n > budget:
            raise _OptionError(p.commands["demo"],
                               f"--spacing {args.spacing:g} m would make {n:.3g} particles, "
                               f"more than this demo allows ({budget:.0e}); use --spacing >= "
                               f"{(volume / budget) ** (1 / 3):.3g}")
    return args


def main(argv=None) -> int:
    """``snowtire`` command line; argv: its words (default sys.argv[1:]).

    A bad option prints ``snowtire <command>: error: ...`` naming the option and
    the value, and exits with status 2 (argparse's convention)."""
    if argv is None:
        argv = sys.argv[1:]
    try:
        args = parse_args(argv)
    except _OptionError as e:
        e.parser.print_usage(sys.stderr)
        e.parser.exit(2, f"{e.parser.prog}: error: {e}\n")
    cmd = args.cmd or "demo"
    try:
        if cmd == "drive":
            drive(args)
        elif cmd == "diagnose":
            diagnose_command(args.folder, args.out, args.max_increment, args.emulator,
                             args.resolution_check, args.holdout)
        elif cmd == "rig":
            rig(args.out, args.resolution, args.pressure, args.deflection, args.speed, args.road)
        else:
            out = getattr(args, "out", Path("results"))
            demo(out, getattr(args, "spacing", 0.01), getattr(args, "duration", 0.06))
    except InputError as e:
        sys.stderr.write(f"snowtire {cmd}: error: {e}\n")
        sys.exit(2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
