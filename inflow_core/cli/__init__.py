"""The ``rotor-inflow`` command line.  Each subcommand lives in its own module with its own parser.

Later packages (the FMU export, the JSBSim bridge) add subcommands through the entry-point group
``rotor_inflow.commands`` (a callable taking the subparsers object), so the core never imports them.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points

from .. import __version__
from ..errors import InflowError
from . import accuracy, demo, field, fs_accuracy, paper

EXIT_USAGE = 2  # bad input: the message names the value (argparse uses 2 too)

BANNER = """\
rotor-inflow: finite-state inflow for lifting rotors, and the exact potential-flow solution.

examples:
  rotor-inflow field --model exact --line=-2,0,0:2,0,0:41 --skew 30 --tau 0,1=1 --out disk.csv
  rotor-inflow field --model exact --points P.csv --skew 60 --omega 1 --tau 0,1=1 --tau 1,2,s=0.2 --out o.csv
  rotor-inflow demo --out results
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rotor-inflow", description=BANNER, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"rotor-inflow {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    field.register(sub)
    demo.register(sub)
    accuracy.register(sub)
    fs_accuracy.register(sub)
    paper.register(sub)
    for ep in entry_points(group="rotor_inflow.commands"):
        ep.load()(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.execute(args) or 0)
    except InflowError as exc:
        print(f"rotor-inflow {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
