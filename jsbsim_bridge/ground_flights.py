"""``rotor-inflow ground-effect``: the flights near the ground, each main rotor's power against its height.

Each of :data:`GROUND_SCENARIOS` (``hover_ige``, ``takeoff``, ``landing``) is flown with each of :data:`ROTORS`
(FGRotor with its own scalar ground effect, the rotor FMU with the ground plane of its inflow and blades) twice: with
the ground, and without it (``RunOptions.ground`` False, ``--no-ground``: FGRotor's ``<groundeffectexp>`` 0, the
rotor FMU fed no ground plane).  The flight without the ground is the reference out of ground effect at the same
height, density, weight and manoeuvre, so the ratio of the two powers is the ground's effect alone.

The table (:func:`markdown`), per scenario and rotor, in the window of :data:`WINDOWS_S` (each scenario's hover
nearest the ground): the hub's height z above the terrain (``ground_height_m``, ``ground.py``) and z/R, the main
rotor's power with the ground and without, their ratio, and the ratios expected at constant thrust: Cheeseman &
Bennett's (the image source of a rotor in hover, [CB55]) and the inflow core's own steady hover (its image,
docs/validation.md's hover table) give the induced power's ratio r_i, so the whole power's is 1 − (1 − r_i) P_i/P,
with P_i = T v_i the induced power of the flight without the ground (the profile power unchanged).
Both rotors hold the same height and attitude in both flights (the pilot), so the thrust is the weight's in both.

Each power is a Hann-weighted mean over its window (``trim.hann_weights``): the rotor FMU's two-bladed rotor's
shaft power has a 2/rev part of about ±70 % of its mean, which the window's leakage would otherwise leave in.

Figures: ``ground_effect_power.png`` (each scenario's power against the hub's height, both rotors, with and without
the ground; the power a Hann-weighted mean over 1 s, SMOOTH_S) and ``ground_effect_ratio.png`` (the take-off's power
ratio against z/R with Cheeseman & Bennett's).  ``--doc FILE`` rewrites the table between
``<!-- ground-effect:begin -->`` and ``<!-- ground-effect:end -->`` (docs/validation.md).
[CB55]: inflow_core.references.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from inflow_core.errors import InflowConfigError

from .frame_outputs import FTLBF_S_KW
from .units import FT_M

GROUND_SCENARIOS = ("hover_ige", "takeoff", "landing")
ROTORS = ("fgrotor", "fmu")
#: each scenario's window [s] of the hover nearest the ground: hover_ige after the start's settling, the take-off's
#: hover at 1 ft skid height before the climb starts at 3 s, the landing's last 15 s (the hover at 5 ft)
WINDOWS_S = {"hover_ige": (5.0, 20.0), "takeoff": (0.5, 3.0), "landing": (55.0, 70.0)}
BEGIN, END = "<!-- ground-effect:begin -->", "<!-- ground-effect:end -->"
COLUMNS = ("t_s", "ground_height_m", "main_power_kw", "main_thrust_lbf", "fg_vi_fps", "lambda_0", "rotor_rpm", "h_ft",
           "vc_kt", "u_fps", "v_fps", "w_fps")  # fmt: skip


def read_frames(path: Path) -> dict[str, np.ndarray]:
    """The columns of a run's frames.csv that this module reads."""
    import csv

    with Path(path).open() as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise InflowConfigError(f"{path}: no frames")
    return {c: np.array([float(r[c]) for r in rows]) for c in COLUMNS}


def window_mean(t: np.ndarray, y: np.ndarray, window: tuple[float, float]) -> float:
    """The Hann-weighted mean of y over the frames with t in [lo, hi] (module docstring)."""
    from .trim import hann_weights

    m = (t >= window[0]) & (t <= window[1])
    if m.sum() < 3:
        raise InflowConfigError(f"the window {window} s holds {int(m.sum())} frames: the flight is too short")
    return float(np.dot(hann_weights(int(m.sum())), y[m]))


def cheeseman_bennett(z_over_r):
    """1 − (R/4z)²: the induced power's ratio in ground effect at constant thrust ([CB55], hover)."""
    return 1.0 - (0.25 / np.asarray(z_over_r, float)) ** 2


