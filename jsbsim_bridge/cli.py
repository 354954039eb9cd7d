"""``rotor-inflow sim``: registered into the CLI through the ``rotor_inflow.commands`` entry points."""

from __future__ import annotations

import math
import sys
from pathlib import Path

#: --rotor-step outside this is refused [s]: below 0.1 ms a 120 Hz frame takes over 80 internal steps; above 50 ms
#: (the 20 Hz frame) the blade-passage harmonics of any rotor are lost
ROTOR_STEP_RANGE_S = (1e-4, 0.05)


def register(sub) -> None:
    p = sub.add_parser("sim", help="fly a scenario: JSBSim's AH-1S with the inflow FMU each frame")
    p.add_argument("scenario", help="a shipped scenario's name (hover, level_60kt, ...) or a path to a .toml")
    p.add_argument("--out", type=Path, default=None, help="output folder (default results/sim/NAME)")
    p.add_argument("--budget-us", type=float, default=None, help="hard budget of the inflow step [µs]")
    p.add_argument("--on-miss", choices=("fail", "count"), default=None, help="at a budget miss: stop or count")
    p.add_argument("--realtime", action="store_true", help="pace the frames to the wall clock")
    p.add_argument("--flightgear", metavar="HOST:PORT", help="send FlightGear native-FDM packets")
    p.add_argument("--pilot-udp", type=int, metavar="PORT", help="pilot input: FlightGear generic-protocol UDP")
    p.add_argument("--odd", type=int, default=12, help="highest odd harmonic M_o (default 12)")
    p.add_argument("--even", default="8", help="highest even harmonic M_e or 'none' (default 8)")
    p.add_argument("--coupling", choices=("fmu", "identity"), default="fmu",
                   help="fmu: the FMU's wake drives the downwash; identity: FGRotor's own (the stock aircraft)")
    p.add_argument("--rotor", choices=("fgrotor", "blade-element", "fmu"), default=None,
                   help="the main rotor: the rotor FMU (blades and inflow in one compiled step; the default with "
                        "--coupling fmu), JSBSim's FGRotor (the stock aircraft; the default with --coupling identity), "
                        "or the bridge's Python blade elements in the FMU's inflow")  # fmt: skip
    p.add_argument("--rotor-step", type=float, default=None, metavar="S",
                   help=f"the rotor FMU's internal step [s] (default {_rotor_step_default():g}: its accuracy and cost, "
                        "docs/bridge.md)")  # fmt: skip
    p.add_argument("--no-ground", action="store_true",
                   help="no ground under the main rotor (FGRotor's ground effect off, the rotor FMU fed no ground): "
                        "the reference out of ground effect at the same height")  # fmt: skip
    p.add_argument("--vrs", choices=("baseline", "empirical"), default=None,
                   help="the rotor FMU's mass-flow law through the vortex-ring state: Johnson's baseline or empirical "
                        "curve (default: momentum theory; docs/theory.md §7.6)")  # fmt: skip
    p.add_argument("--duration", type=float, default=None, help="override the scenario's duration [s]")
    p.add_argument("--quiet", action="store_true",
                   help="no progress of the trim and the flight on stderr (shown only on a terminal anyway)")
    p.set_defaults(execute=run_sim)
    c = sub.add_parser("compare", help="plot several sim runs against each other (their output folders)")
    c.add_argument("runs", nargs="+", metavar="LABEL=FOLDER", help="a label and a run's output folder")
    c.add_argument("--out", type=Path, required=True, help="the PNG to write")
    c.set_defaults(execute=run_compare)
    from .trim_table import register as register_trim_table

    register_trim_table(sub)
    from .ground_flights import register as register_ground_effect

    register_ground_effect(sub)
    r = sub.add_parser("rotors", help="fly scenarios with FGRotor and with the blade-element rotor, compared")
    r.add_argument("scenarios", nargs="*", help="scenario names (default: all the shipped ones)")
    r.add_argument("--odd", type=int, default=4, help="highest odd harmonic M_o (default 4)")
    r.add_argument("--even", default="2", help="highest even harmonic M_e or 'none' (default 2)")
    r.add_argument("--out", type=Path, default=Path("results") / "rotors", help="output folder")
    r.add_argument("--rotors", default="fgrotor,blade-element",
                   help="the main rotors flown, comma-separated (default fgrotor,blade-element; also fmu)")  # fmt: skip
    r.set_defaults(execute=run_rotors)


