"""Trim of the coupled AH-1S: Newton iterations on the four trim controls and the pitch and roll attitudes.

JSBSim's ``simulation/do_simple_trim`` cannot trim the ah1s (collective is not one of its trim controls), so the
six unknowns x = (collective, pitch, roll, yaw trim commands, θ, φ) are found from the six body accelerations
r = (u̇, v̇, ẇ [ft/s²], ṗ, q̇, ṙ [rad/s²]) = 0.  Each evaluation sets the initial condition, then runs frames with
the integration suspended (time and state frozen) while the FCS lags, FGRotor's inflow lag and, in FMU mode, the
FMU's steady state (its initialisation-mode preview) settle.  The Jacobian is by forward differences; steps are
halved until the residual falls (a damped Newton method), each projected onto the unknowns' bounds (``TRIM_LOWER``,
``TRIM_UPPER``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from inflow_core.errors import InflowRuntimeError
from inflow_core.progress import progress

from .units import FT_M, KT_MS

TRIM_CONTROLS = ("fcs/manual/collective-trim-cmd-norm", "fcs/manual/pitch-trim-cmd-norm",
                 "fcs/manual/roll-trim-cmd-norm", "fcs/manual/yaw-trim-cmd-norm")  # fmt: skip
RESIDUALS = ("accelerations/udot-ft_sec2", "accelerations/vdot-ft_sec2", "accelerations/wdot-ft_sec2",
             "accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2")  # fmt: skip
#: angular accelerations weighted as linear ones at this arm [ft]: about the distance from the CG to the tail
ANGULAR_ARM_FT = 20.0
#: frames with integration suspended per evaluation: 0.75 s at 120 Hz, > 8 time constants of FGRotor's 0.09 s lag
SETTLE_FRAMES = 90
#: converged when every weighted residual is below this [ft/s²]: the body accelerations below 0.01 ft/s² (0.0003 g)
#: and 0.0005 rad/s² (at ANGULAR_ARM_FT), inside issue 18's trim criteria of 0.01 ft/s² and 0.001 rad/s²
TOLERANCE_FTPS2 = 0.01
#: the unknowns' bounds: the trim commands' travel (collective [0, 1], the others [-1, 1]: the FCS clips stick plus
#: trim to it, so beyond it a column of the Jacobian is zero and a Newton step through it runs away) and attitudes
#: within ±45° (no level-flight trim of a helicopter lies beyond).  A step is projected onto them.
TRIM_LOWER = np.array([0.0, -1.0, -1.0, -1.0, -np.pi / 4, -np.pi / 4])
TRIM_UPPER = np.array([1.0, 1.0, 1.0, 1.0, np.pi / 4, np.pi / 4])
#: Newton iterations before the trim gives up: near a root the damped Newton method converges in a few, so this
#: many without convergence means no trim point near the start rather than a slow approach
MAX_ITERATIONS = 25


class TrimError(InflowRuntimeError):
    """No trim point found: the message names the flight state, the residual left and the controls reached."""


@dataclass
class TrimResult:
    controls: tuple[float, float, float, float]
    theta_rad: float
    phi_rad: float
    residual: tuple[float, ...]
    iterations: int
    #: with a scenario's ``wheel_height_ft``: the CG's altitude [ft] the trim found for it and the lowest gear
    #: contact's height there (JSBSim's own ``gear/unit[i]/AGL-ft``) [ft] (``sim.trim_initial``)
    altitude_ft: float | None = None
    wheel_height_ft: float | None = None

    def as_dict(self) -> dict:
        d = {"controls": dict(zip(("collective", "pitch", "roll", "yaw"), self.controls, strict=True)),
             "theta_rad": self.theta_rad, "phi_rad": self.phi_rad, "residual": list(self.residual),
             "iterations": self.iterations}  # fmt: skip
        if self.altitude_ft is not None:
            d.update(altitude_ft=self.altitude_ft, wheel_height_ft=self.wheel_height_ft)
        return d


def hann_weights(n: int) -> np.ndarray:
    """n Hann weights summing to 1, none zero (the window's zero ends dropped); n = 1 gives [1]."""
    w = np.hanning(n + 2)[1:-1]
    return w / w.sum()


def set_ic(fdm, altitude_ft: float, speed_kt: float, heading_deg: float, climb_fpm: float, theta: float,
            phi: float) -> None:  # fmt: skip
    psi = np.radians(heading_deg)
    v_fps = speed_kt * KT_MS / FT_M
    fdm["ic/h-sl-ft"] = altitude_ft
    fdm["ic/psi-true-rad"] = psi
    fdm["ic/theta-rad"] = theta
    fdm["ic/phi-rad"] = phi
    fdm["ic/vn-fps"] = v_fps * np.cos(psi)
    fdm["ic/ve-fps"] = v_fps * np.sin(psi)
    fdm["ic/vd-fps"] = -climb_fpm / 60.0
    fdm["ic/p-rad_sec"] = fdm["ic/q-rad_sec"] = fdm["ic/r-rad_sec"] = 0.0


def residual(fdm, coupling, x, ic: dict) -> np.ndarray:
    """The weighted body accelerations of the settled aircraft at x."""
    set_ic(fdm, theta=float(x[4]), phi=float(x[5]), **ic)
    fdm.run_ic()
    for prop, v in zip(TRIM_CONTROLS, x[:4], strict=True):
        fdm[prop] = float(v)
    coupling.begin_settle()  # a blade-element rotor: every evaluation from the same azimuth
    fdm.suspend_integration()
    # a blade-element rotor's hub loads have an N_b/rev part: the residual is their Hann-weighted mean over the
    # last ``residual_frames`` frames (a plain mean over 23 frames of a 22.2-frame revolution at 120 Hz keeps up to
    # 8 % of the 2/rev amplitude, by the sum; the Hann window's leakage falls as the cube of its length)
    average = coupling.residual_frames
    settle = coupling.settle_frames or SETTLE_FRAMES
    weights = hann_weights(average)
    r = np.zeros(len(RESIDUALS))
    try:
        for k in range(settle):
            coupling.trim_frame()
            fdm.run()
            if k >= settle - average:
                r += weights[k - (settle - average)] * np.array([fdm[p] for p in RESIDUALS])
    finally:
        fdm.resume_integration()
    r[3:] *= ANGULAR_ARM_FT
    return r


def trim(fdm, coupling, altitude_ft: float, speed_kt: float, heading_deg: float = 0.0, climb_fpm: float = 0.0,
         x0=None, max_iterations: int | None = None, show_progress: bool | None = None,
         desc: str = "trim") -> TrimResult:  # fmt: skip
    """The six trim unknowns from ``x0`` (default: mid collective, level attitude) by damped Newton iterations, at
    most ``max_iterations`` (default :data:`MAX_ITERATIONS`); raises :class:`TrimError` without convergence.
    ``show_progress``: the iterations and the residual left on stderr (None: when stderr is a terminal)."""
    max_iterations = MAX_ITERATIONS if max_iterations is None else max_iterations
    ic = {"altitude_ft": altitude_ft, "speed_kt": speed_kt, "heading_deg": heading_deg, "climb_fpm": climb_fpm}
    x = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0] if x0 is None else x0, dtype=float)
    with progress(max_iterations, desc, show_progress, unit="iteration") as bar:
        r = residual(fdm, coupling, x, ic)
        steps = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-4, 1e-4])
        for it in range(1, max_iterations + 1):
            if np.max(np.abs(r)) < TOLERANCE_FTPS2:
                return _finish(fdm, coupling, x, r, it - 1, ic)
            jac = np.empty((6, 6))
            for j in range(6):
                xp = x.copy()
                h = steps[j] if x[j] + steps[j] <= TRIM_UPPER[j] else -steps[j]  # backward at the upper bound
                xp[j] += h
                jac[:, j] = (residual(fdm, coupling, xp, ic) - r) / h
            dx = np.linalg.lstsq(jac, -r, rcond=None)[0]
            lam = 1.0
            for _ in range(8):
                xn = np.clip(x + lam * dx, TRIM_LOWER, TRIM_UPPER)
                rn = residual(fdm, coupling, xn, ic)
                if np.linalg.norm(rn) < np.linalg.norm(r):
                    break
                lam *= 0.5
            x, r = xn, rn
            bar.update(1)
            bar.set_postfix(residual=f"{np.max(np.abs(r)):.3g} ft/s²")
    if np.max(np.abs(r)) < TOLERANCE_FTPS2:
        return _finish(fdm, coupling, x, r, max_iterations, ic)
    raise TrimError(f"no trim at {speed_kt:g} kt, {altitude_ft:g} ft after {max_iterations} Newton iterations: "
                    f"residual {np.round(r, 4).tolist()} (u̇, v̇, ẇ [ft/s²], 20 ft × ṗ, q̇, ṙ), controls "
                    f"{np.round(x[:4], 4).tolist()}, θ = {np.degrees(x[4]):.2f}°, φ = {np.degrees(x[5]):.2f}°")


def _finish(fdm, coupling, x, r, iterations, ic) -> TrimResult:
    residual(fdm, coupling, x, ic)  # leave the aircraft at the trim point, settled
    return TrimResult(tuple(float(v) for v in x[:4]), float(x[4]), float(x[5]), tuple(float(v) for v in r),
                      iterations)  # fmt: skip
