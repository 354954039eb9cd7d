"""The fixed-step core: an L-stable, second-order step of the nonlinear finite-state equations.

Scheme.  Over one step of length h the coefficients V and L(χ) are frozen at the *midpoint* estimate of the mean
inflow, λ_mid = λ_m,k + ½(λ_m,k − λ_m,k−1) (explicit extrapolation of the slow scalar only; the first step uses
λ_m,k).  Freezing a linear system's coefficients at the midpoint keeps second order (the exponential-midpoint /
first Magnus idea).  The frozen linear system is advanced by the two-stage, stiffly accurate SDIRK of Alexander
(γ = 1 − 1/√2): second order and L-stable (R(∞) = 0), so the fast high-harmonic modes are damped at any step,
from Ω·dt = 0.01 to 1.5 and beyond.  Explicit Euler would need Ω·dt·50 V_m < 2 (docs/theory.md §2.7).

Each stage solves, in the W = L⁻¹ M_NH α variables of ``model``, A W_i = r_i with the stage matrix
A = L + γ h D V, so L is never inverted and A is formed elementwise from Γ.  Factorising A every step is what
dominated the step (two LAPACK LUs, 52 of 142 µs for (12, 8)), and A moves little from step to step.  So A is
factorised only every STAGE_REFRESH steps, or sooner when a coefficient (X, V_T, V_m, h) has moved by more than
STAGE_MAX_CHANGE since; in between, each stage is solved with that factorisation A₀ and one step of iterative
refinement against the current A: W = A₀⁻¹r, W += A₀⁻¹(A₀ − A)W, with A₀ − A = (X₀ − X) L'(X₀) + D(γh₀V₀ − γhV)
(L'(X₀) kept from the factorisation, so L(X) is not formed at all on such a step).  With ε = ‖A₀⁻¹(A − A₀)‖ (≲ the
relative coefficient change, ≤ STAGE_MAX_CHANGE) the stage error is O(ε²) = O((STAGE_REFRESH·h)²) relative, as is
the O(ΔX²) left out of the residual, so second order is kept; where the coefficients are identical (linear mode, a
restart) the solve is exact and not refined.
The step advances M_NH α (carried in ``CoreState.nh``; α = M_NH⁻¹ of it is derived, never fed back: cond(M_NH) ≈
4e6 for (12, 8)).  The new mean inflow is the odd projection λ_m = (2/√3)[L_oo⁻¹(M_NH α)_odd]_(0,1) at the new
state's own skew (``model.mean_inflow``, docs/theory.md §2.6), and with it the nonlinear mass flow of the next step.

A fixed point of the step with an exact stage solve is exactly a steady state of the continuous equations (V W = τ
with V, L at that state); once the coefficients have settled, the next refresh makes the stage solve exact again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

from .errors import InflowConfigError
from .ground import ground_geometry
from .model import MEAN_INFLOW_GAIN, FiniteStateModel, FlowCoefficients, check_matrix
from .vrs import check_vrs, vrs_flow

__all__ = ["GAMMA_SDIRK", "CoreState", "FixedStepCore", "check_refresh_steps", "check_stage_max_change"]


def _vector(name: str, value, size: int) -> np.ndarray:
    """The fast path of check_matrix for the per-step inputs."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (size,):
        if not np.isfinite(value).all():
            raise InflowConfigError(f"{name} has non-finite entries")
        return value
    return check_matrix(name, value, (size,))

GAMMA_SDIRK = 1.0 - 1.0 / math.sqrt(2.0)  # Alexander's 2-stage SDIRK: order 2, L-stable

