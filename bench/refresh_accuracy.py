"""The rotor FMU's refresh rule (``rotor_inflow_fmu.rotor_tables.rotor_refresh_steps``) against an LU every step:
``python -m bench.refresh_accuracy`` (the table of docs/rotor_fmu.md, "The inflow's refreshes").

The AH-1S rotor FMU ((12, 8), no probes: the refreshes are the inflow core's, the probes only read its states) at
each internal step, built three ways: an LU of the stage matrices and a new mean-inflow row at every step
(``stage_max_change=0``, ``refresh_steps=1``: the reference), every STAGE_REFRESH = 8 steps (the inflow FMU's count),
and the rule.  Compared over the C host's ``--rotor`` manoeuvre (bench/host3.c, 5 s at 120 Hz: a hover collective,
to 20 m/s, cyclic and wind direction varying) and over 2 s of hover at the reference's hover trim: the largest
difference of λ_0, λ_1c, λ_1s and λ_m over the peak of λ_0 (in hover λ_1c and λ_1s are zero to rounding: no scale
of their own), of the hub thrust and the shaft power over their peaks; and the hover trim itself (the collective
that carries the aircraft's weight, bench.rotor_bench.hover_trim) in % of the collective's travel and its power in %.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from .rotor_bench import FRAME_S, collective_travel_rad, hover_trim, hub_weight_n, initialising

#: the internal steps compared [s]: those the rule changes (at 1/120 s it is STAGE_REFRESH itself)
STEPS_S = (1e-3, 1.0 / 240.0)
#: the three builds: the reference (an LU and a row every step), the inflow FMU's count, the rule
VARIANTS = {"every step": {"stage_max_change": 0.0, "refresh_steps": 1}, "8 steps": {"refresh_steps": 8},
            "rule": {}}  # fmt: skip
HOVER_S = 2.0
MANOEUVRE_FRAMES = 600


def spec(step_s: float, variant: str):
    from rotor_inflow_fmu.generate import FmuSpec

    from inflow_core.rotor.load import find_rotor, load_rotor

    return FmuSpec(odd=12, even=8, step_s=step_s, rotor=load_rotor(find_rotor("ah1s")), **VARIANTS[variant])


def _binary(path: Path, tmp: Path) -> str:
    from fmpy import extract

    return str(Path(extract(str(path), str(tmp / path.stem))) / "binaries" / "x86_64-linux" / "rotor_inflow.so")


def manoeuvre(host: Path, path: Path, token: str, tmp: Path) -> np.ndarray:
    """The C host's outputs at each frame: λ_0, λ_1c, λ_1s, λ_m, skew, mass flow, hub force (x, y, z), moment (x, y,
    z), torque, power (host3.c's out_vr)."""
    out = subprocess.run([str(host), _binary(path, tmp), token, str(MANOEUVRE_FRAMES), repr(FRAME_S), "--rotor"],
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    return np.array([[float(x) for x in line.split()] for line in out.splitlines()])


def hover(path: Path, theta_0: float) -> np.ndarray:
    """λ_0, λ_1c, λ_1s, λ_m, hub_force_z and shaft_power at each 120 Hz frame of HOVER_S of hover at θ_0 [rad]."""
    names = ("lambda_0", "lambda_1c", "lambda_1s", "mean_inflow", "hub_force_z", "shaft_power")
    with initialising(path) as (fmu, vr):
        fmu.setFloat64([vr["theta_0"]], [theta_0])
        fmu.exitInitializationMode()
        rows = []
        for k in range(round(HOVER_S / FRAME_S)):
            fmu.doStep(currentCommunicationPoint=k * FRAME_S, communicationStepSize=FRAME_S)
            rows.append(fmu.getFloat64([vr[n] for n in names]))
        fmu.terminate()
    return np.array(rows)


def differences(got: np.ndarray, want: np.ndarray, lam: list[int], loads: list[int]) -> dict[str, float]:
    """The λ columns' largest difference over the peak of the first (λ_0), the loads' over their own peaks."""
    d = np.max(np.abs(got - want), axis=0)
    peak = np.max(np.abs(want), axis=0)
    return {"lambda": float(np.max(d[lam]) / peak[lam[0]]), "thrust": float(d[loads[0]] / peak[loads[0]]),
            "power": float(d[loads[1]] / peak[loads[1]])}  # fmt: skip


def run(cache: Path = Path("build") / "fmu") -> dict:
    from jsbsim_bridge.rotor_kinds import cached_fmu

    from .host import compile_host

    result = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        host = compile_host(tmp / "host3")
        travel = collective_travel_rad()
        specs = {(h, v): spec(h, v) for h in STEPS_S for v in VARIANTS}
        target = hub_weight_n(specs[(STEPS_S[0], "rule")].rotor)
        for h in STEPS_S:
            paths = {v: cached_fmu(specs[(h, v)], cache, show_progress=False) for v in VARIANTS}
            trims = {v: hover_trim(paths[v], target) for v in VARIANTS}
            ref = "every step"
            man = {v: manoeuvre(host, paths[v], specs[(h, v)].token(), tmp) for v in VARIANTS}
            hov = {v: hover(paths[v], trims[ref]["theta_0_rad"]) for v in VARIANTS}
            for v in VARIANTS:
                if v == ref:
                    continue
                result[f"{v} at {h:.6g} s"] = {
                    "step_s": h,
                    "refreshes": v,
                    "refresh_steps": specs[(h, v)].refresh_steps,
                    "manoeuvre": differences(man[v], man[ref], [0, 1, 2, 3], [8, 13]),
                    "hover": differences(hov[v], hov[ref], [0, 1, 2, 3], [4, 5]),
                    "trim_collective_pct_travel": 100.0 * (trims[v]["theta_0_rad"] - trims[ref]["theta_0_rad"])
                    / travel,
                    "trim_power_pct": 100.0 * (trims[v]["shaft_power_w"] / trims[ref]["shaft_power_w"] - 1.0),
                }  # fmt: skip
    return result


def markdown(result: dict) -> str:
    lines = ["| step | refreshed every | manoeuvre: λ, thrust, power | hover: λ, thrust, power | trim: θ_0 [% "
             "travel], power [%] |", "|---|---|---|---|---|"]  # fmt: skip
    for r in result.values():
        m, hv, h = r["manoeuvre"], r["hover"], r["step_s"]
        step = "1 ms" if abs(h - 1e-3) < 1e-12 else f"1/{round(1 / h)} s"
        how = f"{r['refresh_steps']} steps" + (" (the rule)" if r["refreshes"] == "rule" else "")
        lines.append(f"| {step} | {how} | {m['lambda']:.2g}, {m['thrust']:.2g}, {m['power']:.2g} "
                     f"| {hv['lambda']:.2g}, {hv['thrust']:.2g}, {hv['power']:.2g} | "
                     f"{r['trim_collective_pct_travel']:.2g}, {r['trim_power_pct']:.2g} |")  # fmt: skip
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    result = run()
    if argv and "--json" in argv:
        print(json.dumps(result, indent=1))
    else:
        print(markdown(result))
    return 0 if all(math.isfinite(r["trim_power_pct"]) for r in result.values()) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
