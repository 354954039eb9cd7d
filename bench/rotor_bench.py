"""The rotor FMU in the bench (issue 18's speed list): its doStep of one 120 Hz frame from the C host, beside one
JSBSim AH-1S frame and the Python blade elements it replaces, at three internal steps, with each step's hover trim.

The case: ``fmu build --rotor`` of the shipped AH-1S rotor (two teetering blades × 16 elements), (12, 8), the 8 × 8
disk grid, and the AH-1S bridge's three wake probes (wing, horizontal tail, fin: ``jsbsim_bridge.coupling.fmu_spec``,
hub frame) — the spec the bridge builds for its rotor FMU, so both share the cached build (``build/fmu``, keyed by the
instantiation token).  One doStep of 1/120 s takes ceil(h_frame / h) internal steps of the built step h:
1 ms (9 steps of 0.926 ms), 1/240 s (2) and 1/120 s (1).  The C host (host3.c ``--rotor --time``) drives its scripted
manoeuvre (a hover collective, to 20 m/s, cyclic and wind direction varying) and times each doStep.

The internal step sets the accuracy as well as the cost: the coupling is first order in h (docs/rotor_fmu.md), so
each step's hover trim (thrust = the weight the hub carries, initialisation's periodic state) is compared with the
limit h → 0, Richardson-extrapolated from the two finest steps.  A step is within accuracy when its trimmed
collective is within TRIM_TRAVEL_TOLERANCE of the collective's travel and its power within POWER_TOLERANCE of the
limit's; ``rotor_step_c_us_median`` is the fastest such step's (the bridge's choice), the others are beside it.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import re
import subprocess
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

#: the internal steps measured [s]: the bridge's candidates at 120 Hz
STEPS_S = (1e-3, 1.0 / 240.0, 1.0 / 120.0)
FRAME_S = 1.0 / 120.0
#: trimmed controls within ±5 % of their travel: the flight-simulator qualification tolerance of issue 18 §3; the
#: internal step's own trim error may use all of it only if the model were otherwise exact, so it is a bound, not a goal
TRIM_TRAVEL_TOLERANCE = 0.05
#: main-rotor power within ±10 % (issue 18 §3's tolerance against the stock aircraft)
POWER_TOLERANCE = 0.10
#: thrust residual of the hover trim relative to the target: far below the step's effect (percent of the collective)
TRIM_THRUST_TOLERANCE = 1e-8
LBF_N = 4.4482216152605


def rotor_spec(step_s: float):
    """The bridge's rotor FMU at this internal step (module docstring)."""
    from rotor_inflow_fmu.generate import FmuSpec

    from inflow_core.rotor.load import find_rotor, load_rotor
    from jsbsim_bridge.aircraft import rotor_geometry
    from jsbsim_bridge.coupling import fmu_spec

    probes = fmu_spec(rotor_geometry(), step_s=step_s).probes
    return FmuSpec(odd=12, even=8, step_s=step_s, probes=probes, rotor=load_rotor(find_rotor("ah1s")))


def _build(spec, cache: Path) -> Path:
    from jsbsim_bridge.rotor_kinds import cached_fmu

    return cached_fmu(spec, cache, show_progress=False)


def rotor_fmus(cache: Path) -> tuple[dict[float, Path], dict[float, object], float]:
    """The rotor FMU of each internal step from ``cache`` (built where missing, two at a time: the wake tables are
    made once in this process first and forked to the builds); also the specs and the build time [s]."""
    from rotor_inflow_fmu.wake_tables import probe_wake_tables, wake_probe_points

    specs = {h: rotor_spec(h) for h in STEPS_S}
    paths = {h: cache / f"rotor_inflow_{s.token().strip('{}')}.fmu" for h, s in specs.items()}
    missing = [h for h in STEPS_S if not paths[h].exists()]
    t0 = time.perf_counter()
    if missing:
        spec = specs[missing[0]]
        for p in wake_probe_points(spec):  # the same probes in every step's FMU
            probe_wake_tables(spec.odd, spec.even, tuple(float(v) for v in p))
        with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("fork")) as pool:
            built = pool.map(_build, [specs[h] for h in missing], [cache] * len(missing))
            paths.update(zip(missing, built, strict=True))
    return paths, specs, time.perf_counter() - t0


