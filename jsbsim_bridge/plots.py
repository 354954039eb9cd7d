"""The run's plots from frames.csv: trajectory, controls, the FMU's inflow against FGRotor's, the wake at the tail,
and the timing histogram (matplotlib, no screen)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _read(frames_csv: Path) -> dict[str, np.ndarray]:
    with frames_csv.open() as fh:
        header = fh.readline().strip().split(",")
    if not header or header == [""]:
        return {}
    data = np.genfromtxt(frames_csv, delimiter=",", skip_header=1, ndmin=2)
    if data.size == 0:
        return {h: np.zeros(0) for h in header}
    return {h: data[:, i] for i, h in enumerate(header)}


def write_plots(frames_csv: Path, budget, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = _read(frames_csv)
    paths: list[Path] = []
    if not d or d["t_s"].size == 0:
        return paths
    t = d["t_s"]

    def save(fig, name):
        p = out / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(t, d["h_ft"]); ax[0].set_ylabel("altitude [ft]")  # noqa: E702
    ax[1].plot(t, d["vc_kt"]); ax[1].set_ylabel("CAS [kt]")  # noqa: E702
    ax[2].plot(t, d["theta_deg"], label="θ"); ax[2].plot(t, d["phi_deg"], label="φ")  # noqa: E702
    ax[2].set_ylabel("attitude [deg]"); ax[2].legend()  # noqa: E702
    ax[3].plot(t, d["rotor_rpm"]); ax[3].set_ylabel("rotor [rpm]"); ax[3].set_xlabel("t [s]")  # noqa: E702
    save(fig, "trajectory.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    for c in ("collective", "lateral", "longitudinal", "pedal"):
        ax.plot(t, d[f"cmd_{c}"], label=c)
    ax.set_xlabel("t [s]"); ax.set_ylabel("command [norm]"); ax.legend()  # noqa: E702
    save(fig, "controls.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, d["mean_inflow"], label="FMU λ_m (momentum)")
    ax.plot(t, d["lambda_0"], label="FMU λ_0")
    ax.plot(t, d["lambda_1c"], label="FMU λ_1c")
    ax.plot(t, d["lambda_1s"], label="FMU λ_1s")
    ax.plot(t, d["fg_nu"], "k--", label="FGRotor ν (uniform)")
    ax.set_xlabel("t [s]"); ax.set_ylabel("inflow / ΩR"); ax.legend()  # noqa: E702
    save(fig, "inflow_vs_fgrotor.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    for c in "uvw":
        ax.plot(t, d[f"htail_{c}_ms"], label=f"FMU {c} at the horizontal tail")
    ax.plot(t, d["fg_vi_fps"] * 0.3048, "k--", label="FGRotor v_i (uniform)")
    ax.set_xlabel("t [s]"); ax.set_ylabel("induced velocity [m/s], hub axes"); ax.legend()  # noqa: E702
    save(fig, "wake_at_tail.png")

    fig, ax = plt.subplots(figsize=(8, 4))
    inflow = np.asarray(budget.inflow_us)
    if inflow.size:
        ax.hist(inflow, bins=80, log=True)
        ax.axvline(budget.budget_us, color="r", label=f"budget {budget.budget_us:g} µs")
        ax.legend()
    ax.set_xlabel("inflow step [µs]"); ax.set_ylabel("frames")  # noqa: E702
    save(fig, "timing_histogram.png")
    return paths


COMPARED = (("u_fps", "u [ft/s]"), ("v_fps", "v [ft/s]"), ("w_fps", "w [ft/s]"), ("phi_deg", "φ [°]"),
            ("theta_deg", "θ [°]"), ("psi_deg", "ψ [°]"), ("p_rps", "p [rad/s]"), ("q_rps", "q [rad/s]"),
            ("lambda_0", "λ_0 [-]"), ("vdown_fps", "descent rate [ft/s]"), ("main_power_kw", "main-rotor power [kW]"),
            ("h_ft", "h [ft]"))  # fmt: skip


def compare_runs(runs: dict[str, Path], out: Path) -> Path:
    """One figure of the body velocities, attitudes, rates, the FMU's λ_0, the descent rate, the main rotor's power and
    the height of several runs (their frames.csv
    folders by label): ``rotor-inflow sim ... --rotor fgrotor`` against ``--rotor blade-element``, say."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = {label: _read(Path(folder) / "frames.csv") for label, folder in runs.items()}
    fig, axes = plt.subplots(len(COMPARED) // 3, 3, figsize=(12, 10), sharex=True)
    for ax, (key, name) in zip(axes.ravel(), COMPARED, strict=True):
        for label, d in data.items():
            if d and key in d and d["t_s"].size:
                y = (d[key] + 180.0) % 360.0 - 180.0 if key == "psi_deg" else d[key]  # heading about 0, no wrap
                ax.plot(d["t_s"], y, label=label)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
