"""``rotor-inflow trim-table``: the level-flight trims of the rotor FMU against the stock aircraft's (FGRotor).

At each speed (:data:`SPEEDS_KT`, 500 ft, ISA, nominal rotor speed) the aircraft is trimmed twice by the bridge's
Newton trim (``trim.py``), once with FGRotor (``--rotor fgrotor``) and once with the rotor FMU (``--rotor fmu``), both
with the FMU's wake on the tail, wing and fin (the same truncation).  The table gives the trimmed collective,
longitudinal and lateral cyclic of both and their difference in % of the control's travel (:data:`TRAVEL`: the
trim command's range, [0, 1] for the collective stick and [−1, 1] for the cyclic), the main rotor's power of both
and their difference in %, the pedal, the attitudes, the Newton iterations, the residual, and the rotor FMU's
flapping phase behind its cyclic (``rotor_kinds.cyclic_response``).  Flight-simulator qualification takes ±5 % of
travel for trimmed controls; the issue takes ±10 % for the power (:data:`CONTROL_TOLERANCE_PCT`,
:data:`POWER_TOLERANCE_PCT`).

``--doc FILE`` rewrites the table between the file's ``<!-- trim-table:begin -->`` and ``<!-- trim-table:end -->``
lines (docs/bridge.md); ``--out DIR`` writes ``trim_table.md`` and ``trim_table.json``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import tempfile
from pathlib import Path

from inflow_core.errors import InflowConfigError

SPEEDS_KT = (0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0)
ALTITUDE_FT = 500.0
#: each trim command's travel (normalised stick): collective [0, 1], cyclic and pedal [−1, 1] (rotor_control.xml)
TRAVEL = {"collective": 1.0, "longitudinal": 2.0, "lateral": 2.0, "pedal": 2.0}
#: the trim's controls in TrimResult.controls order, by their stick names
CONTROL_ORDER = ("collective", "longitudinal", "lateral", "pedal")
CONTROL_TOLERANCE_PCT = 5.0
POWER_TOLERANCE_PCT = 10.0
BEGIN, END = "<!-- trim-table:begin -->", "<!-- trim-table:end -->"
HP_FTLBF_S = 550.0


def trim_point(rotor: str, speed_kt: float, odd: int, even: int | None, fmu_cache: Path | None = None,
               progress: bool | None = False, hinge_offset_ft: float | None = None,
               start: dict | None = None) -> dict:  # fmt: skip
    """One level-flight trim at ``speed_kt`` with this main rotor (``hinge_offset_ft``: FGRotor's replaced): its
    controls, attitudes, power, iterations, residual, and the rotor FMU's ``trim_derivatives``.  ``start``: a row of
    this function (the same rotor at the previous speed) to start the Newton iterations from, as a sweep does."""
    from .scenario import Initial, find_scenario, load_scenario
    from .sim import RunOptions, prepare

    base = load_scenario(find_scenario("level_60kt"))
    scenario = dataclasses.replace(base, name=f"trim_{speed_kt:g}kt", afcs=False, fixed_rpm=True,
                                   initial=Initial(ALTITUDE_FT, speed_kt))  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="rotor_inflow_trim_") as work:
        x0 = None if start is None else (*(start["controls"][c] for c in CONTROL_ORDER),
                                         math.radians(start["theta_deg"]), math.radians(start["phi_deg"]))  # fmt: skip
        opts = RunOptions(out=Path(work) / "out", rotor=rotor, odd=odd, even=even, progress=progress,
                          fgrotor_hinge_offset_ft=hinge_offset_ft, trim_start=x0)  # fmt: skip
        if fmu_cache is not None:
            opts.fmu_cache = fmu_cache
        fdm, main, result, _ = prepare(scenario, opts, Path(work))
        try:
            row = {"rotor": rotor, "speed_kt": speed_kt, "iterations": result.iterations,
                   "controls": dict(zip(("collective", "longitudinal", "lateral", "pedal"), result.controls,
                                        strict=True)),
                   "theta_deg": math.degrees(result.theta_rad), "phi_deg": math.degrees(result.phi_rad),
                   "residual": list(result.residual),
                   "power_hp": main.main_rotor_power_ftlbf_s() / HP_FTLBF_S}  # fmt: skip
            cyclic = getattr(main, "cyclic", None)
            if cyclic is not None:
                row["cyclic"] = cyclic
        finally:
            main.close()
    return row


def compare(fg: dict, fmu: dict) -> dict:
    """The differences of one speed: controls in % of travel (FMU − FGRotor), power in % of FGRotor's; None when
    either trim failed."""
    if "failed" in fg or "failed" in fmu:
        return None
    d = {c: 100.0 * (fmu["controls"][c] - fg["controls"][c]) / TRAVEL[c] for c in CONTROL_ORDER}
    d["power"] = 100.0 * (fmu["power_hp"] - fg["power_hp"]) / fg["power_hp"]
    d["met"] = all(abs(d[c]) <= CONTROL_TOLERANCE_PCT for c in ("collective", "longitudinal", "lateral")) and abs(
        d["power"]) <= POWER_TOLERANCE_PCT  # fmt: skip
    return d


def trim_table(speeds=SPEEDS_KT, odd: int = 12, even: int | None = 8, fmu_cache: Path | None = None,
               progress: bool | None = False) -> list[dict]:  # fmt: skip
    """Both rotors' trims at each speed and their differences: one row per speed.  The first speed's trims start from
    the trim's default (as ``rotor-inflow sim`` does), each later one from the same rotor's at the speed before."""
    rows: list[dict] = []
    last: dict[str, dict] = {}  # each kind's last trim that converged: the next speed starts from it (a sweep)
    for v in speeds:
        row: dict = {"speed_kt": v}
        for kind, rotor, e in (("fgrotor", "fgrotor", None), ("fgrotor_e0", "fgrotor", 0.0), ("fmu", "fmu", None)):
            row[kind] = _trim_or_failure(rotor, v, odd, even, fmu_cache, progress, e, last.get(kind))
            if "failed" not in row[kind]:
                last[kind] = row[kind]
            print(f"trim-table: {v:g} kt, {kind}: " + (row[kind]["failed"] if "failed" in row[kind] else
                  f"{row[kind]['iterations']} iterations"), file=sys.stderr)  # fmt: skip
        row["difference"] = compare(row["fgrotor"], row["fmu"])
        row["difference_e0"] = compare(row["fgrotor_e0"], row["fmu"])
        rows.append(row)
    return rows


def _trim_or_failure(rotor, v, odd, even, fmu_cache, progress, hinge_offset_ft, start) -> dict:
    """``trim_point``'s row, or ``{"failed": the trim's message}`` when there is no trim (shown in the table).  A trim
    that fails from the previous speed's is tried once more through the speed halfway (a continuation step of half
    the size, the usual cure when the step between speeds leaves Newton's basin); ``halfway_kt`` records it."""
    from .trim import TrimError

    def point(speed, x):
        return trim_point(rotor, speed, odd, even, fmu_cache, progress, hinge_offset_ft=hinge_offset_ft, start=x)

    try:
        return point(v, start)
    except TrimError as exc:
        if start is None:
            return {"rotor": rotor, "speed_kt": v, "failed": str(exc)}
        first = str(exc)
    half = 0.5 * (start["speed_kt"] + v)
    try:
        row = point(v, point(half, start))
    except TrimError as exc:
        return {"rotor": rotor, "speed_kt": v, "failed": f"{first}; through {half:g} kt: {exc}"}
    return {**row, "halfway_kt": half}


