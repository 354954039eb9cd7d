"""The fixed-step core: an L-stable, second-order step of the nonlinear finite-state equations.

Scheme.  Over one step of length h the coefficients V and L(χ) are frozen at the *midpoint* estimate of the mean
inflow, λ_mid = λ_m,k + ½(λ_m,k − λ_m,k−1) (explicit extrapolation of the slow scalar only; the first step uses
λ_m,k).  Freezing a linear system's coefficients at the midpoint keeps second order (the exponential-midpoint /
first Magnus idea).  The frozen linear system is advanced by the two-stage, stiffly accurate SDIRK of Alexander
(γ = 1 − 1/√2): second order and L-stable (R(∞) = 0), so the fast high-harmonic modes are damped at any step,
from Ω·dt = 0.01 to 1.5 and beyond.  Explicit Euler would need Ω·dt·50 V_m < 2 (THEORY 2.7).

Each stage solves, in the W = L⁻¹ M_NH α variables of ``model``, (L + γ h D V) W_i = r_i, so L is never inverted
and the stage matrix is formed elementwise from Γ; one LU per set and step, two triangular solves.  The new mean
inflow is λ_m = (2/√3) W_2,(0,1) (THEORY 2.6) and with it the nonlinear mass flow of the next step.

A fixed point of the step is exactly a steady state of the continuous equations (V W = τ with V, L at that state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

from .errors import InflowConfigError
from .model import MEAN_INFLOW_GAIN, FiniteStateModel, FlowCoefficients, check_matrix

__all__ = ["GAMMA_SDIRK", "CoreState", "FixedStepCore"]


def _vector(name: str, value, size: int) -> np.ndarray:
    """The fast path of check_matrix for the per-step inputs."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (size,):
        if not np.isfinite(value).all():
            raise InflowConfigError(f"{name} has non-finite entries")
        return value
    return check_matrix(name, value, (size,))

GAMMA_SDIRK = 1.0 - 1.0 / math.sqrt(2.0)  # Alexander's 2-stage SDIRK: order 2, L-stable

#: The mean-inflow consistency correction needs e0ᵀL(X)⁻¹L'(X); it multiplies X − X_mid = O(h), so a value up to
#: this many steps old (an O(8h) change in X) keeps the λ_m error O(h²): second order is kept, and one LU per
#: step is saved.
CONSISTENCY_REFRESH = 8


@dataclass
class CoreState:
    """Everything the core carries from step to step (copyable, for FMU state get/set)."""

    alpha_c: np.ndarray
    alpha_s: np.ndarray
    lambda_m: float = 0.0
    lambda_m_prev: float | None = None
    steps: int = 0
    clamp_count: int = 0
    flow: FlowCoefficients | None = field(default=None)
    #: cached e0ᵀL⁻¹L'(X) at X = consistency_x for the mean-inflow consistency correction (refreshed every
    #: CONSISTENCY_REFRESH steps; part of the state so that a restored state continues bit for bit)
    consistency_row: np.ndarray | None = None
    consistency_x: float = 0.0
    h_prev: float = 0.0  # the previous step's length (the midpoint extrapolation of λ_m scales with h/h_prev)

    def copy(self) -> CoreState:
        row = None if self.consistency_row is None else self.consistency_row.copy()
        return CoreState(
            self.alpha_c.copy(), self.alpha_s.copy(), self.lambda_m, self.lambda_m_prev, self.steps,
            self.clamp_count, self.flow, row, self.consistency_x, self.h_prev,
        )  # fmt: skip