def _rotor_step_default() -> float:
    from .rotor_fmu_kind import ROTOR_STEP_S

    return ROTOR_STEP_S


def run_compare(args) -> int:
    from inflow_core.errors import InflowConfigError

    from .plots import compare_runs

    runs = {}
    for item in args.runs:
        label, sep, folder = item.partition("=")
        if not sep or not label or not (Path(folder) / "frames.csv").is_file():
            raise InflowConfigError(f"{item!r}: expected LABEL=FOLDER with FOLDER/frames.csv from rotor-inflow sim")
        runs[label] = Path(folder)
    print(compare_runs(runs, args.out))
    return 0


def _even(value):
    from inflow_core.errors import InflowConfigError

    if str(value).lower() == "none":
        return None
    try:
        return int(value)
    except ValueError:
        raise InflowConfigError(f"--even {value!r} must be an integer or 'none'") from None


def run_rotors(args) -> int:
    from inflow_core.errors import InflowConfigError

    from .rotor_kinds import ROTOR_KINDS
    from .rotors import compare_rotors, markdown
    from .scenario import available_scenarios, find_scenario

    names = args.scenarios or available_scenarios()
    for name in names:
        find_scenario(name)  # an unknown name fails before any flight
    rotors = tuple(r.strip() for r in getattr(args, "rotors", "fgrotor,blade-element").split(","))
    if not rotors or any(r not in ROTOR_KINDS for r in rotors):
        raise InflowConfigError(f"--rotors {args.rotors!r}: allowed a comma-separated list of {', '.join(ROTOR_KINDS)}")
    rows = compare_rotors(names, args.out, odd=args.odd, even=_even(args.even), rotors=rotors)
    print(markdown(rows))
    print(f"figures and rotors.md in {args.out}/", file=sys.stderr)
    return 0 if all(r["exit"] == "completed" for r in rows) else 1


def run_sim(args) -> int:
    from inflow_core.errors import InflowConfigError

    from .scenario import find_scenario, load_scenario
    from .sim import RunOptions, run, summary_text

    scenario = load_scenario(find_scenario(args.scenario))
    even = _even(args.even)
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise InflowConfigError(f"--duration {args.duration!r}: allowed a finite number > 0 [s]")
    out = args.out if args.out is not None else Path("results") / "sim" / scenario.name
    quiet = getattr(args, "quiet", False)  # a namespace made by a caller, without the option: not quiet
    rotor = args.rotor if args.rotor is not None else ("fmu" if args.coupling == "fmu" else "fgrotor")
    step = getattr(args, "rotor_step", None)
    lo, hi = ROTOR_STEP_RANGE_S
    if step is not None and not (rotor == "fmu" and lo <= step <= hi):
        raise InflowConfigError(f"--rotor-step {step!r}: allowed a step in [{lo:g}, {hi:g}] s, with the rotor FMU "
                                "(--rotor fmu)")  # fmt: skip
    opts = RunOptions(out=out, budget_us=args.budget_us, on_miss=args.on_miss, realtime=args.realtime,
                      flightgear=args.flightgear, pilot_udp_port=args.pilot_udp, odd=args.odd, even=even,
                      mode=args.coupling, rotor=rotor, duration_s=args.duration,
                      progress=False if quiet else None, ground=not getattr(args, "no_ground", False))  # fmt: skip
    if step is not None:
        opts.rotor_step_s = step
    vrs = getattr(args, "vrs", None)
    if vrs is not None and rotor != "fmu":
        raise InflowConfigError(f"--vrs {vrs}: a mass-flow law of the rotor FMU (--rotor fmu), not of {rotor}")
    opts.vrs = vrs
    summary = run(scenario, opts)
    print(summary_text(summary, out))
    if "save_error" in summary:
        print(summary["save_error"], file=sys.stderr)
    return 0 if summary["exit_reason"] == "completed" and "save_error" not in summary else 1
