"""``rotor-inflow fmu build``: registered into the core CLI through the ``rotor_inflow.commands`` entry point."""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

from inflow_core.errors import InflowConfigError

from .generate import DEFAULT_RADIUS_M, FmuSpec, Probe

#: limits of a probes file, which may come from anywhere: its size (a probe is ~50 bytes, so 1 MiB is 20 000 of
#: them), the probe count (each output probe adds four map rows of 136 states and three outputs), the wake probes
#: (each adds ~10 k tabulated points, most of a build's time and 11.3 MB of tables for (12, 8)), and a position's size
#: (1 km: beyond any aircraft; the field maps of points that far are zero to rounding anyway)
MAX_PROBES_FILE_BYTES = 1 << 20
MAX_PROBES = 256
MAX_WAKE_PROBES = 16
MAX_PROBE_DISTANCE_M = 1000.0


def read_probes(path: Path) -> tuple[Probe, ...]:
    """probes.toml: [[probe]] tables with name, x, y, z [m] in the hub frame (x nose, y right, z down).  An untrusted
    file: every error names the file, the probe and the key, and says what is allowed."""
    where = f"probes file {str(path)!r}"
    try:
        size = path.stat().st_size
        if size > MAX_PROBES_FILE_BYTES:
            raise InflowConfigError(f"{where} is {size} bytes; at most {MAX_PROBES_FILE_BYTES} are read")
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise InflowConfigError(f"cannot read {where}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InflowConfigError(f"{where} is not UTF-8 text: {exc.reason} at byte {exc.start}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InflowConfigError(f"{where} is not valid TOML: {exc}") from None
    unknown = set(data) - {"probe"}
    if unknown:
        raise InflowConfigError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: probe")
    entries = data.get("probe", [])
    if not isinstance(entries, list):
        raise InflowConfigError(f"{where}: probe must be an array of tables ([[probe]]), got {type(entries).__name__}")
    if len(entries) > MAX_PROBES:
        raise InflowConfigError(f"{where}: {len(entries)} probes; at most {MAX_PROBES}")
    probes = []
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise InflowConfigError(f"{where}: probe[{i}] must be a table with name, x, y, z")
        missing = {"name", "x", "y", "z"} - set(entry)
        extra = set(entry) - {"name", "x", "y", "z"}
        if missing or extra:
            raise InflowConfigError(f"{where}: probe[{i}] keys missing {sorted(missing)} / unknown {sorted(extra)}")
        if not isinstance(entry["name"], str):
            raise InflowConfigError(f"{where}: probe[{i}].name must be a string, got {entry['name']!r}")
        coords = []
        for key in ("x", "y", "z"):
            v = entry[key]
            label = f"{where}: probe[{i}] ({entry['name']!r}).{key} = {v!r}"
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InflowConfigError(f"{label} must be a number [m]")
            if not math.isfinite(v) or abs(v) > MAX_PROBE_DISTANCE_M:
                raise InflowConfigError(f"{label} must be a finite number within ±{MAX_PROBE_DISTANCE_M:g} m")
            coords.append(float(v))
        probes.append(Probe(entry["name"], *coords))
    n_wake = sum(p.z > 0 for p in probes)
    if n_wake > MAX_WAKE_PROBES:
        raise InflowConfigError(f"{where}: {n_wake} probes below the disk (z > 0); at most {MAX_WAKE_PROBES}")
    return tuple(probes)


def read_rotor(path: Path):
    """The rotor description of ``--rotor``: a file, or a shipped rotor's bare name (``ah1s``, ``elliott``);
    inflow_core.rotor.load.load_rotor, whose every error names the file."""
    from inflow_core.rotor.load import find_rotor, load_rotor

    return load_rotor(find_rotor(path))


def register(sub) -> None:
    p = sub.add_parser("fmu", help="FMI co-simulation export")
    fsub = p.add_subparsers(dest="fmu_command", required=True, metavar="ACTION")
    b = fsub.add_parser("build", help="build a native FMI co-simulation FMU")
    b.add_argument("--fmi", type=int, default=3, help="FMI version (3)")
    b.add_argument("--odd", type=int, default=12, help="highest odd harmonic M_o (default 12)")
    b.add_argument("--even", default="8", help="highest even harmonic M_e or 'none' (default 8)")
    b.add_argument("--probes", type=Path, help="probes.toml: [[probe]] name, x, y, z [m], hub frame")
    b.add_argument("--step", type=float, default=0.001, help="fixed internal step [s] (default 0.001)")
    b.add_argument("--radius", type=float, default=None,
                   help="rotor radius R [m] (default 6.7056, the AH-1S: 22 ft; with --rotor, the rotor's)")
    b.add_argument("--blades", type=int, default=None,
                   help="blades N_b of the blade_normal_force input (0: no such input; at most 8; default 2)")
    b.add_argument("--blade-stations", type=int, default=None,
                   help="stations per blade of the blade_normal_force input (2 to 64; default 16)")
    b.add_argument("--rotor", type=Path, default=None,
                   help="rotor.toml or a shipped rotor's name (ah1s, elliott): build the rotor FMU, the rotor's blades "
                        "and hub coupled to the inflow in every internal step (docs/rotor_fmu.md); the rotor fixes "
                        "the blades and the radius")
    b.add_argument("--ground", action="store_true",
                   help="the ground plane's inputs ground_height and ground_normal_x/y/z (docs/theory.md §7.5; the "
                        "image's tables take about 3.5 min of numpy at (12, 8))")
    b.add_argument("--out", type=Path, required=True, help="output .fmu")
    b.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    b.set_defaults(execute=run_build)
    doc = fsub.add_parser("doc", help="the FMU's user documentation with its variable table (docs/fmu.md)")
    doc.add_argument("--out", type=Path, help="write here (default: standard output)")
    doc.add_argument("--rotor", action="store_true", help="the rotor FMU's documentation (docs/rotor_fmu.md)")
    doc.set_defaults(execute=_run_doc)
    sk = fsub.add_parser("soak", help="many steps through a seeded random flight history, twice (bit-identical)")
    sk.add_argument("--fmu", type=Path, required=True, help="the .fmu to soak")
    sk.add_argument("--steps", type=int, default=1_000_000, help="internal steps per run (default 10^6)")
    sk.add_argument("--seed", type=int, default=1, help="seed of the flight history (default 1)")
    sk.add_argument("--out", type=Path, default=None, help="write the JSON result here too")
    sk.set_defaults(execute=_run_soak)


def _run_soak(args) -> int:
    from .soak import run

    if args.steps < 1:
        raise InflowConfigError(f"--steps must be >= 1, got {args.steps}")
    return run(args)


def _run_doc(args) -> int:
    from .doc import render_doc, render_rotor_doc

    text = render_rotor_doc() if args.rotor else render_doc()
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def run_build(args) -> int:
    from .build import build_fmu

    even = None if str(args.even).lower() == "none" else args.even
    try:
        even = None if even is None else int(even)
    except ValueError:
        raise InflowConfigError(f"--even {args.even!r} must be an integer or 'none'") from None
    probes = read_probes(args.probes) if args.probes else ()
    if args.rotor is not None:
        given = [f"--{k.replace('_', '-')}" for k in ("blades", "blade_stations", "radius")
                 if getattr(args, k) is not None]  # fmt: skip
        if given:
            raise InflowConfigError(f"{' and '.join(given)} cannot be used with --rotor: the rotor file "
                                    f"{str(args.rotor)!r} fixes its blades, elements and radius")  # fmt: skip
        spec = FmuSpec(odd=args.odd, even=even, step_s=args.step, probes=probes, rotor=read_rotor(args.rotor),
                       ground=args.ground)  # fmt: skip
    else:
        spec = FmuSpec(odd=args.odd, even=even, step_s=args.step, probes=probes,
                       radius_m=DEFAULT_RADIUS_M if args.radius is None else args.radius, blades=args.blades,
                       blade_stations=16 if args.blade_stations is None else args.blade_stations,
                       ground=args.ground)  # fmt: skip
    path = build_fmu(spec, args.out, fmi=args.fmi, show_progress=False if args.quiet else None)
    print(f"wrote {path} (token {spec.token()})", file=sys.stderr)
    return 0