class FixedStepCore:
    """Advances the NH states of a ``FiniteStateModel`` by fixed steps.

    mode 'rotor': inputs τ (state vectors), μ, λ_f; time in Ωt; V, χ from the states (nonlinear).
    mode 'linear': inputs τ; V = 1, χ = ``skew_rad`` fixed; time V∞t/R.
    """

    def __init__(self, model: FiniteStateModel, dt: float, mode: str = "rotor", skew_rad: float = 0.0) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise InflowConfigError(f"step dt must be finite and > 0, got {dt!r}")
        if mode not in ("rotor", "linear"):
            raise InflowConfigError(f"mode must be 'rotor' or 'linear', got {mode!r}")
        self.model = model
        self._dt = float(dt)
        self.mode = mode
        self._linear_flow = model.linear_flow(skew_rad) if mode == "linear" else None
        # per set: the matrices of the last coefficients (X, V_T, V_m); reused only when they are identical, so the
        # cache never changes a result.  Linear mode reuses them every step; in rotor mode the rounding noise of
        # λ_m (~1e-10 for (12, 8)) changes the key, so they are refactored every step.
        self._cache: list = [None, None]
        self.state = self.initial_state()

    @property
    def dt(self) -> float:
        """The fixed step [Ωt in rotor mode, V∞t/R in linear mode]; fixed for the core's life (the matrix cache
        and the midpoint extrapolation assume it): make a new core for another step."""
        return self._dt

    def initial_state(self, lambda_m: float = 0.0) -> CoreState:
        return CoreState(np.zeros(self.model.cos.size), np.zeros(self.model.sin.size), lambda_m, None)

    def reset(self) -> None:
        self.state = self.initial_state()

    def initialize_steady(self, tau_c, tau_s, mu: float = 0.0, lambda_f: float = 0.0) -> CoreState:
        """Start from the steady state of these inputs (rotor mode: momentum λ_m; linear mode: M_NH α = L τ).

        Starting from rest in hover is legal but slow: with no mass flow V is floored at MIN_MASS_FLOW and the
        states grow on the time scale K/V.  Importers should initialise here, as a trimmed simulation does.
        """
        if self.mode == "rotor":
            a_c, a_s, lam, flow = self.model.steady_rotor(tau_c, tau_s, mu, lambda_f)
        else:
            a_c, a_s = self.model.steady_linear(tau_c, tau_s, self._linear_flow.skew_rad)
            lam, flow = 0.0, self._linear_flow
        self.state = CoreState(np.asarray(a_c, float), np.asarray(a_s, float), float(lam), None, 0, 0, flow)
        return self.state

    def flow_for(self, lambda_m: float, mu: float, lambda_f: float) -> FlowCoefficients:
        if self.mode == "linear":
            return self._linear_flow
        return self.model.rotor_flow(lambda_m, mu, lambda_f)

    def step(self, tau_c, tau_s, mu: float = 0.0, lambda_f: float = 0.0, h: float | None = None) -> CoreState:
        """One step with loads τ (and flight state μ, λ_f in rotor mode) held over the step (zero-order hold).

        ``h`` overrides the step length for this step (rotor mode with a varying rotor speed: h = Ω dt); by default
        the core's fixed ``dt``.
        """
        st = self.state
        tau_c = _vector("tau_c", tau_c, self.model.cos.size)
        tau_s = _vector("tau_s", tau_s, self.model.sin.size)
        if h is None:
            h = self._dt
        elif not (math.isfinite(h) and h > 0):
            raise InflowConfigError(f"step h must be finite and > 0, got {h!r}")
        if st.lambda_m_prev is None or st.h_prev <= 0.0:
            lam_mid = st.lambda_m
        else:  # λ at the midpoint of this step, extrapolated from the last two levels
            lam_mid = st.lambda_m + 0.5 * (h / st.h_prev) * (st.lambda_m - st.lambda_m_prev)
        flow = self.flow_for(lam_mid, mu, lambda_f)
        new_alpha = []
        w01 = st.lambda_m / MEAN_INFLOW_GAIN
        L_mid = w_mid = None
        for k, (sset, alpha, tau) in enumerate(zip(self.model.sets, (st.alpha_c, st.alpha_s), (tau_c, tau_s),
                                                   strict=True)):  # fmt: skip
            if sset.size == 0:
                new_alpha.append(alpha)
                continue
            key = (flow.X, flow.V_T, flow.V_m, h)
            cached = self._cache[k]
            if cached is not None and cached[0] == key:  # identical coefficients: the same matrices, bit for bit
                L, dv, lu, piv = cached[1]
            else:
                L = sset.influence(flow.X)
                dv = sset.D * sset.v_vector(flow)[None, :]  # D V
                lu, piv, info = lapack.dgetrf(L + (GAMMA_SDIRK * h) * dv)
                if info != 0:
                    raise InflowConfigError(f"stage matrix of the {sset.kind} set is singular (info={info})")
                self._cache[k] = (key, (L, dv, lu, piv))
            base = sset.M_NH @ alpha
            d_tau = sset.D @ tau
            w1, _ = lapack.dgetrs(lu, piv, base + (GAMMA_SDIRK * h) * d_tau)
            f1 = d_tau - dv @ w1  # M_NH α*(stage 1) = D(τ − V W1)
            w2, _ = lapack.dgetrs(lu, piv, base + ((1.0 - GAMMA_SDIRK) * h) * f1 + (GAMMA_SDIRK * h) * d_tau)
            new_alpha.append(sset.M_NH_inv @ (L @ w2))
            if k == 0 and sset.index_01 is not None:
                w01 = w2[sset.index_01]
                L_mid, w_mid = L, w2
        row, row_x = st.consistency_row, st.consistency_x
        if self.mode == "rotor":
            new_lambda = float(MEAN_INFLOW_GAIN * w01)
            if mu != 0.0 and L_mid is not None:
                if row is None or st.steps % CONSISTENCY_REFRESH == 0:
                    row, row_x = self._consistency_row(L_mid, flow.X), flow.X
                new_lambda = self._consistent_mean_inflow(new_lambda, row, w_mid, flow, mu, lambda_f)
        else:
            new_lambda = st.lambda_m
        if not (np.isfinite(new_alpha[0]).all() and np.isfinite(new_alpha[1]).all() and math.isfinite(new_lambda)):
            raise InflowConfigError("the step produced non-finite states; check the inputs")
        self.state = CoreState(
            new_alpha[0], new_alpha[1], new_lambda, st.lambda_m, st.steps + 1, st.clamp_count + flow.clamped, flow,
            row, row_x, h,
        )  # fmt: skip
        return self.state

    def _consistency_row(self, L_mid: np.ndarray, x: float) -> np.ndarray:
        """e0ᵀ L(X)⁻¹ L'(X) for the (0,1) row of the cosine set."""
        cos = self.model.cos
        e0 = np.zeros(cos.size)
        e0[cos.index_01] = 1.0
        lu, piv, info = lapack.dgetrf(L_mid)
        if info != 0:
            raise InflowConfigError(f"influence matrix is singular at X = {x!r}")
        row, _ = lapack.dgetrs(lu, piv, e0, trans=1)  # e0ᵀ L⁻¹
        return row @ cos.influence_dx(x)

    def _consistent_mean_inflow(self, lam0, row, w_mid, flow_mid, mu, lambda_f) -> float:
        """λ_m at the new state with L at its own skew: λ = (2/√3)[L(X(λ))⁻¹ M_NH α]_(0,1) (THEORY 2.6, 7.2).

        W2 = L(X_mid)⁻¹ M_NH α is exact at X_mid; to first order in X − X_mid = O(h),
        [L(X)⁻¹ b]_0 = W2_0 − (X − X_mid) e0ᵀ L⁻¹ L'(X_mid) W2, leaving an O(h²) error (second order kept).
        The scalar equation λ = (2/√3)(W2_0 − (X(λ) − X_mid) c) is solved by two Newton steps (X is smooth in λ).
        """
        c = float(row @ w_mid)
        w0 = lam0 / MEAN_INFLOW_GAIN
        lam = lam0
        for _ in range(2):
            x, dx = self.model.skew_parameter(lam, mu, lambda_f)
            g = lam - MEAN_INFLOW_GAIN * (w0 - (x - flow_mid.X) * c)
            lam -= g / (1.0 + MEAN_INFLOW_GAIN * c * dx)
        return lam