def c_step_us(host: Path, path: Path, token: str, frames: int, tmp: Path) -> dict[str, float]:
    """Median and p99 of the C host's doStep of one 120 Hz frame over its ``--rotor`` manoeuvre [µs]."""
    from fmpy import extract

    binary = Path(extract(str(path), str(tmp / path.stem))) / "binaries" / "x86_64-linux" / "rotor_inflow.so"
    out = subprocess.run([str(host), str(binary), token, str(frames), repr(FRAME_S), "--time", "--rotor"],
                         capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
    return {"median": float(out[1]) / 1e3, "p99": float(out[3]) / 1e3}


def collective_travel_rad() -> float:
    """The collective's travel [rad] in the installed ah1s: its normalised command (±1) times the FCS's gain
    (Systems/rotor_control.xml, fcs/adj/collective-gain)."""
    from jsbsim_bridge.aircraft import stock_dir

    text = (stock_dir() / "Systems" / "rotor_control.xml").read_text()
    m = re.search(r"<property value=['\"]([-+0-9.eE]+)['\"]>\s*fcs/adj/collective-gain\s*<", text)
    if not m:
        raise RuntimeError("the installed ah1s has no fcs/adj/collective-gain in Systems/rotor_control.xml")
    return 2.0 * float(m.group(1))


def hub_weight_n(rotor) -> float:
    """What the hub carries in hover [N]: the aircraft's weight (the installed ah1s at its initial conditions) less
    the blades', which the rotor FMU's hub force holds as a rigid part of the hub (docs/rotor_physics.md §3)."""
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("ah1s")
    fdm.run_ic()
    return fdm["inertia/weight-lbs"] * LBF_N - rotor.blades * rotor.mass.mass_kg * 9.80665


@contextlib.contextmanager
def initialising(path: Path):
    """The rotor FMU at ``path`` through fmpy's FMI 3, instantiated and in initialisation mode: (slave, value
    references by name); freed on the way out."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with tempfile.TemporaryDirectory() as tmp:
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path), tmp), modelIdentifier="rotor_inflow")
        fmu.instantiate()
        try:
            fmu.enterInitializationMode(startTime=0.0)
            yield fmu, vr
        finally:
            fmu.freeInstance()


def hover_trim(path: Path, target_n: float, theta0: float = 0.28) -> dict[str, float]:
    """θ_0 [rad] at which the periodic steady state (initialisation, the FMU's own march) carries ``target_n`` up the
    shaft in hover (secant iterations from a finite difference), and its shaft power [W]."""
    with initialising(path) as (fmu, vr):

        def thrust(theta: float) -> tuple[float, float]:
            fmu.setFloat64([vr["theta_0"]], [theta])
            fz, power = fmu.getFloat64([vr["hub_force_z"], vr["shaft_power"]])
            return -fz - target_n, power

        r0, _ = thrust(theta0)
        theta1 = theta0 + 1e-3
        r1, power = thrust(theta1)
        for _ in range(8):
            if abs(r1) <= TRIM_THRUST_TOLERANCE * target_n:
                break
            theta0, theta1 = theta1, theta1 - r1 * (theta1 - theta0) / (r1 - r0)
            r0, (r1, power) = r1, thrust(theta1)
    if abs(r1) > TRIM_THRUST_TOLERANCE * target_n:
        raise RuntimeError(f"the hover trim of {path.name} did not converge (thrust residual {r1:g} N)")
    return {"theta_0_rad": theta1, "shaft_power_w": power}


def richardson(h1: float, x1: float, h2: float, x2: float) -> float:
    """The limit h → 0 of a quantity first order in h, from its values at h1 < h2."""
    return x1 - h1 * (x2 - x1) / (h2 - h1)


def accuracy(trims: dict[float, dict[str, float]], travel_rad: float) -> tuple[dict, dict[float, dict]]:
    """The limit h → 0 from the two finest steps and each step's errors against it: collective [% of travel],
    power [%], and whether both are within the tolerances."""
    h1, h2 = sorted(trims)[:2]
    limit = {k: richardson(h1, trims[h1][k], h2, trims[h2][k]) for k in ("theta_0_rad", "shaft_power_w")}
    rows = {}
    for h, t in trims.items():
        col = 100.0 * (t["theta_0_rad"] - limit["theta_0_rad"]) / travel_rad
        pw = 100.0 * (t["shaft_power_w"] - limit["shaft_power_w"]) / limit["shaft_power_w"]
        ok = abs(col) <= 100.0 * TRIM_TRAVEL_TOLERANCE and abs(pw) <= 100.0 * POWER_TOLERANCE
        rows[h] = {**t, "collective_error_pct_travel": col, "power_error_pct": pw, "within_accuracy": ok}
    return limit, rows


def choose(rows: list[dict]) -> dict:
    """The fastest internal step within accuracy (the bridge's choice); the most accurate one if none is."""
    ok = [r for r in rows if r["within_accuracy"]]
    if ok:
        return min(ok, key=lambda r: r["c_us_median"])
    return min(rows, key=lambda r: abs(r["collective_error_pct_travel"]))


def python_blade_rotor_us(frames: int) -> dict[str, float]:
    """``jsbsim_bridge.rotor_be.BladeRotor.step`` over one 120 Hz frame (the ``--rotor blade-element`` rotor, two
    blades × 16 elements, 5° sub-steps), its inflow from the FMU's disk grid (``DiskGridInflow``) [µs]."""
    from jsbsim_bridge.aircraft import rotor_geometry
    from jsbsim_bridge.coupling_be import DiskGridInflow, rotor_spec
    from jsbsim_bridge.rotor_be import BladeRotor
    from jsbsim_bridge.rotor_kinds import BE_GRID

    geom = rotor_geometry()
    rotor = BladeRotor(rotor_spec(geom))
    inflow = DiskGridInflow(*BE_GRID, 1.0)
    inflow.update(np.full(BE_GRID[0] * BE_GRID[1], 10.0))  # [m/s] about the AH-1S's hover inflow
    omega = geom.nominal_rpm * 2.0 * math.pi / 60.0
    args = (omega, 1.225, (-20.0, 0.0, 0.0), (0.01, 0.02, 0.0), (0.0, 0.0, 0.0), (0.3, 0.0, -0.03), inflow)
    samples = []
    for k in range(frames + 20):
        t0 = time.perf_counter()
        rotor.step(FRAME_S, *args)
        if k >= 20:  # the first frames fill numpy's caches
            samples.append(time.perf_counter() - t0)
    a = np.asarray(samples) * 1e6
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99))}