def core_hover_ratio(z_over_r: float, odd: int = 12, even: int | None = 8, ct: float = 0.008) -> float:
    """The inflow core's own induced-power ratio IGE/OGE at constant thrust in a steady hover at hub height
    z/R (its ground image, docs/theory.md §7.5; the computation of docs/validation.md's hover table,
    ``inflow_core.cli.ground_validation``, whose ratios scale out of C_T)."""
    from inflow_core.ground import ground_geometry
    from inflow_core.model import FiniteStateModel

    model = FiniteStateModel(odd, even)
    tau = model.tau_from_rotor_coefficients(ct)
    a0 = model.steady_rotor(*tau, 0.0, 0.0)
    g0 = (model.cos.M_NH @ a0[0], model.sin.M_NH @ a0[1])
    a = model.steady_rotor(*tau, 0.0, 0.0, ground_height=z_over_r)
    g = (model.cos.M_NH @ a[0], model.sin.M_NH @ a[1])
    dg = model.ground_interference().terms(*g, ground_geometry(z_over_r))
    return float(model.induced_power(*tau, g[0] + dg[0], g[1] + dg[1]) / model.induced_power(*tau, *g0))


def induced_power_kw(d: dict[str, np.ndarray], rotor: str, radius_m: float) -> np.ndarray:
    """T v_i [kW] per frame: FGRotor's own thrust and induced velocity; the rotor FMU's thrust and its uniform
    inflow state λ_0 Ω R (in hover the mean induced inflow)."""
    if rotor == "fgrotor":
        v_fps = d["fg_vi_fps"]
    else:
        v_fps = d["lambda_0"] * d["rotor_rpm"] * (2.0 * np.pi / 60.0) * radius_m / FT_M
    return d["main_thrust_lbf"] * v_fps * FTLBF_S_KW


def ground_row(scenario: str, rotor: str, on: dict, off: dict, radius_m: float, odd: int = 12,
               even: int | None = 8, window: tuple[float, float] | None = None) -> dict:  # fmt: skip
    """The table's row of one scenario and rotor from its flights with the ground (``on``) and without (``off``):
    the powers in the window (default :data:`WINDOWS_S`), and the ratios expected on the induced share P_i/P of
    Cheeseman & Bennett's and of the inflow core's own hover (:func:`core_hover_ratio`, this truncation)."""
    w = WINDOWS_S[scenario] if window is None else window
    z = window_mean(on["t_s"], on["ground_height_m"], w)
    p_on, p_off = window_mean(on["t_s"], on["main_power_kw"], w), window_mean(off["t_s"], off["main_power_kw"], w)
    share = window_mean(off["t_s"], induced_power_kw(off, rotor, radius_m), w) / p_off
    cb, core = float(cheeseman_bennett(z / radius_m)), core_hover_ratio(z / radius_m, odd, even)
    return {"scenario": scenario, "rotor": rotor, "window_s": list(w), "hub_height_m": z, "z_over_r": z / radius_m,
            "power_ground_kw": p_on, "power_no_ground_kw": p_off, "ratio": p_on / p_off, "induced_share": share,
            "cb_induced": cb, "cb_power": 1.0 - (1.0 - cb) * share, "core_induced": core,
            "core_power": 1.0 - (1.0 - core) * share}  # fmt: skip


def markdown(rows: list[dict]) -> str:
    from inflow_core.cli.tables import markdown_table

    names = {"fgrotor": "FGRotor", "fmu": "rotor FMU"}
    body = [[r["scenario"], names.get(r["rotor"], r["rotor"]), f"{r['window_s'][0]:g}–{r['window_s'][1]:g}",
             f"{r['hub_height_m']:.2f} ({r['z_over_r']:.3f})", f"{r['power_ground_kw']:.0f}",
             f"{r['power_no_ground_kw']:.0f}", f"**{r['ratio']:.3f}**", f"{r['induced_share']:.2f}",
             f"{r['cb_induced']:.3f} → {r['cb_power']:.3f}", f"{r['core_induced']:.3f} → {r['core_power']:.3f}"]
            for r in rows]  # fmt: skip
    return markdown_table(["scenario", "rotor", "window [s]", "hub z [m] (z/R)", "P ground [kW]", "P no ground [kW]",
                           "ratio", "P_i/P", "C&B 1 − (R/4z)² → on P_i", "core's hover → on P_i"], body)  # fmt: skip