#: The mean inflow needs the row e0ᵀL_oo(X)⁻¹ at the new state's skew; it is refreshed every this many steps and
#: extrapolated linearly in X in between (the error is O(ΔX²) with ΔX = O(8h)): second order is kept, and an LU
#: per step is saved.
CONSISTENCY_REFRESH = 8
#: ... and sooner when the skew parameter has moved by more than this since (a step of the flight state, say): the
#: linear extrapolation is then no longer small.  Measured: a step from climb at μ = 0.28 to descent at μ = 0.02
#: jumped X by O(1), and the stale row made λ_m = 2.2 with (12, 8) (the soak, rotor_inflow_fmu.soak)
CONSISTENCY_MAX_DX = 0.02
#: The stage matrix A = L + γhDV is factorised every this many steps (module docstring): the refinement's error is
#: O(ε²) with ε the coefficients' relative change since, O(STAGE_REFRESH·h), and a periodic refresh makes a settled
#: state's solve exact again (the steady state then equals the continuous one to rounding)
STAGE_REFRESH = 8
#: ... and sooner when X, V_T, V_m or h has moved by more than this (relative for V and h, absolute for X) since:
#: then ε² ≤ 2.5e-5 in the worst case.  Measured against an LU every step, (6, 4) at Ω·dt = 0.28, a thrust step
#: in hover and loading steps at μ = 0.1, 0.2 and 0.3, over 20 rad: the states differ by at most 2.1e-5 of their
#: peak, 1/100 to 1/8000 of the scheme's own error against solve_ivp (Radau, rtol 1e-10), which is unchanged to
#: three digits (2.4e-2, 7.3e-3, 1.9e-3, 1.7e-2 of the peak).
STAGE_MAX_CHANGE = 0.005


def check_stage_max_change(value) -> float:
    """The refactorisation bound of FixedStepCore: finite, in [0, 1] (a relative change of the coefficients past 1
    leaves the refinement's ε, hence its O(ε²) error, unbounded)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0.0 <= value <= 1.0):
        raise InflowConfigError(f"stage_max_change must be a number in [0, 1], got {value!r}")
    return float(value)


def check_refresh_steps(name: str, value) -> int:
    """A refresh interval of FixedStepCore (stage_refresh, consistency_refresh): a whole number of steps >= 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InflowConfigError(f"{name} must be a whole number of steps >= 1, got {value!r}")
    return value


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
    #: the mean-inflow functional's row q = e0ᵀ L_oo(X)⁻¹ and its X-derivative at X = consistency_x (refreshed
    #: CONSISTENCY_REFRESH steps; part of the state so that a restored state continues bit for bit)
    consistency_row: np.ndarray | None = None
    consistency_drow: np.ndarray | None = None
    consistency_x: float = 0.0
    h_prev: float = 0.0  # the previous step's length (the midpoint extrapolation of λ_m scales with h/h_prev)
    #: (α_c, α_s, M_NH α_c, M_NH α_s): the products the step advances, carried from the step that made them, so
    #: that a step never goes through M_NH⁻¹ and back (cond(M_NH) ≈ 4e6 for (12, 8) amplified the rounding each
    #: step).  Valid only while alpha_c and alpha_s are the very arrays it holds: assigning new state arrays
    #: (never modify them in place) makes ``nh_states`` recompute the products.
    nh: tuple | None = None
    #: per set, (coefficients (X, V_T, V_m, h), (LU, pivots) of A₀, L'(X₀), γh₀V₀) of the last factorisation of the
    #: stage matrix (``FixedStepCore._factorise``): part of the state so that a restored state continues bit for bit
    #: (the arrays are never modified in place: shared by copies)
    stage: tuple = (None, None)
    #: the ground image's area-mean normal velocity λ̄_g on the disk at this state, and at the previous state under
    #: the same ground (the midpoint extrapolation of the mass flow, docs/theory.md §7.5); 0 and None without ground
    lambda_g: float = 0.0
    lambda_g_prev: float | None = None
    #: (Δg_c, Δg_s): the image's odd Galerkin coefficients on the disk at this state, added to M_NH α for the
    #: outputs that project the on-disk inflow (λ_0, λ_1c, λ_1s, the induced power); None without ground
    ground_nh: tuple | None = None

    def nh_states(self, model: FiniteStateModel) -> tuple[np.ndarray, np.ndarray]:
        """M_NH α per set (docs/theory.md §12): carried when the state came from a step, else computed."""
        if self.nh is not None and self.nh[0] is self.alpha_c and self.nh[1] is self.alpha_s:
            return self.nh[2], self.nh[3]
        return model.cos.M_NH @ self.alpha_c, model.sin.M_NH @ self.alpha_s

    def copy(self) -> CoreState:
        row = None if self.consistency_row is None else self.consistency_row.copy()
        drow = None if self.consistency_drow is None else self.consistency_drow.copy()
        a_c, a_s = self.alpha_c.copy(), self.alpha_s.copy()
        nh = None
        if self.nh is not None and self.nh[0] is self.alpha_c and self.nh[1] is self.alpha_s:
            nh = (a_c, a_s, self.nh[2].copy(), self.nh[3].copy())
        return CoreState(
            a_c, a_s, self.lambda_m, self.lambda_m_prev, self.steps, self.clamp_count, self.flow, row, drow,
            self.consistency_x, self.h_prev, nh, self.stage, self.lambda_g, self.lambda_g_prev,
            None if self.ground_nh is None else (self.ground_nh[0].copy(), self.ground_nh[1].copy()),
        )  # fmt: skip


