"""A blade-element main rotor in the time domain: rigid flapping blades on offset hinges, advanced through each frame
in azimuth sub-steps, with the induced velocity at every element given (by the FMU's disk field).

SI throughout, hub axes (x to the nose, y right, z down the shaft); azimuth ψ from the tail in the rotation
direction; ``rotation_sense`` +1 for a rotor turning counter-clockwise seen from above (the AH-1S), −1 clockwise.

Kinematics (vectors in hub axes; the hub turns with the body rates ω = (p, q, r) and ω̇):

    e_r = (−cos ψ, s sin ψ, 0)        span direction of an unflapped blade, s the rotation sense
    e_ψ = ∂e_r/∂ψ = (sin ψ, s cos ψ, 0)   the direction the blade moves in (its leading edge)
    b   = cos β e_r − sin β e_z       the flapped blade (β > 0 up, e_z down the shaft)
    t   = ∂b/∂β = −sin β e_r − cos β e_z   up, normal to the blade in the flapping plane
    x   = e e_r + ρ b                 a point of the blade at ρ from the hinge (offset e)

The flap equation is the moment of the blade's inertial forces about its hinge, along the flap axis, equal to
that of the air loads: ∫ ρ a·t dm = ∫ ρ F·t dρ, with the inertial acceleration a = ẍ + 2ω×ẋ + ω̇×x + ω×(ω×x)
(the blade's weight and the hub's own acceleration are left out: together S_β (g + a_hub), about 5 % of the
centrifugal moment (I_β + e S_β) Ω² β_0 at 1 g for the AH-1S, an estimate).  With I_β = ∫ρ² dm and S_β = ∫ρ dm
about the hinge:

    I_β [β̈ + Ω² sin β cos β + 2Ω cos β (ω×e_ψ)·t + (ω̇×b)·t + (ω×(ω×b))·t]
      + e S_β [Ω² sin β + 2Ω (ω×e_ψ)·t + (ω̇×e_r)·t + (ω×(ω×e_r))·t] = M_air − K_β β

For small angles and a still hub this is I_β β̈ + (I_β + e S_β) Ω² β = M_air, the flap frequency
ν² = 1 + e S_β/I_β; with ω ≠ 0 it has the gyroscopic terms 2Ω(p cos ψ − q sin ψ) of the textbooks, which is not
assumed here but follows from the vectors (tests/test_rotor_be.py checks the gyroscope: with no air and e = 0 a
blade keeps its plane in inertial space while the hub pitches).

Air loads (quasi-steady strip theory): the air velocity relative to a blade point is V − ẋ − ω×x (V the free
stream at the hub plus the induced velocity w down the shaft).  With U_T = −(V − ẋ − ω×x)·e_ψ and
U_P = −(V − ẋ − ω×x)·t (down through the blade), φ = atan2(U_P, U_T), α = θ − φ, the lift and drag of the 2-D
section table (``blade_element.airfoil``: NACA 0012 with stall) give the normal force F_n = L cos φ − D sin φ
along t and the in-plane force F_d = L sin φ + D cos φ against e_ψ.  θ = θ_0 + θ_tw (r/R − r_tw) + θ_1c cos ψ +
θ_1s sin ψ.  No lift outboard of the tip-loss radius B R.

Hub loads: what the blades exert on the hub through their hinges, F = Σ (F_air − ∫ a dm), and its moment about
the hub centre Σ [e e_r × F + the air moment about the hinge less its flap component] (the hinge passes no flap
moment).  The ∫ a dm of the hinge offset's own mass (m e) is left out: in-plane it is radial and cancels between
the blades.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .blade_element import airfoil


def _cross(a, b) -> np.ndarray:
    """a × b over the last axis (broadcast): numpy's cross costs ~40 µs a call in its axis handling, this ~4 µs."""
    a, b = np.asarray(a), np.asarray(b)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)  # fmt: skip


