"""The numpy oracle of the FMU (STYLE 10): the same inputs, frames and fixed step as the C runtime, computed with
inflow_core.  Tests require the FMU's outputs to equal these.

Frames (hub: x to the nose, y right, z down the shaft).  A clockwise rotor (rotation_sense = −1) is handled by
mirroring y: the model works in the rotor's own orientation (ψ in the rotation direction).  The wind frame of
THEORY has x upstream: its azimuth origin is turned by β = atan2(−f_y, −f_x) from the hub's (ψ_w = ψ_h + β), so the
states are rotated harmonic by harmonic when the wind turns, and back to the hub for the outputs.  Hub moments are
turned into the wind axes the same way.
"""

from __future__ import annotations

import math

import numpy as np

from inflow_core.model import FiniteStateModel
from inflow_core.outputs import FieldMap
from inflow_core.stepper import FixedStepCore

from .generate import FmuSpec, output_points

INPUTS = ("rotor_speed", "air_density", "freestream_x", "freestream_y", "freestream_z", "thrust", "roll_moment",
          "pitch_moment")  # fmt: skip


def rotate_states(model: FiniteStateModel, alpha_c, alpha_s, delta: float):
    """The same field with the azimuth origin moved by δ (ψ' = ψ + δ): a' = a cos mδ − b sin mδ, b' = a sin mδ +
    b cos mδ for each (m, n) pair."""
    c, s = np.array(alpha_c, float), np.array(alpha_s, float)
    for i, (m, n) in enumerate(model.cos.states):
        if m == 0:
            continue
        j = model.sin.states.index((m, n))
        a, b = alpha_c[i], alpha_s[j]
        c[i] = a * math.cos(m * delta) - b * math.sin(m * delta)
        s[j] = a * math.sin(m * delta) + b * math.cos(m * delta)
    return c, s


class ReferenceFmu:
    def __init__(self, spec: FmuSpec, rotation_sense: float = 1.0) -> None:
        self.spec = spec
        self.model = FiniteStateModel(spec.odd, spec.even)
        self.core = FixedStepCore(self.model, 1.0)  # h is given per step: Ω dt
        self.points = output_points(spec)
        self.fmap = FieldMap(self.model, self.points, downstream=False)
        self.sense = rotation_sense
        self.inputs = dict.fromkeys(INPUTS, 0.0)
        self.inputs.update(rotor_speed=spec.default_rotor_speed, air_density=1.225)
        self.beta = 0.0
        self.n_grid = spec.grid_radii * spec.grid_azimuths

    def _nondim(self, beta_keep: float):
        i, r = self.inputs, self.spec.radius_m
        omega_r = i["rotor_speed"] * r
        fx, fy = i["freestream_x"], self.sense * i["freestream_y"]
        q = math.hypot(fx, fy)
        beta = math.atan2(-fy, -fx) if q > 0 else beta_keep
        area = math.pi * r * r
        ct = i["thrust"] / (i["air_density"] * area * omega_r * omega_r)
        roll = self.sense * i["roll_moment"] / (i["air_density"] * area * r * omega_r * omega_r)
        pitch = i["pitch_moment"] / (i["air_density"] * area * r * omega_r * omega_r)
        cb, sb = math.cos(beta), math.sin(beta)
        c_roll, c_pitch = roll * cb + pitch * sb, -roll * sb + pitch * cb
        tau = self.model.tau_from_rotor_coefficients(ct, c_roll, c_pitch)
        return q / omega_r, i["freestream_z"] / omega_r, beta, tau

    def initialize(self) -> None:
        mu, lf, beta, tau = self._nondim(0.0)
        self.core.initialize_steady(*tau, mu, lf)
        self.beta = beta

    def do_step(self, comm_step: float) -> None:
        steps = int(round(comm_step / self.spec.step_s))
        for _ in range(steps):
            mu, lf, beta, tau = self._nondim(self.beta)
            if beta != self.beta:
                st = self.core.state
                st.alpha_c, st.alpha_s = rotate_states(self.model, st.alpha_c, st.alpha_s, beta - self.beta)
                self.beta = beta
            self.core.step(*tau, mu, lf, h=self.inputs["rotor_speed"] * self.spec.step_s)

    def outputs(self) -> dict[str, np.ndarray | float]:
        st = self.core.state
        a_c, a_s = rotate_states(self.model, st.alpha_c, st.alpha_s, -self.beta)
        l0, l1c, l1s = self.model.pitt_peters_inflow(a_c, a_s)
        if self.sense < 0:
            a_s = -a_s  # mirror y back to the hub
        x, y = self.points[:, 0], self.sense * self.points[:, 1]
        cb, sb = math.cos(self.beta), math.sin(self.beta)
        skew = st.flow.skew_rad
        wmd = self.fmap.md_weight_at(x * cb + y * sb, -x * sb + y * cb, skew)
        n = self.points.shape[0]
        yv = self.fmap._stacked @ np.concatenate([a_c, a_s])
        lam = yv[:n] + wmd * (yv[n : 2 * n] - yv[:n])
        scale = self.inputs["rotor_speed"] * self.spec.radius_m
        probes = np.column_stack([yv[2 * n : 3 * n], yv[3 * n :], lam])[self.n_grid :] * scale
        return {
            "lambda_0": l0, "lambda_1c": l1c, "lambda_1s": l1s, "mean_inflow": st.lambda_m, "wake_skew": skew,
            "mass_flow": st.flow.V_m, "disk_inflow": lam[: self.n_grid] * scale, "probes": probes,
            "clamp_count": st.clamp_count,
        }  # fmt: skip