def markdown(rows: list[dict]) -> str:
    """Two tables: the rotor FMU against the stock aircraft (the criteria), and the attribution: against FGRotor
    without its hub moments (e = 0), the attitudes, iterations and the flapping's phase."""
    from inflow_core.cli.tables import markdown_table

    first, second = [], []
    for r in rows:
        fg, f0, fm, d, d0 = r["fgrotor"], r["fgrotor_e0"], r["fmu"], r["difference"], r["difference_e0"]
        v = f"{r['speed_kt']:g}"
        if d is None:
            who = " and ".join(n for n, x in (("FGRotor", fg), ("the rotor FMU", fm)) if "failed" in x)
            first.append([v, f"no trim ({who})", "", "", "", "**no**"])
        else:
            cells = [v]
            for c in ("collective", "longitudinal", "lateral"):
                cells.append(f"{fg['controls'][c]:.3f} / {fm['controls'][c]:.3f} ({d[c]:+.1f} %)")
            cells.append(f"{fg['power_hp']:.0f} / {fm['power_hp']:.0f} ({d['power']:+.1f} %)")
            cells.append("yes" if d["met"] else "**no**")
            first.append(cells)
        cyc = fm.get("cyclic")
        ok = (fg, f0, fm)
        second.append([v, *((f"{d0[c]:+.1f} %" for c in ("collective", "longitudinal", "lateral")) if d0 else
                            ("no trim",) * 3), f"{d0['power']:+.1f} %" if d0 else "no trim",
                       (f"{d['pedal']:+.1f} %" if d else "—") + " / " + (f"{d0['pedal']:+.1f} %" if d0 else "—"),
                       " / ".join("—" if "failed" in x else f"{x['theta_deg']:+.1f}" for x in ok),
                       " / ".join("—" if "failed" in x else f"{x['phi_deg']:+.1f}" for x in ok),
                       " / ".join("none" if "failed" in x else str(x["iterations"]) for x in ok),
                       f"{cyc['lag_1c_deg']:.1f} / {cyc['lag_1s_deg']:.1f}" if cyc else "—"])  # fmt: skip
    a = markdown_table(["V [kt]", "collective FGRotor / FMU (Δ)", "longitudinal", "lateral", "power [hp]",
                        "±5 % / ±10 %"], first)  # fmt: skip
    b = markdown_table(["V [kt]", "Δ collective from e = 0", "Δ longitudinal", "Δ lateral", "Δ power",
                        "Δ pedal from FGRotor / e = 0", "θ [°] FGRotor / e = 0 / FMU", "φ [°]", "iterations",
                        "flap lag θ_1c / θ_1s [°]"], second)  # fmt: skip
    return a + "\n\n" + b