@dataclass(frozen=True)
class BladeRotorSpec:
    blades: int
    radius_m: float
    chord_m: float
    twist_rad: float  # linear in r/R; θ = θ_0 + twist (r/R − twist_zero_at)
    hinge_offset_m: float
    flap_inertia_kgm2: float  # I_β about the hinge
    flap_mass_moment_kgm: float  # S_β about the hinge
    flap_spring_nm_rad: float = 0.0
    twist_zero_at: float = 0.0
    root_cutout: float = 0.15  # r/R where the lifting blade starts
    tip_loss_b: float = 0.97  # r/R beyond which the blade carries no lift (blade_element.RotorGeometryBE)
    elements: int = 16
    rotation_sense: float = 1.0

    def __post_init__(self) -> None:
        for name in ("radius_m", "chord_m", "flap_inertia_kgm2"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} must be finite and > 0")
        if self.blades < 1:
            raise ValueError(f"blades = {self.blades!r} must be >= 1")
        if not (0.0 <= self.hinge_offset_m <= self.root_cutout * self.radius_m * (1 + 1e-12)):
            raise ValueError(f"hinge_offset_m = {self.hinge_offset_m!r} must be in [0, the root cutout "
                             f"{self.root_cutout * self.radius_m:g} m] (the lifting blade is outboard of it)")
        if self.rotation_sense not in (1.0, -1.0):
            raise ValueError(f"rotation_sense = {self.rotation_sense!r} must be +1 or -1")


@dataclass
class HubLoads:
    """Loads on the hub, averaged over a frame [N, N m; hub axes], and the element normal forces the frame's
    sub-steps saw (for the inflow model's τ, ``coupling_be.TauProjection``)."""

    force: np.ndarray  # (3,)
    moment: np.ndarray  # (3,) about the hub centre
    torque_nm: float  # the rotor's drag torque about the shaft, against the rotation (power = torque · Ω)
    thrust_n: float  # −force_z: up the shaft
    normal_forces: np.ndarray  # (substeps, blades, elements) F_n [N], for the τ projection
    psi_blades: np.ndarray  # (substeps, blades) the azimuths they were taken at


