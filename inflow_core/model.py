"""The finite-state model: precomputed matrices, mass flow and skew, loads, steady and frequency solutions.

Equations (docs/theory.md §4.4, 2.6, 7.1–7.2), per state set (cosine and sine separately):

    M_NH α* + D V L(χ)⁻¹ M_NH α = D τ

α holds the Nowak–He variables (the odd, Peters–He-like states α_n^m) followed by the even Morillo–Duffy states
a_n^m.  τ is the potential loading coefficient of the odd states (τ = τPH/2); τ_even = 0 (docs/theory.md §4.3, 10.2:
the even functions carry no pressure jump).  Keeping only odd states gives M_NH = I, D = K⁻¹: Peters–He.

Two non-dimensional modes (docs/conventions.md):
* linear: V = 1, χ given, time V∞t/R, velocities over V∞ (the paper's validation);
* rotor:  V = diag(V_T, V_m, …) from μ, λ_f and the momentum mean inflow λ_m, χ = atan2(μ, λ_f + λ_m),
          time Ωt, velocities over ΩR, loads over ρπR²(ΩR)² and ρπR³(ΩR)².

A useful change of variables (used by the stepper and the steady solution): W := L⁻¹ M_NH α.  Then the equation
reads L W* ≈ D(τ − V W) for frozen L and the steady state is simply W = V⁻¹ τ.  The momentum mean inflow is
λ_m = (2/√3)[L_oo⁻¹ (M_NH α)_odd]_(0,1) (``mean_inflow``), equal to (2/√3) W_(0,1) = C_T/(2 V_T) in any steady state.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .errors import InflowConfigError, InflowDimensionError
from .legendre import radial_shape_phi
from .loading import Loading
from .matrices import StateMatrices, Truncation
from .spheroidal import Mode

__all__ = [
    "MIN_MASS_FLOW",
    "FlowCoefficients",
    "FiniteStateModel",
    "StateSet",
    "check_matrix",
]

#: Floor of V_T and V_m [-] (rotor mode).  Momentum theory has no mass flow at the ideal autorotation point
#: (λ_f + λ_m = 0, μ = 0) and a negative V_m inside the vortex-ring state; both would remove the damping of the
#: states (time constant K/V → ∞ or growth).  The floor keeps every state decaying (time constant <= K/1e-3 ≈ 600
#: rad) and finite; every use is counted in ``FlowCoefficients.clamped``.
MIN_MASS_FLOW = 1e-3

MEAN_INFLOW_GAIN = 2.0 / math.sqrt(3.0)  # λ_m = (2/√3) [L⁻¹ M_NH α]_(0,1)   docs/theory.md §2.6, 4.4


def check_matrix(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """A float array of exactly ``shape``, finite, or InflowDimensionError/InflowConfigError naming it."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise InflowDimensionError(f"{name} has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise InflowConfigError(f"{name} has non-finite entries")
    return arr


@dataclass(frozen=True)
class FlowCoefficients:
    """Mass-flow parameters and skew of one evaluation (docs/theory.md §2.6).

    V_T [-]    total flow through the disk, on the (0,1) equation
    V_m [-]    mass-flow parameter, on every other equation
    skew_rad   wake skew χ = atan2(μ, λ_f + λ_m) [rad]
    X [-]      tan(χ/2)
    clamped    how many of V_T, V_m were raised to MIN_MASS_FLOW (0, 1 or 2)
    """

    V_T: float
    V_m: float
    skew_rad: float
    X: float
    clamped: int = 0
    reversed: bool = False  # λ_f + λ_m < 0: the flow goes up through the disk (windmill brake)
    #: the ground image's area-mean normal velocity λ̄_g [-] that entered V and χ with λ_f (docs/theory.md §7.5)
    ground_inflow: float = 0.0


