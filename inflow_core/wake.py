"""Velocities below the disk and in the wake from the adjoint theorem (THEORY 5.1, 5.2; [FP13]).

For a point a below the disk (rotor frame z > 0), with ê the upstream direction and s = z/cos χ the distance along
the stream line to the disk plane:

    v(a, t) = v(b⁺, t − s/V) + v*(c⁺, t − s/V) − v*(d, t)

b = a + s ê (on the disk plane), c = b rotated by π about the rotor axis, d = −a (reflected through the hub, so
above the disk); v* is the adjoint field: loads τ* = (−1)^{n+1} τ = S τ and reversed time.  The identity is exact
for the linearised equations (tests/test_exact.py checks it on the exact solution, all three components).  Here
each term is the finite-state field on or above the disk (``outputs.FieldMap``), so the wake needs no new states:

* harmonic loading τ̂ e^{iωt}: v̂(a) = v̂(b⁺) e^{−iωs/V} + v̂*(c⁺) e^{−iωs/V} − v̂*(d), with the adjoint states the
  frequency response at −ω to S τ̂ (reversed time);
* steady: the delays drop out and α* is the steady state with loads S τ.

This module is the frequency-domain (and steady) form, for validation against the exact solution and for the
paper's figures; the time-domain form with history buffers belongs to the stepping core.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InflowConfigError, InflowDimensionError
from .model import FiniteStateModel
from .outputs import FieldMap

__all__ = ["WakeMap"]


class WakeMap:
    """Precomputed adjoint-theorem maps for fixed points below the disk (rotor frame z > 0), linear mode, skew χ."""

    def __init__(self, model: FiniteStateModel, points_rotor, skew_rad: float) -> None:
        pts = np.asarray(points_rotor, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InflowDimensionError(f"points must have shape (N, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)) or np.any(pts[:, 2] <= 0.0):
            raise InflowConfigError("wake points must be finite and below the disk (z > 0)")
        if not (0.0 <= skew_rad < math.pi / 2):
            raise InflowConfigError(
                f"the adjoint theorem needs a stream line that reaches the disk plane: 0 <= χ < 90°, got "
                f"{math.degrees(skew_rad)!r}°"
            )
        self.model = model
        self.points = pts
        self.skew_rad = skew_rad
        self.s = pts[:, 2] / math.cos(skew_rad)  # distance along the stream line to the disk plane [R]
        # rotor frame: x upstream, so the upstream direction is ê = (sin χ, 0, −cos χ)
        b = pts + self.s[:, None] * np.array([math.sin(skew_rad), 0.0, -math.cos(skew_rad)])
        b[:, 2] = 0.0
        c = b * np.array([-1.0, -1.0, 1.0])
        d = -pts
        self.b, self.c, self.d = b, c, d
        self._maps = [FieldMap(model, q) for q in (b, c, d)]

    def velocity(self, tau_c, tau_s, omega: float = 0.0) -> np.ndarray:
        """(N, 3) velocities (u, v, w) at the points [V∞], complex amplitudes for ω > 0."""
        m = self.model
        flow = m.linear_flow(self.skew_rad)
        sc, ss = m.cos.S, m.sin.S
        if omega == 0.0:
            a_c, a_s = m.steady_linear(tau_c, tau_s, self.skew_rad)
            j_c, j_s = m.steady_linear(sc * tau_c, ss * tau_s, self.skew_rad)
            delay = np.ones(self.points.shape[0])
        else:
            a_c, a_s = m.frequency_response(tau_c, tau_s, omega, flow)
            j_c, j_s = m.frequency_response(sc * tau_c, ss * tau_s, -omega, flow)  # adjoint: reversed time
            delay = np.exp(-1j * omega * self.s)
        vb = self._maps[0].velocity(a_c, a_s, self.skew_rad)
        vc = self._maps[1].velocity(j_c, j_s, self.skew_rad)
        vd = self._maps[2].velocity(j_c, j_s, self.skew_rad)
        return (vb + vc) * delay[:, None] - vd