class BladeRotor:
    """The flapping blades' state and their advance over one frame (``step``)."""

    def __init__(self, spec: BladeRotorSpec, substep_rad: float = math.radians(5.0)) -> None:
        self.spec = spec
        self.substep_rad = substep_rad
        edges = np.linspace(spec.root_cutout, spec.tip_loss_b, spec.elements + 1)
        self.r_bar = 0.5 * (edges[1:] + edges[:-1])  # element centres over R
        self.dr_m = np.diff(edges) * spec.radius_m
        self.rho_m = self.r_bar * spec.radius_m - spec.hinge_offset_m  # from the hinge
        self.psi = 0.0  # blade 0's azimuth [rad]
        self.beta = np.zeros(spec.blades)  # flap [rad], up
        self.beta_dot = np.zeros(spec.blades)  # [rad/s]
        self._offsets = 2.0 * math.pi * np.arange(spec.blades) / spec.blades
        #: (azimuths, flap angles) of the blades at every sub-step of the last revolution, for the harmonics
        self._history: list[tuple[np.ndarray, np.ndarray]] = []

    # ---- kinematics and loads at one instant --------------------------------------------------------------------
    def _frames(self, psi_b: np.ndarray, beta: np.ndarray):
        s = self.spec.rotation_sense
        c, sn = np.cos(psi_b), np.sin(psi_b)
        zero = np.zeros_like(c)
        e_r = np.stack([-c, s * sn, zero], axis=-1)
        e_psi = np.stack([sn, s * c, zero], axis=-1)
        e_z = np.array([0.0, 0.0, 1.0])
        cb, sb = np.cos(beta)[:, None], np.sin(beta)[:, None]
        b = cb * e_r - sb * e_z
        t = -sb * e_r - cb * e_z
        return e_r, e_psi, b, t

    def _evaluate(self, psi0, beta, beta_dot, omega, rho_air, v_air, rate_ops, controls, inflow):
        """β̈ per blade and the loads at this instant.  rate_ops = (Wᵀ, Aᵀ): ω × v = v Wᵀ and ω̇ × v + ω × (ω × v)
        = v Aᵀ for row vectors v (``_rate_operators``)."""
        sp = self.spec
        wt, at = rate_ops
        psi_b = psi0 + self._offsets
        e_r, e_psi, b, t = self._frames(psi_b, beta)
        e = sp.hinge_offset_m
        rho = self.rho_m[None, :, None]  # (1, E, 1)
        cb, sb = np.cos(beta), np.sin(beta)
        # points and their velocity relative to the hub axes (B, E, 3)
        x = e * e_r[:, None, :] + rho * b[:, None, :]
        bdot = omega * cb[:, None] * e_psi + beta_dot[:, None] * t  # ∂b/∂ψ Ω + ∂b/∂β β̇
        xdot = e * omega * e_psi[:, None, :] + rho * bdot[:, None, :]
        w = inflow(self.r_bar, psi_b)  # (B, E) induced velocity down the shaft [m/s]
        air = v_air - xdot - x @ wt  # the air relative to each point, less the induced velocity (below)
        air[..., 2] += w
        ut = -np.einsum("bek,bk->be", air, e_psi)
        up = -np.einsum("bek,bk->be", air, t)
        th0, th1c, th1s = controls
        theta = (th0 + sp.twist_rad * (self.r_bar[None, :] - sp.twist_zero_at)
                 + (th1c * np.cos(psi_b) + th1s * np.sin(psi_b))[:, None])  # fmt: skip
        phi = np.arctan2(up, ut)
        cl, cd = airfoil(theta - phi)
        q = 0.5 * rho_air * (ut * ut + up * up) * sp.chord_m * self.dr_m[None, :]
        cphi, sphi = np.cos(phi), np.sin(phi)
        fn = q * (cl * cphi - cd * sphi)  # along t (up) [N]
        fd = q * (cl * sphi + cd * cphi)  # against e_psi [N]
        # per blade: the air force and its first moment along the blade (f_air = fn t − fd e_ψ at every element)
        fn_sum, fd_sum = fn.sum(axis=1), fd.sum(axis=1)
        fn_mom, fd_mom = fn @ self.rho_m, fd @ self.rho_m  # ∫ ρ F dρ
        f_air = fn_sum[:, None] * t - fd_sum[:, None] * e_psi  # (B, 3)
        f_air_mom = fn_mom[:, None] * t - fd_mom[:, None] * e_psi
        # the flap equation (module docstring)
        w_x_epsi_t = np.einsum("bk,bk->b", e_psi @ wt, t)
        inertia = omega**2 * sb * cb + 2 * omega * cb * w_x_epsi_t + np.einsum("bk,bk->b", b @ at, t)
        offset = omega**2 * sb + 2 * omega * w_x_epsi_t + np.einsum("bk,bk->b", e_r @ at, t)
        beta_ddot = (fn_mom - sp.flap_spring_nm_rad * beta - e * sp.flap_mass_moment_kgm * offset
                     - sp.flap_inertia_kgm2 * inertia) / sp.flap_inertia_kgm2  # fmt: skip
        # the blade's ∫ a dm (its S_β part): ρ-weighted b̈ + 2ω×ḃ + ω̇×b + ω×(ω×b)
        bddot = (-omega**2 * cb[:, None] * e_r - 2 * omega * (beta_dot * sb)[:, None] * e_psi
                 - (beta_dot**2)[:, None] * b + beta_ddot[:, None] * t)  # fmt: skip
        acc = bddot + 2 * bdot @ wt + b @ at
        f_hinge = f_air - sp.flap_mass_moment_kgm * acc  # what each blade exerts on the hub (B, 3)
        m_hinge = _cross(b, f_air_mom)  # the air moment about the hinge, Σ ρ b × F (B, 3)
        e_f = _cross(b, t)  # the flap axis
        m_pass = m_hinge - np.einsum("bk,bk->b", m_hinge, e_f)[:, None] * e_f
        moment = np.sum(_cross(e * e_r, f_hinge) + m_pass, axis=0)
        # torque against the rotation: the rotor turns about −s e_z, so the drag moment along s e_z opposes it;
        # Σ x × F = e e_r × Σ F + b × Σ ρ F
        torque = float(np.sum(_cross(e * e_r, f_air)[:, 2] + m_hinge[:, 2]) * sp.rotation_sense)
        return beta_ddot, f_hinge.sum(axis=0), moment, torque, fn, psi_b

    @staticmethod
    def _rate_operators(rates, rates_dot) -> tuple[np.ndarray, np.ndarray]:
        """(Wᵀ, Aᵀ) with W = [ω]× and A = [ω̇]× + W²: ω × v = W v, ω̇ × v + ω × (ω × v) = A v."""

        def skew(w):
            return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])

        w = skew(rates)
        return w.T, (skew(rates_dot) + w @ w).T

    # ---- one frame --------------------------------------------------------------------------------------------------
    def step(self, dt: float, omega: float, rho_air: float, v_air_hub, rates_hub, rates_dot_hub, controls,
             inflow) -> HubLoads:  # fmt: skip
        """Advance the blades over dt [s] at rotor speed omega [rad/s] with the free stream v_air_hub (the air
        relative to the hub) [m/s], body rates and their derivative in hub axes [rad/s, rad/s²], controls
        (θ_0, θ_1c, θ_1s) [rad] and inflow(r_bar, psi) -> w [m/s] down the shaft.  Heun's method in sub-steps of
        at most ``substep_rad`` of azimuth; the loads are averaged over the sub-steps' two evaluations."""
        if not (math.isfinite(dt) and dt > 0 and math.isfinite(omega) and omega > 0 and rho_air > 0):
            raise ValueError(f"dt = {dt!r} s, omega = {omega!r} rad/s, rho = {rho_air!r} kg/m3 must be > 0")
        v = np.asarray(v_air_hub, dtype=float)
        w, wd = np.asarray(rates_hub, dtype=float), np.asarray(rates_dot_hub, dtype=float)
        n = max(1, math.ceil(omega * dt / self.substep_rad - 1e-9))
        h = dt / n
        force, moment, torque = np.zeros(3), np.zeros(3), 0.0
        fns, psis = [], []
        args = (omega, rho_air, v, self._rate_operators(w, wd), controls, inflow)
        for _ in range(n):
            a1, f1, m1, q1, fn1, p1 = self._evaluate(self.psi, self.beta, self.beta_dot, *args)
            beta_p = self.beta + h * self.beta_dot
            bdot_p = self.beta_dot + h * a1
            a2, f2, m2, q2, fn2, p2 = self._evaluate(self.psi + omega * h, beta_p, bdot_p, *args)
            self.beta = self.beta + 0.5 * h * (self.beta_dot + bdot_p)
            self.beta_dot = self.beta_dot + 0.5 * h * (a1 + a2)
            self.psi = (self.psi + omega * h) % (2.0 * math.pi)
            self._history.append((self.psi + self._offsets, self.beta.copy()))
            force += 0.5 * (f1 + f2) / n
            moment += 0.5 * (m1 + m2) / n
            torque += 0.5 * (q1 + q2) / n
            fns += [fn1, fn2]
            psis += [p1, p2]
        del self._history[: max(0, len(self._history) - math.ceil(2.0 * math.pi / (omega * h)))]
        if not (np.all(np.isfinite(self.beta)) and np.all(np.isfinite(force)) and np.all(np.isfinite(moment))):
            raise ValueError("the blade-element rotor produced non-finite flapping or loads")
        return HubLoads(force, moment, torque, float(-force[2]), np.array(fns), np.array(psis))

    def flapping_harmonics(self) -> tuple[float, float, float]:
        """(β_0, β_1c, β_1s) [rad]: the least-squares fit of β(ψ) ≈ β_0 + β_1c cos ψ + β_1s sin ψ to every blade at
        every sub-step of the last revolution (a periodic state: two blades alone cannot tell β_1c from β_1s)."""
        if not self._history:
            raise ValueError("no revolution stepped yet")
        psi = np.concatenate([p for p, _ in self._history])
        beta = np.concatenate([b for _, b in self._history])
        a = np.column_stack([np.ones_like(psi), np.cos(psi), np.sin(psi)])
        sol = np.linalg.lstsq(a, beta, rcond=None)[0]
        return float(sol[0]), float(sol[1]), float(sol[2])
