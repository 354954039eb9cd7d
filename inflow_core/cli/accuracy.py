"""``rotor-inflow exact-accuracy``: error of the exact solver against quadrature order, and its cost per point.

The reference is the same solver with a 32-node rule and twice the reach; the test-suite separately checks it
against an independent closed-form/QUADPACK solution (tests/test_exact.py).  Errors are max |Δv| over a fixed set
of points on, above and below the disk (inside and outside the wake), relative to the largest |v| of the set.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..exact import QuadratureRule, exact_velocity
from ..loading import Loading
from ..spheroidal import Mode
from .tables import markdown_table

ORDERS = (4, 6, 8, 12, 16, 24)


def sample_points(count: int = 60, seed: int = 11) -> np.ndarray:
    """Points in the box |x|, |y| <= 2, −1.5 <= z <= 1.5 (rotor frame), plus a row on the disk, away from the edge."""
    rng = np.random.default_rng(seed)
    box = np.column_stack([rng.uniform(-2, 2, count), rng.uniform(-2, 2, count), rng.uniform(-1.5, 1.5, count)])
    disk = np.column_stack([np.linspace(-0.9, 0.9, 10), np.zeros(10), np.zeros(10)])
    pts = np.vstack([box, disk])
    rho = np.hypot(pts[:, 0], pts[:, 1])
    keep = np.hypot(rho - 1.0, pts[:, 2]) > 0.05  # "away from the edge": the tabulated error is the smooth-region one
    return pts[keep]


def accuracy_table(orders=ORDERS, omegas=(0.0, 1.0), skew_deg: float = 45.0) -> list[dict]:
    loading = Loading({Mode(0, 1): 1.0, Mode(1, 2): 0.5, Mode(2, 3, "s"): 0.3})
    pts = sample_points()
    chi = math.radians(skew_deg)
    rows = []
    for omega in omegas:
        ref = exact_velocity(
            pts, loading, chi, omega, rule=QuadratureRule(order=32, reach=80.0, asymptotic_kw=160.0)
        ).velocity
        peak = float(np.max(np.abs(ref)))
        for order in orders:
            rule = QuadratureRule(order=order)
            t0 = time.perf_counter()
            res = exact_velocity(pts, loading, chi, omega, rule=rule)
            cost = (time.perf_counter() - t0) / len(pts)
            rows.append(
                {
                    "omega": omega,
                    "order": order,
                    "max_rel_error": float(np.max(np.abs(res.velocity - ref)) / peak),
                    "nodes_per_point": res.nodes_per_point,
                    "ms_per_point": 1e3 * cost,
                }
            )
    return rows


def markdown(rows: list[dict]) -> str:
    header = ["ω", "nodes per panel", "max error / peak", "nodes per point", "cost per point [ms]"]
    return markdown_table(header, [[f"{r['omega']:g}", f"{r['order']}", f"{r['max_rel_error']:.1e}",
                                    f"{r['nodes_per_point']:.0f}", f"{r['ms_per_point']:.2f}"] for r in rows])


def register(sub) -> None:
    p = sub.add_parser("exact-accuracy", help="error of the exact solver against quadrature order, and its cost")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    p.add_argument("--quick", action="store_true", help="orders 4 and 16 only, steady only")
    p.set_defaults(execute=run)


def run(args) -> int:
    rows = accuracy_table(orders=(4, 16), omegas=(0.0,)) if args.quick else accuracy_table()
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "exact_accuracy.json").write_text(json.dumps(rows, indent=2))
    table = markdown(rows)
    (args.out / "exact_accuracy.md").write_text(table + "\n")
    print(table)
    print(f"wrote {args.out / 'exact_accuracy.json'} and {args.out / 'exact_accuracy.md'}", file=sys.stderr)
    return 0