#: the figures' smoothing [s]: a centred Hann-weighted mean over 1 s (5.4 revolutions), which takes the rotor FMU's
#: 2/rev swing of ±70 % down to a few kW (a plain mean over one revolution of 22.2 frames leaves ±40 kW)
SMOOTH_S = 1.0


def smooth(y: np.ndarray, n: int) -> np.ndarray:
    """The centred Hann-weighted mean over n frames; NaN where the window would reach past the ends."""
    from .trim import hann_weights

    out = np.full(y.shape, np.nan)
    if y.size >= n:
        out[n // 2 : n // 2 + y.size - n + 1] = np.convolve(y, hann_weights(n)[::-1], mode="valid")
    return out


def plot(flights: dict, rows: list[dict], out: Path, radius_m: float, rate_hz: int = 120) -> list[Path]:
    """ground_effect_power.png and ground_effect_ratio.png (module docstring); ``flights[scenario][rotor][ground]``
    the frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"fgrotor": "tab:blue", "fmu": "tab:red"}
    names = {"fgrotor": "FGRotor", "fmu": "rotor FMU"}
    n = int(round(SMOOTH_S * rate_hz))
    scenarios = list(flights)
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 4.2), squeeze=False)
    for ax, sc in zip(axes[0], scenarios, strict=True):
        for rotor, by_ground in flights[sc].items():
            for ground, style in ((True, "-"), (False, "--")):
                d = by_ground[ground]
                ax.plot(d["ground_height_m"] / radius_m, smooth(d["main_power_kw"], n), style,
                        color=colours.get(rotor), lw=1.0,
                        label=f"{names.get(rotor, rotor)}, {'ground' if ground else 'no ground'}")  # fmt: skip
        ax.set_title(sc)
        if sc == "hover_ige":
            ax.set_xlim(0.6, 1.1)  # a hover: one height, the two flights' powers apart
        ax.set_xlabel("hub height above the terrain z/R")
        ax.set_ylabel("main-rotor power [kW] (mean over 1 s)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    paths = [out / "ground_effect_power.png"]
    fig.savefig(paths[0], dpi=110)
    plt.close(fig)
    if "takeoff" in flights:
        fig, ax = plt.subplots(figsize=(6, 4.2))
        zr = np.linspace(0.5, 3.2, 200)
        ax.plot(zr, cheeseman_bennett(zr), "k-", lw=1.0, label="C&B 1 − (R/4z)² (induced power)")
        for rotor, by_ground in flights["takeoff"].items():
            on, off = by_ground[True], by_ground[False]
            m = min(on["t_s"].size, off["t_s"].size)
            ratio = smooth(on["main_power_kw"][:m], n) / smooth(off["main_power_kw"][:m], n)
            ax.plot(on["ground_height_m"][:m] / radius_m, ratio, color=colours.get(rotor), lw=1.0,
                    label=f"{names.get(rotor, rotor)}: P ground / P no ground")  # fmt: skip
            share = next((r["induced_share"] for r in rows if r["scenario"] == "takeoff" and r["rotor"] == rotor), None)
            if share is not None:
                ax.plot(zr, 1.0 - (1.0 - cheeseman_bennett(zr)) * share, ":", color=colours.get(rotor), lw=1.0,
                        label=f"C&B on its induced share {share:.2f}")  # fmt: skip
        ax.set_xlabel("hub height above the terrain z/R")
        ax.set_ylabel("power ratio at the same height and manoeuvre")
        ax.set_title("takeoff: power with the ground / without (1 s means)", fontsize=10)
        ax.set_ylim(0.8, 1.05)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        paths.append(out / "ground_effect_ratio.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


def _reusable(folder: Path, scenario_file: Path, truncation: list) -> bool:
    """An earlier flight in ``folder`` that completed with this truncation after the scenario file last changed."""
    summary = folder / "summary.json"
    if not (summary.is_file() and (folder / "frames.csv").is_file()):
        return False
    s = json.loads(summary.read_text())
    return (s.get("exit_reason") == "completed" and s.get("truncation") == truncation
            and summary.stat().st_mtime > scenario_file.stat().st_mtime)  # fmt: skip


def fly(scenarios, out: Path, odd: int = 12, even: int | None = 8, rotors=ROTORS, fmu_cache: Path | None = None,
        duration_s: float | None = None, progress: bool | None = False,
        reuse: bool = False) -> tuple[list[dict], dict]:  # fmt: skip
    """Fly each scenario with each rotor, with the ground and without, into out/NAME/ROTOR/{ground,no_ground};
    return the table's rows and the frames (``flights[scenario][rotor][ground]``).  ``reuse``: a flight already in
    its folder, completed with this truncation after its scenario file last changed, is read instead of flown."""
    from .aircraft import rotor_geometry
    from .scenario import find_scenario, load_scenario
    from .sim import RunOptions, run

    radius_m = rotor_geometry().radius_ft * FT_M
    rows, flights = [], {}
    for name in scenarios:
        path = find_scenario(name)
        scenario = load_scenario(path)
        if scenario.name not in WINDOWS_S:
            raise InflowConfigError(f"scenario {scenario.name!r}: allowed {', '.join(WINDOWS_S)} (a window each)")
        for rotor in rotors:
            runs = {}
            for ground in (True, False):
                folder = out / scenario.name / rotor / ("ground" if ground else "no_ground")
                if reuse and duration_s is None and _reusable(folder, path, [odd, even]):
                    runs[ground] = read_frames(folder / "frames.csv")
                    print(f"{scenario.name} / {rotor} / {'ground' if ground else 'no ground'}: reused", flush=True)
                    continue
                opts = RunOptions(out=folder, odd=odd, even=even, rotor=rotor, ground=ground, duration_s=duration_s,
                                  progress=progress)  # fmt: skip
                if fmu_cache is not None:
                    opts.fmu_cache = fmu_cache
                summary = run(scenario, opts)
                if summary["exit_reason"] != "completed":
                    raise InflowConfigError(f"{scenario.name} / {rotor} / ground {ground}: {summary['exit_reason']}")
                runs[ground] = read_frames(folder / "frames.csv")
                print(f"{scenario.name} / {rotor} / {'ground' if ground else 'no ground'}: completed", flush=True)
            flights.setdefault(scenario.name, {})[rotor] = runs
            rows.append(ground_row(scenario.name, rotor, runs[True], runs[False], radius_m, odd, even))
    return rows, flights


def write_doc(doc: Path, table: str) -> None:
    """Replace what lies between the BEGIN and END lines of ``doc`` by ``table``."""
    text = doc.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise InflowConfigError(f"{doc} has no {BEGIN} ... {END} lines to put the ground-effect table between")
    doc.write_text(text[: i + len(BEGIN)] + "\n" + table + "\n" + text[j:])


def register(sub) -> None:
    p = sub.add_parser("ground-effect", help="the flights near the ground with FGRotor and the rotor FMU, with and "
                       "without the ground: power against height, a table")  # fmt: skip
    p.add_argument("scenarios", nargs="*", default=list(GROUND_SCENARIOS),
                   help=f"scenarios (default {' '.join(GROUND_SCENARIOS)})")  # fmt: skip
    p.add_argument("--odd", type=int, default=12, help="highest odd harmonic M_o (default 12)")
    p.add_argument("--even", default="8", help="highest even harmonic M_e or 'none' (default 8)")
    p.add_argument("--out", type=Path, default=Path("results") / "ground_effect", help="output folder")
    p.add_argument("--doc", type=Path, default=None,
                   help=f"rewrite the table between the {BEGIN} and {END} lines of this file")  # fmt: skip
    p.add_argument("--reuse", action="store_true",
                   help="read the flights already in --out that completed with this truncation after their scenario "
                        "file last changed, instead of flying them again")  # fmt: skip
    p.add_argument("--figures", type=Path, default=None,
                   help="copy ground_effect_power.png and ground_effect_ratio.png into this folder")  # fmt: skip
    p.set_defaults(execute=run_ground_effect)


def run_ground_effect(args) -> int:
    import shutil

    from .aircraft import rotor_geometry
    from .cli import _even

    args.out.mkdir(parents=True, exist_ok=True)
    rows, flights = fly(args.scenarios, args.out, args.odd, _even(args.even), progress=None, reuse=args.reuse)
    table = markdown(rows)
    print(table)
    (args.out / "ground_effect.md").write_text(table + "\n")
    (args.out / "ground_effect.json").write_text(json.dumps(rows, indent=2) + "\n")
    paths = plot(flights, rows, args.out, rotor_geometry().radius_ft * FT_M)
    if args.figures is not None:
        for p in paths:
            shutil.copy(p, args.figures / p.name)
    if args.doc is not None:
        write_doc(args.doc, table)
    return 0