def _moved(key0: tuple, key: tuple, bound: float) -> bool:
    """The coefficients (X, V_T, V_m, h) have moved by more than ``bound`` (FixedStepCore.stage_max_change; absolute
    for X, relative for the rest) since the factorisation."""
    return (abs(key[0] - key0[0]) > bound
            or any(abs(a - b) > bound * abs(b) for a, b in zip(key[1:], key0[1:], strict=True)))  # fmt: skip


def _stage_solve(lu, r, dl0, dx, D, dghv, exact: bool) -> np.ndarray:
    """W with A W = r, A = L(X) + D γhV, from the LU of A₀ at (X₀, V₀, h₀): W₀ = A₀⁻¹r, then one refinement step
    W = W₀ + A₀⁻¹(A₀ − A)W₀ with A₀ − A = (X₀ − X) L'(X₀) + D(γh₀V₀ − γhV) + O(ΔX²), unless A₀ is A."""
    w, _ = lapack.dgetrs(*lu, r)
    if not exact:
        res = D @ (dghv * w)
        if dx != 0.0:
            res += dx * (dl0 @ w)
        w += lapack.dgetrs(*lu, res, overwrite_b=True)[0]
    return w


class FixedStepCore:
    """Advances the NH states of a ``FiniteStateModel`` by fixed steps.

    mode 'rotor': inputs τ (state vectors), μ, λ_f; time in Ωt; V, χ from the states (nonlinear).
    mode 'linear': inputs τ; V = 1, χ = ``skew_rad`` fixed; time V∞t/R.
    ``vrs`` (rotor mode): the mass-flow law, None for momentum theory or one of ``inflow_core.vrs.VRS_MODELS``
    (Johnson's empirical curve through the vortex-ring state, docs/theory.md §7.6).  The ground is a per-step input
    (``step``'s ground_height and ground_normal, docs/theory.md §7.5).
    ``stage_max_change``: the coefficient move that forces a new LU of the stage matrices before ``stage_refresh``
    steps (module docstring; 0: an LU whenever they change).  ``stage_refresh`` and ``consistency_refresh``: the
    steps between the periodic refreshes of the stage LU and of the mean-inflow row (None: STAGE_REFRESH and
    CONSISTENCY_REFRESH; the rotor FMU sets them from its step, rotor_inflow_fmu.generate.rotor_refresh_steps).
    ``factorisations`` counts the LUs made (a diagnostic, not part of the state).
    """

    def __init__(self, model: FiniteStateModel, dt: float, mode: str = "rotor", skew_rad: float = 0.0,
                 vrs: str | None = None, stage_max_change: float = STAGE_MAX_CHANGE, stage_refresh: int | None = None,
                 consistency_refresh: int | None = None) -> None:  # fmt: skip
        if not (math.isfinite(dt) and dt > 0):
            raise InflowConfigError(f"step dt must be finite and > 0, got {dt!r}")
        self.stage_max_change = check_stage_max_change(stage_max_change)
        # the module's constants read here, not at import: a test may set them
        stage_refresh = STAGE_REFRESH if stage_refresh is None else stage_refresh
        consistency_refresh = CONSISTENCY_REFRESH if consistency_refresh is None else consistency_refresh
        self.stage_refresh = check_refresh_steps("stage_refresh", stage_refresh)
        self.consistency_refresh = check_refresh_steps("consistency_refresh", consistency_refresh)
        self.factorisations = 0
        if mode not in ("rotor", "linear"):
            raise InflowConfigError(f"mode must be 'rotor' or 'linear', got {mode!r}")
        self.vrs = check_vrs(vrs)
        if vrs is not None and mode != "rotor":
            raise InflowConfigError(f"vrs {vrs!r} is a mass-flow law of rotor mode; linear mode has V = 1")
        self.model = model
        self._dt = float(dt)
        self.mode = mode
        self._linear_flow = model.linear_flow(skew_rad) if mode == "linear" else None
        self.state = self.initial_state()

    @property
    def dt(self) -> float:
        """The fixed step [Ωt in rotor mode, V∞t/R in linear mode]; fixed for the core's life (the midpoint
        extrapolation assumes it): make a new core for another step."""
        return self._dt

    def initial_state(self, lambda_m: float = 0.0) -> CoreState:
        return CoreState(np.zeros(self.model.cos.size), np.zeros(self.model.sin.size), lambda_m, None)

    def reset(self) -> None:
        self.state = self.initial_state()

    def initialize_steady(self, tau_c, tau_s, mu: float = 0.0, lambda_f: float = 0.0,
                          ground_height: float | None = None, ground_normal=(0.0, 0.0, 1.0)) -> CoreState:  # fmt: skip
        """Start from the steady state of these inputs (rotor mode: momentum λ_m; linear mode: M_NH α = L τ).

        Starting from rest in hover is legal but slow: with no mass flow V is floored at MIN_MASS_FLOW and the
        states grow on the time scale K/V.  Importers should initialise here, as a trimmed simulation does.
        With a ground (rotor mode) or the core's ``vrs`` law: ``FiniteStateModel.steady_rotor``'s extended state.
        """
        if self.mode == "rotor" and (ground_height is not None or self.vrs is not None):
            g_c, g_s, lam, flow = self.model.steady_rotor_nh(tau_c, tau_s, mu, lambda_f, ground_height=ground_height,
                                                             ground_normal=ground_normal, vrs=self.vrs)  # fmt: skip
            a_c, a_s = self.model.cos.M_NH_inv @ g_c, self.model.sin.M_NH_inv @ g_s
            ground_nh, lam_g = None, 0.0
            if ground_height is not None:
                geom = ground_geometry(ground_height, ground_normal)
                dg_c, dg_s, lam_g = self.model.ground_interference().terms(g_c, g_s, geom)
                ground_nh = (dg_c, dg_s)
            self.state = CoreState(a_c, a_s, float(lam), None, 0, flow.clamped, flow, nh=(a_c, a_s, g_c, g_s),
                                   lambda_g=lam_g, ground_nh=ground_nh)  # fmt: skip
            return self.state
        if self.mode == "rotor":
            _, _, lam, flow = self.model.steady_rotor(tau_c, tau_s, mu, lambda_f)
        else:
            lam, flow = 0.0, self._linear_flow
        g_c, g_s = (self.model.steady_nh(s, t, flow) for s, t in zip(self.model.sets, (tau_c, tau_s), strict=True))
        a_c, a_s = self.model.cos.M_NH_inv @ g_c, self.model.sin.M_NH_inv @ g_s
        self.state = CoreState(a_c, a_s, float(lam), None, 0, 0, flow, nh=(a_c, a_s, g_c, g_s))
        return self.state

    def flow_for(self, lambda_m: float, mu: float, lambda_f: float) -> FlowCoefficients:
        if self.mode == "linear":
            return self._linear_flow
        if self.vrs is not None:
            return vrs_flow(lambda_m, mu, lambda_f, self.vrs)
        return self.model.rotor_flow(lambda_m, mu, lambda_f)

    def step(self, tau_c, tau_s, mu: float = 0.0, lambda_f: float = 0.0, h: float | None = None,
             ground_height: float | None = None, ground_normal=(0.0, 0.0, 1.0)) -> CoreState:  # fmt: skip
        """One step with loads τ (and flight state μ, λ_f in rotor mode) held over the step (zero-order hold).

        ``h`` overrides the step length for this step (rotor mode with a varying rotor speed: h = Ω dt); by default
        the core's fixed ``dt``.  ``ground_height`` [R] and ``ground_normal`` (unit, rotor frame, from the hub
        toward the ground), held over the step like the flight state: the ground's image (docs/theory.md §7.5),
        whose mean normal velocity λ̄_g on the disk joins λ_f in the mass flow and skew (extrapolated to the step's
        midpoint as λ_m is) and whose Galerkin coefficients are carried in ``CoreState.ground_nh``.  None: no
        ground, and the step is the one without it to the bit.
        """
        geom = None if ground_height is None else ground_geometry(ground_height, ground_normal)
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
        nh = st.nh_states(self.model)
        lf_flow = lambda_f
        ground = self.model.ground_interference() if geom is not None and geom.active else None
        if ground is not None:  # λ̄_g of this state under this step's ground, extrapolated to the midpoint like λ_m
            lam_g0 = ground.mean(nh[0], nh[1], geom)
            lam_g_mid = lam_g0
            if st.lambda_g_prev is not None and st.h_prev > 0.0:
                lam_g_mid += 0.5 * (h / st.h_prev) * (st.lambda_g - st.lambda_g_prev)
            if self.mode == "rotor":
                lf_flow = lambda_f + lam_g_mid  # docs/theory.md §7.5: the image's mean joins the normal flow
        flow = self.flow_for(lam_mid, mu, lf_flow)
        new_alpha, new_nh, stage = [], [], list(st.stage)
        key = (flow.X, flow.V_T, flow.V_m, h)
        gh = GAMMA_SDIRK * h
        L_cos = None  # L(X) of the cosine set when this step forms it (a refresh), shared with the mean-inflow row
        if stage[0] is None or (stage[0][0] != key and (st.steps % self.stage_refresh == 0
                                                        or _moved(stage[0][0], key, self.stage_max_change))):  # fmt: skip
            self.factorisations += 1
            L_cos = self.model.cos.influence(flow.X)
            stage = [None if s.size == 0 else self._factorise(s, flow, h, L_cos if k == 0 else s.influence(flow.X))
                     for k, s in enumerate(self.model.sets)]  # fmt: skip
        exact = stage[0][0] == key  # the factorisation is of this very A: no refinement
        for k, (sset, alpha, tau) in enumerate(zip(self.model.sets, (st.alpha_c, st.alpha_s), (tau_c, tau_s),
                                                   strict=True)):  # fmt: skip
            if sset.size == 0:
                new_alpha.append(alpha)
                new_nh.append(nh[k])
                continue
            key0, lu, dl0, ghv0 = stage[k]
            v = sset.v_vector(flow)
            ghv = gh * v
            # A₀ − A = (L(X₀) − L(X)) + D(γh₀V₀ − γhV), the first to O(ΔX²) by L'(X₀) (module docstring)
            dx, dghv = key0[0] - flow.X, ghv0 - ghv
            D = sset.D
            base = nh[k]  # M_NH α
            d_tau = D @ tau
            gd_tau = gh * d_tau
            w1 = _stage_solve(lu, base + gd_tau, dl0, dx, D, dghv, exact)
            f1 = d_tau - D @ (v * w1)  # M_NH α*(stage 1) = D(τ − V W1)
            rhs2 = base + ((1.0 - GAMMA_SDIRK) * h) * f1 + gd_tau
            w2 = _stage_solve(lu, rhs2, dl0, dx, D, dghv, exact)
            # M_NH α_new = L W2 = rhs2 − γh D V W2 (the stage equation): D is 6 % filled, so the C runtime
            # forms this product sparse, without a dense L·W2
            new_nh.append(rhs2 - gh * (D @ (v * w2)))
            new_alpha.append(sset.M_NH_inv @ new_nh[-1])
        lf_mean, lam_g_new, ground_nh = lambda_f, 0.0, None
        if ground is not None:  # the new state's image terms, and the normal flow its own λ_m is consistent with
            dg_c, dg_s, lam_g_new = ground.terms(new_nh[0], new_nh[1], geom)
            ground_nh = (dg_c, dg_s)
            if self.mode == "rotor":
                lf_mean = lambda_f + lam_g_new
        row, drow, row_x = st.consistency_row, st.consistency_drow, st.consistency_x
        if self.mode == "rotor":  # the cosine set always holds (0, 1)
            if row is None or st.steps % self.consistency_refresh == 0 or abs(flow.X - row_x) > CONSISTENCY_MAX_DX:
                row, drow = self._mean_inflow_rows(self.model.cos.influence(flow.X) if L_cos is None else L_cos, flow.X)
                row_x = flow.X
            g = new_nh[0][: self.model.cos.n_odd]  # (M_NH α_c)_odd
            new_lambda = self._mean_inflow(row, drow, row_x, g, flow, mu, lf_mean)
        else:
            new_lambda = st.lambda_m
        # one sum per set: a sum of finite states is finite unless they reach 1e305, far past any blow-up check
        if not (math.isfinite(new_alpha[0].sum()) and math.isfinite(new_alpha[1].sum()) and math.isfinite(new_lambda)):
            raise InflowConfigError("the step produced non-finite states; check the inputs")
        clamps = flow.clamped if geom is None else flow.clamped + geom.clamped
        self.state = CoreState(
            new_alpha[0], new_alpha[1], new_lambda, st.lambda_m, st.steps + 1, st.clamp_count + clamps, flow,
            row, drow, row_x, h, (new_alpha[0], new_alpha[1], new_nh[0], new_nh[1]), tuple(stage),
            lam_g_new, None if ground is None else lam_g0, ground_nh,
        )  # fmt: skip
        return self.state

    @staticmethod
    def _factorise(sset, flow: FlowCoefficients, h: float, L: np.ndarray) -> tuple:
        """(coefficients, LU of the SDIRK stage matrix A = L + D γhV of M_NH α* = D(τ − V L⁻¹ M_NH α) (docs/theory.md
        §2.7, 12), L'(X), γhV) at these coefficients, L = L(X) given (``CoreState.stage``)."""
        ghv = (GAMMA_SDIRK * h) * sset.v_vector(flow)
        lu, piv, info = lapack.dgetrf(L + sset.D * ghv)
        if info != 0:
            raise InflowConfigError(f"stage matrix of the {sset.kind} set is singular (info={info})")
        return (flow.X, flow.V_T, flow.V_m, h), (lu, piv), sset.influence_dx(flow.X), ghv

    def _mean_inflow_rows(self, L_cos: np.ndarray, x: float) -> tuple[np.ndarray, np.ndarray]:
        """q = e0ᵀ L_oo(X)⁻¹ and dq/dX = −q L_oo'(X) L_oo(X)⁻¹ for the (0,1) row (``model.mean_inflow``)."""
        cos = self.model.cos
        k = cos.n_odd
        lu, piv, info = lapack.dgetrf(L_cos[:k, :k])
        if info != 0:
            raise InflowConfigError(f"odd influence block is singular at X = {x!r}")
        e0 = np.zeros(k)
        e0[cos.index_01] = 1.0
        q, _ = lapack.dgetrs(lu, piv, e0, trans=1)
        t = q @ cos.influence_dx(x)[:k, :k]
        dq, _ = lapack.dgetrs(lu, piv, t, trans=1)
        return q, -dq

    def _mean_inflow(self, row, drow, row_x, g, flow_mid, mu, lambda_f) -> float:
        """λ_m of the new state (``model.mean_inflow``) with L_oo at the state's own skew (docs/theory.md §2.6, 7.2):
        λ = (2/√3) q(X(λ))·g, g = (M_NH α)_odd, with q(X) = q(X_r) + (X − X_r) q'(X_r) — X − X_r = O(h) (X_r is at
        most CONSISTENCY_REFRESH steps old), so second order is kept; exact where X is constant (hover, axial).
        The scalar equation is solved by two Newton steps from the midpoint skew."""
        a = float(row @ g)
        b = float(drow @ g)
        lam = MEAN_INFLOW_GAIN * (a + (flow_mid.X - row_x) * b)
        for _ in range(2):
            x, dx = self.model.skew_parameter(lam, mu, lambda_f)
            res = lam - MEAN_INFLOW_GAIN * (a + (x - row_x) * b)
            lam -= res / (1.0 - MEAN_INFLOW_GAIN * b * dx)
        return lam