def write_doc(doc: Path, table: str) -> None:
    """Replace what lies between the BEGIN and END lines of ``doc`` by ``table``."""
    from inflow_core.cli.tables import replace_between

    try:
        replace_between(doc, BEGIN, END, table)
    except ValueError as exc:
        raise InflowConfigError(str(exc)) from None


def register(sub) -> None:
    p = sub.add_parser("trim-table", help="level-flight trims of the rotor FMU against FGRotor's, as a table")
    p.add_argument("--speeds", type=float, nargs="+", default=list(SPEEDS_KT), help="speeds [kt] (default 0 to 120)")
    p.add_argument("--odd", type=int, default=12, help="highest odd harmonic M_o (default 12)")
    p.add_argument("--even", default="8", help="highest even harmonic M_e or 'none' (default 8)")
    p.add_argument("--out", type=Path, default=None, help="write trim_table.md and trim_table.json here")
    p.add_argument("--doc", type=Path, default=None,
                   help=f"rewrite the table between the {BEGIN} and {END} lines of this file")
    p.set_defaults(execute=run_trim_table)


def run_trim_table(args) -> int:
    from .cli import _even

    rows = trim_table(args.speeds, args.odd, _even(args.even), progress=None)
    table = markdown(rows)
    print(table)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "trim_table.md").write_text(table + "\n")
        (args.out / "trim_table.json").write_text(json.dumps(rows, indent=2) + "\n")
    if args.doc is not None:
        write_doc(args.doc, table)
    return 0