class StateSet:
    """Precomputed data of one state set (cosine 'c' or sine 's') of a truncation (docs/theory.md §12 set-up)."""

    def __init__(self, truncation: Truncation, kind: str) -> None:
        sm = StateMatrices(truncation, kind)
        self.kind = kind
        self.states = sm.states
        self.size = sm.size
        self.n_odd = sm.n_odd
        n = self.size
        self.gamma = check_matrix(f"Γ ({kind})", sm.gamma, (n, n))
        self.D = check_matrix(f"D ({kind})", sm.D, (n, n))
        self.M_NH = check_matrix(f"M_NH ({kind})", sm.M_NH, (n, n))
        self.M_NH_inv = check_matrix(f"M_NH⁻¹ ({kind})", np.linalg.inv(sm.M_NH), (n, n))
        self.A_inv = check_matrix(f"A⁻¹ ({kind})", np.linalg.inv(sm.A), (self.n_odd, self.n_odd))
        self.S = np.diag(sm.S).copy()
        # X-power exponents of L (docs/theory.md §2.5): F = X^{p1} + sign X^{p2}, with p2 = −1 meaning "no second term"
        r = np.array([s[0] for s in self.states])[:, None]
        m = np.array([s[0] for s in self.states])[None, :]
        lo = np.minimum(r, m)
        sgn = np.where(lo % 2 == 0, 1.0, -1.0)
        if kind == "c":
            self.p1 = np.where(r == 0, m + 0 * r, np.abs(m - r))
            self.sign = np.where(r == 0, 0.0, sgn)
        else:
            self.p1 = np.abs(m - r)
            self.sign = -sgn
        self.p2 = (m + r) + 0 * r
        self.max_power = int(self.p2.max()) if n else 0
        self.index_01 = self.states.index((0, 1)) if (0, 1) in self.states else None
        self.is_odd = np.array([(mm + nn) % 2 == 1 for mm, nn in self.states])
        self._powers = np.arange(self.max_power + 1, dtype=float)
        # the few distinct (p1, p2, sign) of the entries (≈ 300 of 5476 for (12, 8)): per call F is formed for
        # these only and spread by one gather, the same arithmetic per entry as forming it entry by entry
        combos = np.stack([self.p1.ravel(), self.p2.ravel(), self.sign.ravel()], axis=1)
        uniq, inverse = np.unique(combos, axis=0, return_inverse=True)
        self._u_p1, self._u_p2 = uniq[:, 0].astype(int), uniq[:, 1].astype(int)
        self._u_sign = uniq[:, 2].astype(float)
        self._u_inverse = inverse.reshape(n, n) if n else np.zeros((0, 0), dtype=int)

    def influence(self, x: float) -> np.ndarray:
        """L(X) = (X^{p1} + sign X^{p2}) ∘ Γ (docs/theory.md §2.5, 4.2)."""
        xp = x**self._powers
        f = xp[self._u_p1] + self._u_sign * xp[self._u_p2]
        return f.take(self._u_inverse) * self.gamma

    def influence_dx(self, x: float) -> np.ndarray:
        """dL/dX."""
        powers = self._powers
        dxp = powers * np.where(powers > 0, x ** np.maximum(powers - 1, 0), 0.0)
        f = dxp[self._u_p1] + self._u_sign * dxp[self._u_p2]
        return f.take(self._u_inverse) * self.gamma

    def v_vector(self, flow: FlowCoefficients) -> np.ndarray:
        """Diagonal of V: V_T on the (0,1) equation, V_m on every other (docs/theory.md §2.6, 7.1)."""
        v = np.full(self.size, flow.V_m)
        if self.index_01 is not None:
            v[self.index_01] = flow.V_T
        return v

    def md_coefficients(self, alpha: np.ndarray) -> np.ndarray:
        """Morillo–Duffy coefficients a from NH states: a_odd = A⁻¹ α_odd, a_even = α_even (docs/theory.md §4.4)."""
        a = np.array(alpha, dtype=float, copy=True)
        a[: self.n_odd] = self.A_inv @ alpha[: self.n_odd]
        return a