def rotor_figures(quick: bool, jsbsim_frame_us: float | None, host: Path, tmp: Path,
                  cache: Path = Path("build") / "fmu") -> dict:  # fmt: skip
    """The rotor FMU's figures of one bench run (module docstring), to merge into bench.json."""
    paths, specs, build_s = rotor_fmus(cache)
    rotor = specs[STEPS_S[0]].rotor
    travel = collective_travel_rad()
    target = hub_weight_n(rotor)
    t0 = time.perf_counter()
    trims = {h: hover_trim(paths[h], target) for h in STEPS_S}
    trim_s = time.perf_counter() - t0
    limit, acc = accuracy(trims, travel)
    frames = 400 if quick else 2000  # 2000 frames: 17 s of the manoeuvre, 2 s of doSteps at 1 ms
    rows = []
    for h in STEPS_S:
        c = c_step_us(host, paths[h], specs[h].token(), frames, tmp)
        rows.append({"internal_step_s": h, "internal_steps_per_frame": math.ceil(FRAME_S / h - 1e-9),
                     "c_us_median": c["median"], "c_us_p99": c["p99"],
                     "over_jsbsim_frame": None if not jsbsim_frame_us else c["median"] / jsbsim_frame_us,
                     **acc[h]})  # fmt: skip
    best = choose(rows)
    py = python_blade_rotor_us(100 if quick else 400)
    out = {
        "rotor_case": "AH-1S rotor FMU (2 teetering blades x 16 elements), (12, 8), 8 x 8 disk grid, 3 wake probes "
                      "(wing, htail, fin); one doStep of 1/120 s from the C host over its --rotor manoeuvre",
        "rotor_step_c_us_median": best["c_us_median"],
        "rotor_step_c_us_p99": best["c_us_p99"],
        "rotor_step_internal_s": best["internal_step_s"],
        "rotor_step_choice": "fastest within accuracy" if best["within_accuracy"] else "none within accuracy: the "
                             "most accurate",
        "rotor_steps": rows,
        "rotor_hover_limit": {"theta_0_rad": limit["theta_0_rad"], "shaft_power_w": limit["shaft_power_w"],
                              "hub_thrust_n": target, "collective_travel_rad": travel},
        "rotor_fmu_build_s": build_s,
        "rotor_hover_trims_s": trim_s,
        "python_blade_rotor_step_us_median": py["median"],
        "python_blade_rotor_step_us_p99": py["p99"],
        "python_blade_rotor_over_rotor_step": py["median"] / best["c_us_median"],
    }  # fmt: skip
    if jsbsim_frame_us:
        out["rotor_step_over_jsbsim_frame"] = best["c_us_median"] / jsbsim_frame_us
        out["python_blade_rotor_over_jsbsim_frame"] = py["median"] / jsbsim_frame_us
    return out
