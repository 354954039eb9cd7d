"""``python -m bench`` (``make bench``): run the harness, write results/bench.json, bench.md and bench_scaling.png,
and put the table into docs/performance.md between its markers (the rest of that page is left as it is).

    python -m bench [--quick] [--json] [--out results] [--doc docs/performance.md | --no-doc] [--fmu-cache build/fmu]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

#: the two lines of docs/performance.md between which the bench writes its table
BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"


def _split(doc: Path) -> tuple[str, str]:
    """The page before BEGIN (included) and from END (included) on; a clear error when the markers are not there."""
    try:
        text = doc.read_text()
    except OSError as exc:
        raise SystemExit(f"cannot read {doc}: {exc.strerror}; give --doc PATH or --no-doc") from None
    n_begin, n_end = text.count(BEGIN), text.count(END)
    if n_begin != 1 or n_end != 1 or text.index(BEGIN) > text.index(END):
        raise SystemExit(f"{doc} must hold the line {BEGIN} once and, after it, the line {END} once "
                         f"(found {n_begin} and {n_end}); give --doc PATH or --no-doc")  # fmt: skip
    head, rest = text.split(BEGIN)
    return head + BEGIN, END + rest.split(END)[1]


def replace_between_markers(doc: Path, table: str) -> None:
    """Replace what lies between BEGIN and END in ``doc`` by ``table``; nothing else of the page changes."""
    head, tail = _split(doc)
    doc.write_text(f"{head}\n{table.rstrip()}\n{tail}")


def main(argv: list[str] | None = None) -> int:
    from .bench import run

    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run (under a minute), without the rotor FMU")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    parser.add_argument("--doc", type=Path, default=Path("docs/performance.md"),
                        help=f"page whose {BEGIN} ... {END} lines get the table between them")  # fmt: skip
    parser.add_argument("--no-doc", action="store_true", help="write the results only, leave the page alone")
    parser.add_argument("--fmu-cache", type=Path, default=Path("build") / "fmu",
                        help="the rotor FMUs' builds by token (default build/fmu, shared with the bridge)")  # fmt: skip
    args = parser.parse_args(argv)
    if not args.no_doc:
        _split(args.doc)  # the markers are checked before the run, not after its minutes
    table = run(args)
    if not args.no_doc:
        replace_between_markers(args.doc, table)
        print(f"wrote the table into {args.doc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
