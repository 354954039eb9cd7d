"""``rotor-inflow demo``: the exact velocity profiles of the paper's Figs. 6–7 (until the JSBSim run exists).

Elliptic loading (τ_1^0 = 1), steady, linear mode, on y = 0: on the disk (z = 0), one radius above (z = −1) and one
radius below (z = +1, against x0, the distance from the centre of the skewed wake, x = x0 − tan χ).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ..exact import exact_velocity
from ..loading import Loading
from .field import write_velocity_csv

SKEWS_DEG = (15.0, 30.0, 60.0, 75.0)
LEVELS = (("on", 0.0), ("above", -1.0), ("below", 1.0))


def profile_points(skew_deg: float, z: float, count: int = 121) -> tuple[np.ndarray, np.ndarray]:
    """(x0, points) on y = 0 at depth z; below the disk x0 is measured from the wake centre x = −z tan χ."""
    x0 = np.linspace(-3.0, 3.0, count)
    shift = -z * math.tan(math.radians(skew_deg)) if z > 0 else 0.0
    pts = np.column_stack([x0 + shift, np.zeros_like(x0), np.full_like(x0, z)])
    return x0, pts


def register(sub) -> None:
    p = sub.add_parser("demo", help="write the demo results (exact profiles of the paper's Figs. 6-7)")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results)")
    p.add_argument("--count", type=int, default=121, help="points per profile (default 121)")
    p.set_defaults(execute=run)


def run(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    loading = Loading.elliptic()
    written = []
    fig, axes = plt.subplots(len(LEVELS), 2, figsize=(11, 10), sharex=True)
    for skew in SKEWS_DEG:
        for row, (name, z) in enumerate(LEVELS):
            x0, pts = profile_points(skew, z, args.count)
            vel = exact_velocity(pts, loading, math.radians(skew)).velocity
            path = out / f"exact_elliptic_chi{skew:g}_{name}.csv"
            write_velocity_csv(path, pts, vel)
            written.append(path)
            for col, (k, label) in enumerate(((0, "u (x-velocity)"), (2, "w = λ (inflow, down)"))):
                ax = axes[row, col]
                ax.plot(x0, vel[:, k], label=f"χ = {skew:g}°")
                ax.set_title(f"{label}, {name} the disk (z = {z:+g} R)")
                ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("x [R] (upstream +; below the disk: x0 from the wake centre)")
    for ax in axes[:, 0]:
        ax.set_ylabel("velocity / V∞")
    axes[0, 0].legend()
    fig.suptitle("Exact linear potential-flow solution, elliptic loading τ_1^0 = 1, steady (HP17 Figs. 6-7)")
    fig.tight_layout()
    png = out / "exact_elliptic_profiles.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    print(f"wrote {len(written)} CSV profiles and {png} to {out}/", file=sys.stderr)
    for p in written + [png]:
        print(p)
    return 0