class FiniteStateModel:
    """Huang–Peters finite-state inflow for one truncation (M_o, M_e); Peters–He when M_e is None.

    Precomputes every skew-independent matrix once (docs/theory.md §12); per evaluation only the X-powers of L(χ), V and
    λ_m are formed.  Stateless: the time stepper (``inflow_core.stepper``) owns the state.
    """

    def __init__(self, odd: int = 12, even: int | None = 8) -> None:
        self.truncation = Truncation(odd, even)
        self.cos = StateSet(self.truncation, "c")
        self.sin = StateSet(self.truncation, "s")
        self.sets = (self.cos, self.sin)
        self._share_harmonic_blocks()

    def alpha_from_nh(self) -> np.ndarray:
        """blockdiag(M_NH⁻¹ cos, M_NH⁻¹ sin): α from M_NH α for the stacked [cos, sin] states.  Output maps that act
        on α are multiplied by it once, offline, so that outputs are formed from M_NH α (what the stepper
        carries) without rounding through α: for (12, 8) that is 1e3 times less rounding."""
        return scipy.linalg.block_diag(self.cos.M_NH_inv, self.sin.M_NH_inv)

    def _share_harmonic_blocks(self) -> None:
        """M_NH and M_NH⁻¹ are block diagonal per harmonic m, and a sine block equals the cosine block of the same m
        (docs/theory.md §12): the sine set takes the cosine set's numbers, so that the two agree to the bit (they were
        built apart and differed by 3e-16, which M_NH⁻¹ turns into 1e-9 with cond(M_NH) ≈ 4e6).  Then M_NH commutes
        exactly with a rotation of the azimuth origin, which mixes each (m, n) cosine state with its sine pair."""
        c, s = self.cos, self.sin
        if s.size == 0:
            return
        ic = [c.states.index(st) for st in s.states]
        for name in ("M_NH", "M_NH_inv"):
            getattr(s, name)[:, :] = getattr(c, name)[np.ix_(ic, ic)]

    # ---------------------------------------------------------------------------------------------------------
    # mass flow and skew
    # ---------------------------------------------------------------------------------------------------------
    @staticmethod
    def rotor_flow(lambda_m: float, mu: float, lambda_f: float) -> FlowCoefficients:
        """V_T, V_m, χ from the mean inflow λ_m and the flight state μ, λ_f (docs/theory.md §2.6, 7.1–7.2).

        V_T = sqrt(μ² + (λ_f + λ_m)²), V_m = [μ² + (λ_f + λ_m)(λ_f + 2λ_m)]/V_T, χ = atan2(μ, λ_f + λ_m).
        Both V are floored at MIN_MASS_FLOW (counted).  χ is taken in [0, π/2]: a wake blown up through the disk
        (λ_f + λ_m < 0, windmill brake) is handled as its mirror image, and |μ| is used (μ >= 0 by convention).
        In that mirrored case the wake lies above the disk, so the "above the disk" field of ``outputs`` is then
        the wake side: ``FlowCoefficients.reversed`` says so.
        """
        for name, val in (("lambda_m", lambda_m), ("mu", mu), ("lambda_f", lambda_f)):
            if not math.isfinite(val):
                raise InflowConfigError(f"{name} must be finite, got {val!r}")
        normal = lambda_f + lambda_m
        mu = abs(mu)
        v_t = math.hypot(mu, normal)
        clamped = 0
        if v_t < MIN_MASS_FLOW:
            v_t_eff = MIN_MASS_FLOW
            clamped += 1
        else:
            v_t_eff = v_t
        v_m = (mu * mu + normal * (lambda_f + 2.0 * lambda_m)) / v_t_eff
        if v_m < MIN_MASS_FLOW:
            v_m = MIN_MASS_FLOW
            clamped += 1
        chi = math.atan2(mu, abs(normal)) if (mu > 0 or normal != 0) else 0.0
        return FlowCoefficients(
            V_T=v_t_eff, V_m=v_m, skew_rad=chi, X=math.tan(chi / 2.0), clamped=clamped, reversed=normal < 0.0
        )

    @staticmethod
    def skew_parameter(lambda_m: float, mu: float, lambda_f: float) -> tuple[float, float]:
        """X = tan(χ/2) with χ = atan2(|μ|, |λ_f + λ_m|), and dX/dλ_m (docs/theory.md §2.6)."""
        n = lambda_f + lambda_m
        mu = abs(mu)
        r2 = mu * mu + n * n
        if r2 == 0.0:
            return 0.0, 0.0
        chi = math.atan2(mu, abs(n))
        x = math.tan(chi / 2.0)
        dchi = -mu * math.copysign(1.0, n) / r2
        return x, 0.5 * (1.0 + x * x) * dchi

    @staticmethod
    def linear_flow(skew_rad: float) -> FlowCoefficients:
        """Linear mode: V = 1, χ given (docs/conventions.md)."""
        if not (math.isfinite(skew_rad) and 0.0 <= skew_rad <= math.pi / 2 + 1e-12):
            raise InflowConfigError(f"skew angle must be within [0, 90] deg, got {math.degrees(skew_rad)!r} deg")
        chi = min(skew_rad, math.pi / 2)
        return FlowCoefficients(V_T=1.0, V_m=1.0, skew_rad=chi, X=math.tan(chi / 2.0))

    # ---------------------------------------------------------------------------------------------------------
    # loads -> τ
    # ---------------------------------------------------------------------------------------------------------
    def tau_from_loading(self, loading: Loading) -> tuple[np.ndarray, np.ndarray]:
        """State-ordered τ vectors (cos, sin) from potential coefficients; every mode must be an odd state."""
        tau_c = np.zeros(self.cos.size, dtype=complex)
        tau_s = np.zeros(self.sin.size, dtype=complex)
        for mode, value in loading.coefficients.items():
            target, vec = (self.cos, tau_c) if mode.kind == "c" else (self.sin, tau_s)
            key = (mode.m, mode.n)
            if key not in target.states:
                raise InflowConfigError(
                    f"loading mode (m={mode.m}, n={mode.n}) is outside the truncation (M_o={self.truncation.odd})"
                )
            vec[target.states.index(key)] += value
        if loading.is_real:
            return tau_c.real.copy(), tau_s.real.copy()
        return tau_c, tau_s

    def tau_from_rotor_coefficients(self, ct: float, cmx: float = 0.0, cmy: float = 0.0):
        """τ from C_T and the hub roll (about x, advancing side down +) and pitch (about y, nose up +) moment
        coefficients over ρπR³(ΩR)² (docs/theory.md §2.3): τ_1^0 = (√3/4) C_T, τ_2^1 = ½ sqrt(15/2) C_c, τ_2^1s = ½
        sqrt(15/2) C_s, with C_c = −C_M (pitch) and C_s = −C_L (roll)."""
        for name, val in (("C_T", ct), ("roll moment coefficient", cmx), ("pitch moment coefficient", cmy)):
            if not math.isfinite(val):
                raise InflowConfigError(f"{name} must be finite, got {val!r}")
        coeffs = {Mode(0, 1): math.sqrt(3.0) / 4.0 * ct}
        if self.truncation.odd >= 1:
            coeffs[Mode(1, 2, "c")] = 0.5 * math.sqrt(7.5) * (-cmy)
            coeffs[Mode(1, 2, "s")] = 0.5 * math.sqrt(7.5) * (-cmx)
        elif cmx or cmy:
            raise InflowConfigError("hub moments need M_o >= 1 (the (1,2) states)")
        return self.tau_from_loading(Loading(coeffs))

    def tau_from_blade_forces(self, forces, r_bar, psi_blades, scale: float):
        """τ from blade-element normal forces (docs/theory.md §2.3).

        forces      (N_b, N_e) normal (thrust-direction) force of each element [N] (or any unit, see ``scale``)
        r_bar       (N_e,) element radii over R [-], 0 <= r̄ <= 1
        psi_blades  (N_b,) blade azimuths ψ [rad] (from downstream, in the rotation direction)
        scale       ρ Ω² R⁴ in the unit of ``forces`` [N]; τPH = Σ F φ trig / (π_m scale), τ = τPH/2
        """
        forces = np.asarray(forces, dtype=float)
        r_bar = np.asarray(r_bar, dtype=float)
        psi = np.asarray(psi_blades, dtype=float)
        if forces.ndim != 2 or forces.shape != (psi.size, r_bar.size):
            raise InflowDimensionError(
                f"forces has shape {forces.shape}, expected (blades, elements) = ({psi.size}, {r_bar.size})"
            )
        if not (np.all(np.isfinite(forces)) and np.all(np.isfinite(psi)) and math.isfinite(scale) and scale > 0):
            raise InflowConfigError("blade forces, azimuths and scale must be finite, scale > 0")
        if np.any((r_bar < 0) | (r_bar > 1)):
            raise InflowConfigError("element radii must lie in [0, 1] (over R)")
        pc, ps = self.blade_projection(r_bar, psi, scale)
        return pc @ forces.ravel(), ps @ forces.ravel()

    def blade_projection(self, r_bar, psi_blades, scale: float) -> tuple[np.ndarray, np.ndarray]:
        """The linear maps of ``tau_from_blade_forces``: τ_c = P_c F.ravel(), τ_s = P_s F.ravel() for forces F of
        shape (blades, elements) (docs/theory.md §2.3), to precompute for fixed element positions."""
        psi = np.asarray(psi_blades, dtype=float)
        out = []
        for sset, (radial, m) in zip(self.sets, self.radial_projection(r_bar), strict=True):
            trig = np.cos if sset.kind == "c" else np.sin
            proj = np.zeros((sset.size, psi.size * radial.shape[1]))
            for k in range(sset.n_odd):
                proj[k] = ((trig(m[k] * psi)[:, None] * radial[k][None, :]) / scale).ravel()
            out.append(proj)
        return out[0], out[1]

    def radial_projection(self, r_bar) -> list[tuple[np.ndarray, np.ndarray]]:
        """The azimuth-free part of the τ projection (docs/theory.md §2.3), per set: (n_odd × elements) rows ½
        φ_n^m(r̄)/π_m (π_m = 2π for m = 0, π otherwise) and the harmonic m of each row.  τ = Σ_blades trig(m ψ) (rows @
        F) / ρΩ²R⁴ with cos for the cosine set and sin for the sine set; for callers whose blade azimuths change every
        step."""
        r_bar = np.asarray(r_bar, dtype=float)
        out = []
        for sset in self.sets:
            states = sset.states[: sset.n_odd]
            rows = np.array([(0.5 / (2.0 * math.pi if m == 0 else math.pi)) * radial_shape_phi(m, n, r_bar)
                             for m, n in states]).reshape(len(states), r_bar.size)  # fmt: skip
            out.append((rows, np.array([m for m, _ in states], dtype=float)))
        return out

    # ---------------------------------------------------------------------------------------------------------
    # steady state and frequency response
    # ---------------------------------------------------------------------------------------------------------
    def steady_linear(self, tau_c, tau_s, skew_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """Steady NH states in linear mode: M_NH α = L τ (V = 1)."""
        flow = self.linear_flow(skew_rad)
        return tuple(self._steady_states(s, t, flow) for s, t in zip(self.sets, (tau_c, tau_s), strict=True))

    def _steady_states(self, sset: StateSet, tau, flow: FlowCoefficients) -> np.ndarray:
        return sset.M_NH_inv @ self.steady_nh(sset, tau, flow)

    @staticmethod
    def steady_nh(sset: StateSet, tau, flow: FlowCoefficients) -> np.ndarray:
        """M_NH α of the steady state of one set: L W with V W = τ (docs/theory.md §12)."""
        w = np.asarray(tau) / sset.v_vector(flow)
        return sset.influence(flow.X) @ w

    def steady_rotor(self, tau_c, tau_s, mu: float, lambda_f: float, tol: float = 1e-15, max_iter: int = 200, *,
                     ground_height: float | None = None, ground_normal=(0.0, 0.0, 1.0), vrs: str | None = None):
        """Steady nonlinear state in rotor mode: λ_m V_T(λ_m) = (2/√3) τ_1^0 (= C_T/2, momentum theory).

        ``ground_height`` [R] and ``ground_normal`` (unit, rotor frame, from the hub toward the ground) add the
        ground's image (docs/theory.md §7.5): its area-mean normal velocity λ̄_g on the disk, linear in the states,
        enters V and χ as λ_f does, solved to rounding with the states (secant iterations on λ̄_g); the returned
        flow carries it (``FlowCoefficients.ground_inflow``).  ``vrs`` selects Johnson's empirical mean inflow
        (docs/theory.md §7.6, ``inflow_core.vrs``) instead of momentum theory.  Without both, as follows.

        In descent the equation can have several roots.  The branch is chosen as momentum theory does, with
        λ_h = sqrt(|C_T|/2): for λ_f >= −2λ_h (climb, hover, moderate descent and the vortex-ring region) the largest
        root, the normal working state with flow down through the disk; for λ_f < −2λ_h (windmill brake) the
        smallest, with the flow up through the disk.  Negative thrust mirrors both.  The roots are bracketed on a
        fine grid and refined by bisection.  Returns (α_c, α_s, λ_m, flow).  The time-stepping core may settle on
        another branch when started elsewhere: both are attractors of the nonlinear equations in the VRS region.
        """
        if ground_height is not None or vrs is not None:
            g_c, g_s, lam, flow = self.steady_rotor_nh(tau_c, tau_s, mu, lambda_f, tol, max_iter,
                                                       ground_height=ground_height, ground_normal=ground_normal,
                                                       vrs=vrs)  # fmt: skip
            return self.cos.M_NH_inv @ g_c, self.sin.M_NH_inv @ g_s, lam, flow
        tau_c = np.asarray(tau_c, dtype=float)
        t01 = float(tau_c[self.cos.index_01]) if self.cos.index_01 is not None else 0.0
        target = MEAN_INFLOW_GAIN * t01  # = C_T/2 for τ_1^0 = (√3/4) C_T
        sign = 1.0 if target >= 0.0 else -1.0  # negative thrust: solve the mirrored problem (λ → −λ, λ_f → −λ_f)
        lam_h = math.sqrt(abs(target))
        lf = sign * lambda_f

        def g(lam):
            return lam * self.rotor_flow(lam, mu, lf).V_T - abs(target)

        if target == 0.0:
            lam = 0.0
        else:
            hi = abs(lf) + 2.0 * lam_h + 1e-3
            grid = np.linspace(0.0, hi, 4001)
            vals = np.array([g(v) for v in grid])
            idx = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)
            if idx.size == 0:
                raise InflowConfigError(f"no steady mean inflow found for C_T/2 = {target!r}, mu = {mu!r}")
            roots = [_bisect(g, grid[i], grid[i + 1], tol, max_iter) for i in idx]
            lam = max(roots) if lf >= -2.0 * lam_h else min(roots)
        lam *= sign
        flow = self.rotor_flow(lam, mu, lambda_f)
        return self._steady_states(self.cos, tau_c, flow), self._steady_states(self.sin, tau_s, flow), lam, flow

    def steady_rotor_nh(self, tau_c, tau_s, mu: float, lambda_f: float, tol: float = 1e-15, max_iter: int = 200, *,
                        ground_height: float | None = None, ground_normal=(0.0, 0.0, 1.0), vrs: str | None = None):
        """``steady_rotor`` with the ground and/or the VRS law, returning (M_NH α_c, M_NH α_s, λ_m, flow): the products
        the stepper carries, never formed back from α (cond(M_NH) ≈ 4e6 for (12, 8)).  λ̄_g is the fixed point of
        λ̄_g ↦ the image's mean of the steady state with λ_f + λ̄_g (secant iterations; the map's slope is about
        λ̄_g/(2λ_m), below 0.3), each state the existing momentum solution (or the curve's λ_m) at that normal flow."""
        from .vrs import check_vrs, steady_mean_inflow, vrs_flow

        check_vrs(vrs)
        tau_c = np.asarray(tau_c, dtype=float)
        tau_s = np.asarray(tau_s, dtype=float)
        geom = gi = None
        if ground_height is not None:
            from .ground import ground_geometry

            geom = ground_geometry(ground_height, ground_normal)
            gi = self.ground_interference() if geom.active else None

        def state_at(lam_g):
            lf = lambda_f + lam_g
            if vrs is None:
                _, _, lam, flow = self.steady_rotor(tau_c, tau_s, mu, lf, tol, max_iter)
            else:
                t01 = float(tau_c[self.cos.index_01]) if self.cos.index_01 is not None else 0.0
                lam = steady_mean_inflow(2.0 * MEAN_INFLOW_GAIN * t01, mu, lf, vrs)  # C_T = 2 (2/√3) τ_1^0
                flow = vrs_flow(lam, mu, lf, vrs)
            g_c, g_s = (self.steady_nh(s_, t_, flow) for s_, t_ in zip(self.sets, (tau_c, tau_s), strict=True))
            mean = gi.terms(g_c, g_s, geom)[2] if gi is not None else 0.0
            return lam, flow, g_c, g_s, mean

        x0, (lam, flow, g_c, g_s, mean) = 0.0, state_at(0.0)
        f0 = mean - x0
        x1 = mean
        for _ in range(100):
            if gi is None or f0 == 0.0:
                break
            lam, flow, g_c, g_s, mean = state_at(x1)
            f1 = mean - x1
            # 1e-14 of λ_m: a few ulps of the image's mean, which sums the products of both sets
            if abs(f1) <= 1e-14 * max(abs(lam), abs(x1)) or f1 == f0:
                x0 = x1
                break
            x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
        else:
            from .errors import InflowRuntimeError

            raise InflowRuntimeError(f"no steady ground inflow found for mu = {mu!r}, lambda_f = {lambda_f!r}, "
                                     f"ground height {ground_height!r}")  # fmt: skip
        flow = dataclasses.replace(flow, ground_inflow=x0, clamped=flow.clamped + (geom.clamped if geom else 0))
        return g_c, g_s, lam, flow

    def ground_interference(self):
        """The ground image's maps for this model (``inflow_core.ground.GroundInterference``), built on first use."""
        if getattr(self, "_ground", None) is None:
            from .ground import GroundInterference

            self._ground = GroundInterference(self)
        return self._ground

    def induced_power(self, tau_c, tau_s, g_c, g_s) -> float:
        """C_Pi = P_i/(ρπR²(ΩR)³) = (1/π)∫ (ΔP/ρ(ΩR)²) λ dA = (2/π) Σ_odd π_m τ_k g_k (docs/theory.md §7.5): the
        loads' induced power from the odd Galerkin coefficients g_k = (1/π_m)∫ P̄_n^m trig(mψ) λ dA of the on-disk
        inflow ((M_NH α)_odd, plus the ground's Δg), π_m = 2π for m = 0 and π otherwise."""
        total = 0.0
        for sset, tau, g in zip(self.sets, (tau_c, tau_s), (g_c, g_s), strict=True):
            k = sset.n_odd
            pi_m = np.array([2.0 * math.pi if m == 0 else math.pi for m, _ in sset.states[:k]])
            total += float(np.sum(pi_m * np.asarray(tau)[:k] * np.asarray(g)[:k]))
        return 2.0 / math.pi * total

    def frequency_response(self, tau_c, tau_s, omega: float, flow: FlowCoefficients):
        """Complex NH state amplitudes for loads τ̂ e^{iωt}: α̂ = (iω M_NH + D V L⁻¹ M_NH)⁻¹ D τ̂ (docs/theory.md §12).

        A negative ω is the reversed-time (anti-causal) response used by the adjoint field (docs/theory.md §5.1).
        """
        if not math.isfinite(omega):
            raise InflowConfigError(f"omega must be finite, got {omega!r}")
        out = []
        for sset, tau in zip(self.sets, (tau_c, tau_s), strict=True):
            L = sset.influence(flow.X)
            v = sset.v_vector(flow)
            # W-form: (iω L + D V) Ŵ = D τ̂, then M_NH α̂ = L Ŵ   (same as the docs/theory.md §12 formula, no L⁻¹)
            w = np.linalg.solve(1j * omega * L + sset.D * v[None, :], sset.D @ np.asarray(tau, dtype=complex))
            out.append(sset.M_NH_inv @ (L @ w))
        return out[0], out[1]

    def mean_inflow(self, alpha_c, flow: FlowCoefficients) -> float:
        """λ_m = (2/√3)[L_oo⁻¹ (M_NH α)_odd]_(0,1) (docs/theory.md §2.6: Peters–He's (2/√3)[L⁻¹α]_(0,1), on the
        projection).

        (M_NH α)_odd = α_odd + M_oe a_even is the pressure-weighted projection of the whole on-disk NH inflow onto
        the odd shapes: what a Peters–He model holds.  In any steady state it equals (L W)_odd = L_oo W_odd, so λ_m
        is (2/√3) W_(0,1) = C_T/(2 V_T): momentum theory, exactly as the full-L form (2/√3)[L⁻¹ M_NH α]_(0,1).  In
        transients the full-L form is not what the field does: after a thrust step its even-state part first pulls λ_m
        down (below zero for a 10× step with (4, 2): the mass flow collapses to its floor and the inflow runs away to
        10× its final value), while the on-disk inflow and this form rise monotonically (tests/test_stepper.py).
        For Peters–He alone (M_NH = I) the two forms are the same.
        """
        if self.cos.index_01 is None:
            return 0.0
        k = self.cos.n_odd
        g = (self.cos.M_NH @ np.asarray(alpha_c))[:k]
        w = np.linalg.solve(self.cos.influence(flow.X)[:k, :k], g)
        return float(MEAN_INFLOW_GAIN * w[self.cos.index_01])

    def consistent_mean_inflow(self, alpha_c, mu: float, lambda_f: float, guess: float = 0.0) -> float:
        """The λ_m of a state in rotor mode: the root of λ = (2/√3)[L(χ(λ))⁻¹ M_NH α]_(0,1), χ = χ(λ, μ, λ_f).

        (docs/theory.md §2.6, 7.2: skew and mass flow from the states.)  Secant iterations from ``guess``; the reference
        definition that the stepper reproduces to second order.
        """

        def g(lam):
            return lam - self.mean_inflow(alpha_c, self.rotor_flow(lam, mu, lambda_f))

        a, b = guess, guess + 1e-4
        ga, gb = g(a), g(b)
        for _ in range(50):
            if gb == ga:
                break
            a, b = b, b - gb * (b - a) / (gb - ga)
            ga, gb = gb, g(b)
            if abs(b - a) <= 1e-15 * max(1.0, abs(b)):
                break
        return b

    def rotor_rhs(self, alpha_c, alpha_s, tau_c, tau_s, mu: float, lambda_f: float, guess: float = 0.0):
        """Continuous right-hand side α* = M_NH⁻¹ D(τ − V L⁻¹ M_NH α) with V, χ from the state's own λ_m.

        Returns (dα_c, dα_s, λ_m).  For reference solutions (scipy ``solve_ivp``), not for the real-time path.
        """
        lam = self.consistent_mean_inflow(alpha_c, mu, lambda_f, guess)
        flow = self.rotor_flow(lam, mu, lambda_f)
        out = []
        for sset, alpha, tau in zip(self.sets, (alpha_c, alpha_s), (tau_c, tau_s), strict=True):
            w = np.linalg.solve(sset.influence(flow.X), sset.M_NH @ alpha)
            out.append(sset.M_NH_inv @ (sset.D @ (tau - sset.v_vector(flow) * w)))
        return out[0], out[1], lam

    def pitt_peters_inflow(self, alpha_c, alpha_s) -> tuple[float, float, float]:
        """(λ_0, λ_1c, λ_1s) of λ ≈ λ_0 + r̄(λ_1c cos ψ + λ_1s sin ψ) on the disk (docs/theory.md §2.2).

        The pressure-weighted Galerkin projections of the whole on-disk NH inflow onto φ_1^0 and φ_2^1:
        √3 α̃_1^0, sqrt(15/2) α̃_2^1, sqrt(15/2) β̃_2^1 with α̃ = (M_NH α)_odd = α_odd + M_oe a_even — the even
        states are not zero on the disk, so α_odd alone is not the Peters–He coefficient once they are present.
        Galerkin coefficients, not area means; λ_m is the momentum mean (docs/theory.md §2.6).
        """
        return self.pitt_peters_from_nh(self.cos.M_NH @ np.asarray(alpha_c), self.sin.M_NH @ np.asarray(alpha_s))

    def pitt_peters_from_nh(self, gc, gs) -> tuple[float, float, float]:
        """``pitt_peters_inflow`` from the products M_NH α per set (what the stepper carries)."""
        c, s = self.cos.states, self.sin.states
        l0 = math.sqrt(3.0) * float(gc[c.index((0, 1))].real)
        l1c = math.sqrt(7.5) * float(gc[c.index((1, 2))].real) if (1, 2) in c else 0.0
        l1s = math.sqrt(7.5) * float(gs[s.index((1, 2))].real) if (1, 2) in s else 0.0
        return l0, l1c, l1s


def _bisect(fun, lo: float, hi: float, tol: float, max_iter: int) -> float:
    flo = fun(lo)
    for _ in range(max_iter):
        mid = 0.5 * (lo + hi)
        fm = fun(mid)
        if fm == 0.0 or (hi - lo) < tol * max(1.0, abs(mid)):
            return mid
        if (fm < 0) == (flo < 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)
