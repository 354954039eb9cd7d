"""``rotor-inflow rotors``: every scenario flown with FGRotor and with the blade-element rotor, compared.

The default list is every shipped scenario, the flights near the ground (``hover_ige``, ``takeoff``, ``landing``)
among them; ``--rotors`` chooses the rotors (``fgrotor,fmu`` flies FGRotor's scalar ground effect against the rotor
FMU's ground plane; ``rotor-inflow ground-effect`` measures the power against the height: ``ground_flights.py``).

For each scenario: a run per rotor (``sim.run`` with ``--rotor fgrotor`` and ``--rotor blade-element`` by default,
the same truncation), one comparison figure (``plots.compare_runs``) and a row per run in ``rotors.md`` /
``rotors.json``:
exit, trim iterations, the speed, height, attitude and heading at the end against the start, the largest attitude
excursion, and the p99 of the per-frame rotor + inflow time (the inflow step for FGRotor, the blades and the inflow
for the blade-element rotor).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

ROTORS = ("fgrotor", "blade-element")


def _columns(frames: Path) -> dict[str, np.ndarray]:
    with frames.open() as fh:
        rows = list(csv.DictReader(fh))
    keys = ("t_s", "vc_kt", "h_ft", "theta_deg", "phi_deg", "psi_deg", "w_fps")
    return {k: np.array([float(r[k]) for r in rows]) for k in keys}


def run_row(scenario: str, rotor: str, summary: dict, folder: Path) -> dict:
    """The comparison's numbers of one run (its summary.json and frames.csv)."""
    row = {"scenario": scenario, "rotor": rotor, "exit": summary["exit_reason"],
           "trim_iterations": summary.get("trim", {}).get("iterations")}  # fmt: skip
    frames = folder / "frames.csv"
    if frames.is_file() and frames.stat().st_size > 0:
        d = _columns(frames)
        if d["t_s"].size:
            heading = (d["psi_deg"] - d["psi_deg"][0] + 180.0) % 360.0 - 180.0
            row.update(t_end_s=float(d["t_s"][-1]), speed_start_kt=float(d["vc_kt"][0]),
                       speed_end_kt=float(d["vc_kt"][-1]), height_change_ft=float(d["h_ft"][-1] - d["h_ft"][0]),
                       max_pitch_change_deg=float(np.max(np.abs(d["theta_deg"] - d["theta_deg"][0]))),
                       max_roll_change_deg=float(np.max(np.abs(d["phi_deg"] - d["phi_deg"][0]))),
                       heading_change_deg=float(heading[-1]))  # fmt: skip
    step = summary.get("inflow_step_us", {})
    row["step_p50_us"], row["step_p99_us"] = step.get("p50"), step.get("p99")
    return row


def markdown(rows: list[dict]) -> str:
    from inflow_core.cli.tables import markdown_table

    def f(v, fmt):
        return "—" if v is None else format(v, fmt)

    body = [[r["scenario"], r["rotor"], r["exit"], f(r.get("trim_iterations"), "d"),
             f"{f(r.get('speed_start_kt'), '.1f')} → {f(r.get('speed_end_kt'), '.1f')}",
             f(r.get("height_change_ft"), "+.1f"), f(r.get("max_pitch_change_deg"), ".2f"),
             f(r.get("max_roll_change_deg"), ".2f"), f(r.get("heading_change_deg"), "+.2f"),
             f(r.get("step_p99_us"), ".0f")] for r in rows]  # fmt: skip
    return markdown_table(["scenario", "rotor", "exit", "trim it.", "speed [kt]", "Δh [ft]", "Δθ max [°]",
                           "Δφ max [°]", "Δψ end [°]", "p99 step [µs]"], body)  # fmt: skip


def compare_rotors(names, out: Path, odd: int = 4, even: int | None = 2, fmu_cache: Path | None = None,
                   rotors: tuple[str, ...] = ROTORS) -> list[dict]:  # fmt: skip
    """Fly each scenario with each rotor into out/NAME/ROTOR; write out/NAME.png, rotors.md and rotors.json; return
    the rows."""
    from .plots import compare_runs
    from .scenario import find_scenario, load_scenario
    from .sim import RunOptions, run

    out = Path(out)
    rows = []
    for name in names:
        scenario = load_scenario(find_scenario(name))
        folders = {}
        for rotor in rotors:
            folder = out / scenario.name / rotor
            opts = RunOptions(out=folder, odd=odd, even=even, rotor=rotor)
            if fmu_cache is not None:
                opts.fmu_cache = fmu_cache
            summary = run(scenario, opts)
            rows.append(run_row(scenario.name, rotor, summary, folder))
            folders[rotor] = folder
            print(f"{scenario.name} / {rotor}: {summary['exit_reason']}", flush=True)
        compare_runs(folders, out / f"{scenario.name}.png")
        (out / "rotors.json").write_text(json.dumps(rows, indent=2) + "\n")
        (out / "rotors.md").write_text(markdown(rows) + "\n")
    return rows
