"""``python -m bench.realtime`` (``make bench``): paced against unpaced frames of the bridge in the same session.

The piloted-sim mode (``rotor-inflow sim --realtime``) must be as fast as the unpaced run: the whole frame's p99
paced within :data:`P99_RATIO_LIMIT` of unpaced, and no frame later than 1 ms (``pacing.LATE_S``).  The machine is
shared, so the two kinds of run alternate (unpaced, paced, unpaced, paced, ...) and the ratio is taken between the
pooled frames of each kind: a load that comes and goes then falls on both.  Each run is a ``hover`` of
:data:`DURATION_S` with the default main rotor (the rotor FMU), (12, 8), after its own trim.

    python -m bench.realtime [--runs 2] [--duration 10] [--out results] [--doc docs/performance.md | --no-doc]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

#: issue 18's criterion: the paced whole frame's p99 within 1.2 times the unpaced one's
P99_RATIO_LIMIT = 1.2
#: a run's flight after the trim [s]: 1200 frames at 120 Hz, enough for a p99 of 12 frames per run
DURATION_S = 10.0
BEGIN, END = "<!-- realtime:begin -->", "<!-- realtime:end -->"


def _frames_us(folder: Path) -> np.ndarray:
    import csv

    with (folder / "frames.csv").open() as fh:
        return np.array([float(r["frame_us"]) for r in csv.DictReader(fh)])


def fly(realtime: bool, duration_s: float, work: Path, fmu_cache: Path) -> dict:
    """One hover, paced or not: its summary and its frames' whole-frame times [µs]."""
    from jsbsim_bridge.scenario import find_scenario, load_scenario
    from jsbsim_bridge.sim import RunOptions, run

    out = work / ("paced" if realtime else "unpaced")
    opts = RunOptions(out=out, realtime=realtime, rotor="fmu", duration_s=duration_s, on_miss="count",
                      progress=False, fmu_cache=fmu_cache)  # fmt: skip
    summary = run(load_scenario(find_scenario("hover")), opts)
    if summary["exit_reason"] != "completed":
        raise RuntimeError(f"the {'paced' if realtime else 'unpaced'} hover did not complete: {summary['exit_reason']}")
    return {"summary": summary, "frame_us": _frames_us(out)}


def measure(runs: int = 2, duration_s: float = DURATION_S, fmu_cache: Path = Path("build") / "fmu") -> dict:
    """``runs`` unpaced and ``runs`` paced hovers, alternating; the pooled percentiles and the criteria."""
    pooled: dict[str, list[np.ndarray]] = {"unpaced": [], "paced": []}
    late, lateness, sched = 0, 0.0, None
    with tempfile.TemporaryDirectory(prefix="rotor_inflow_realtime_") as tmp:
        for k in range(runs):
            for realtime in (False, True):
                r = fly(realtime, duration_s, Path(tmp) / str(k), fmu_cache)
                pooled["paced" if realtime else "unpaced"].append(r["frame_us"])
                if realtime:
                    rt = r["summary"]["realtime"]
                    late += rt["late_frames"]
                    lateness = max(lateness, rt["max_lateness_us"])
                    sched = {k2: rt.get(k2) for k2 in ("scheduler", "cpu", "why")}
    stats = {}
    for kind, arrays in pooled.items():
        x = np.concatenate(arrays)
        stats[kind] = {"frames": int(x.size), "p50": float(np.percentile(x, 50)), "p99": float(np.percentile(x, 99)),
                       "max": float(x.max())}  # fmt: skip
    ratio = stats["paced"]["p99"] / stats["unpaced"]["p99"]
    return {"runs": runs, "duration_s": duration_s, "frame_us": stats, "p99_ratio": ratio,
            "late_frames": late, "max_lateness_us": lateness, "scheduling": sched,
            "met": {"p99_ratio": ratio <= P99_RATIO_LIMIT, "late": late == 0}}  # fmt: skip


def markdown(m: dict) -> str:
    from inflow_core.cli.tables import markdown_table

    rows = [[kind, str(s["frames"]), f"{s['p50']:.0f}", f"{s['p99']:.0f}", f"{s['max']:.0f}"]
            for kind, s in m["frame_us"].items()]  # fmt: skip
    table = markdown_table(["run", "frames", "whole frame p50 [µs]", "p99 [µs]", "max [µs]"], rows)
    s = m["scheduling"] or {}
    how = f"scheduler {s.get('scheduler')}, cpu {s.get('cpu')}" + (f" ({s['why']})" if s.get("why") else "")
    verdict = (f"Paced p99 / unpaced p99 = {m['p99_ratio']:.2f} (limit {P99_RATIO_LIMIT}: "
               f"{'met' if m['met']['p99_ratio'] else 'not met'}); frames later than 1 ms: {m['late_frames']} "
               f"(max lateness {m['max_lateness_us']:.0f} µs: {'met' if m['met']['late'] else 'not met'}); {how}.")
    return (f"`python -m bench.realtime`: {m['runs']} × (unpaced, paced) `hover` runs of {m['duration_s']:g} s, the "
            f"rotor FMU, (12, 8), alternating, frames pooled per kind.\n\n{table}\n\n{verdict}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.realtime", description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2, help="pairs of (unpaced, paced) runs (default 2)")
    ap.add_argument("--duration", type=float, default=DURATION_S, help=f"each flight [s] (default {DURATION_S:g})")
    ap.add_argument("--out", type=Path, default=Path("results"), help="writes realtime.json here")
    ap.add_argument("--doc", type=Path, default=Path("docs/performance.md"))
    ap.add_argument("--no-doc", action="store_true", help="leave the page alone")
    ap.add_argument("--fmu-cache", type=Path, default=Path("build") / "fmu")
    args = ap.parse_args(argv)
    if args.runs < 1 or not args.duration > 0:
        raise SystemExit(f"--runs {args.runs} --duration {args.duration}: allowed runs >= 1 and a duration > 0 s")
    m = measure(args.runs, args.duration, args.fmu_cache)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "realtime.json").write_text(json.dumps(m, indent=2) + "\n")
    text = markdown(m)
    print(text)
    if not args.no_doc:
        from inflow_core.cli.tables import replace_between

        replace_between(args.doc, BEGIN, END, text)
        print(f"wrote the table into {args.doc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
