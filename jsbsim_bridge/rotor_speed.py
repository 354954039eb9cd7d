"""The main rotor's speed for governed and power-off flight, integrated by the bridge (the ``ExternalRPM`` variant).

Why the bridge and not JSBSim: the trim needs a rotor speed that stays put while the integration is suspended, but
JSBSim's ``run_ic`` puts a governed FGRotor back to 1 rpm, and spinning it up under ``forces/hold-down`` also holds
the aircraft's velocity at zero.  So the derived aircraft always dictates the speed through
``propulsion/engine/x-rpm-dict``, and this model supplies it:

    I_p Ω dΩ/dt = P_engine − P_required,   P_required = Q_main Ω + Q_tail Ω_tail   (FGRotor::CalcStatePart2)

with I_p the rotor's polar moment (``<polarmoment>``) and FGRotor's torques of both rotors.  The engine is a PI
governor on Ω, its power limited to [0, P_max] (a free-wheel unit: the engine cannot absorb power), with the
integrator started at the trimmed P_required so that a trimmed start has no transient.  With the power off,
P_engine = 0: the rotor decays or, in autorotation, is driven by the air.  Semi-implicit Euler per frame; the
rotor's slowest time constant, I_p Ω²/P ≈ 8 s (AH-1S hover), is three orders above the frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

HP_FTLBF_S = 550.0  # [ft·lbf/s per hp]
#: governor: a second-order response of 1 rad/s, damping 0.7 (the stock ah1s governor settles in a few seconds)
GOVERNOR_OMEGA_RAD_S = 1.0
GOVERNOR_DAMPING = 0.7


@dataclass
class RotorSpeed:
    polar_moment_slugft2: float
    omega_ref_rad_s: float
    max_power_hp: float
    omega_rad_s: float = 0.0
    integrator_ftlbf_s: float = 0.0
    power_on: bool = True
    power_ftlbf_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("polar_moment_slugft2", "omega_ref_rad_s", "max_power_hp"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        if self.omega_rad_s == 0.0:
            self.omega_rad_s = self.omega_ref_rad_s

    def trim(self, p_required_ftlbf_s: float) -> None:
        """At the reference speed with the engine delivering what the rotors take."""
        self.omega_rad_s = self.omega_ref_rad_s
        self.integrator_ftlbf_s = p_required_ftlbf_s
        self.power_ftlbf_s = p_required_ftlbf_s

    def step(self, dt_s: float, p_required_ftlbf_s: float) -> float:
        """Advance by dt; return the new Ω [rad/s]."""
        i_omega = self.polar_moment_slugft2 * self.omega_ref_rad_s
        err = self.omega_ref_rad_s - self.omega_rad_s
        if self.power_on:
            kp = 2.0 * GOVERNOR_DAMPING * GOVERNOR_OMEGA_RAD_S * i_omega
            ki = GOVERNOR_OMEGA_RAD_S**2 * i_omega
            p_max = self.max_power_hp * HP_FTLBF_S
            p = self.integrator_ftlbf_s + kp * err
            if 0.0 <= p <= p_max:  # no wind-up against the power limits
                self.integrator_ftlbf_s += ki * err * dt_s
            self.power_ftlbf_s = min(max(p, 0.0), p_max)
        else:
            self.power_ftlbf_s = 0.0
        omega = max(self.omega_rad_s, 1e-3)  # the equation divides by Ω: a stopped rotor is out of its range
        self.omega_rad_s = omega + dt_s * (self.power_ftlbf_s - p_required_ftlbf_s) / (self.polar_moment_slugft2 *
                                                                                        omega)  # fmt: skip
        if not math.isfinite(self.omega_rad_s) or self.omega_rad_s <= 0.0:
            raise ValueError(f"the rotor speed left its range: Ω = {self.omega_rad_s!r} rad/s")
        return self.omega_rad_s
