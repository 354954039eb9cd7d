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
    def _azimuths(self, psi0: float, step_rad: float, count: int, controls, inflow) -> list[tuple]:
        """What depends on the azimuth alone, at the azimuths psi0 + k step_rad, k < count (the evaluations of a
        frame all fall on them): cos ψ and sin ψ, e_r and e_ψ (B, 3), the pitch θ (B, E) and the inflow w (B, E)
        of every blade, with one inflow call for the frame."""
        sp = self.spec
        s = sp.rotation_sense
        psi = psi0 + step_rad * np.arange(count)[:, None] + self._offsets[None, :]  # (count, B)
        c, sn = np.cos(psi), np.sin(psi)
        zero = np.zeros_like(c)
        e_r = np.stack([-c, s * sn, zero], axis=-1)
        e_psi = np.stack([sn, s * c, zero], axis=-1)
        th0, th1c, th1s = controls
        theta = th0 + sp.twist_rad * (self.r_bar - sp.twist_zero_at) + (th1c * c + th1s * sn)[..., None]
        w = inflow(self.r_bar, psi.ravel()).reshape(count, sp.blades, -1)  # down the shaft [m/s]
        return [(psi[k], c[k], e_r[k], e_psi[k], theta[k], w[k]) for k in range(count)]

    def _evaluate(self, az, beta, beta_dot, omega, rho_air, v_air, rates, rates_dot, rate_ops):
        """β̈ per blade and the loads at one instant (az from ``_azimuths``).

        The products of the blade frame are worked out once (module docstring's vectors; s the rotation sense):
        e_r × e_ψ = −s e_z, e_z × e_ψ = s e_r, b × e_ψ = s t, e_r × t = −s cos β e_ψ, b × t = −s e_ψ (the flap
        axis), e_ψ × t = s b.  The vector form with every product formed is the test oracle
        (tests/rotor_be_reference.py)."""
        sp = self.spec
        s = sp.rotation_sense
        psi_b, c_psi, e_r, e_psi, theta, w_in = az
        wt, at = rate_ops
        e = sp.hinge_offset_m
        rho = self.rho_m  # (E,) from the hinge
        cb, sb = np.cos(beta), np.sin(beta)
        t = -sb[:, None] * e_r
        t[:, 2] -= cb
        b = cb[:, None] * e_r
        b[:, 2] -= sb
        w_t, w_b, w_e = t @ rates, b @ rates, e_psi @ rates  # ω·t, ω·b, ω·e_ψ (B,)
        # U_T = −(V − ẋ − ω×x)·e_ψ and U_P = −(V − ẋ − ω×x + w e_z)·t, with ẋ·e_ψ = eΩ + ρΩ cos β, ẋ·t = ρβ̇,
        # (ω×x)·e_ψ = e ω·(e_r×e_ψ) + ρ ω·(b×e_ψ) = −s e ω_z + s ρ ω·t, (ω×x)·t = −s e cos β ω·e_ψ − s ρ ω·e_ψ
        ut = (omega * (e + rho[None, :] * cb[:, None]) - (e_psi @ v_air)[:, None]
              + s * (-e * rates[2] + rho[None, :] * w_t[:, None]))  # fmt: skip
        up = (rho[None, :] * beta_dot[:, None] - (t @ v_air)[:, None] + cb[:, None] * w_in
              - s * w_e[:, None] * (e * cb[:, None] + rho[None, :]))  # fmt: skip
        phi = np.arctan2(up, ut)
        cl, cd = airfoil(theta - phi)
        q = (0.5 * rho_air * sp.chord_m) * (ut * ut + up * up) * self.dr_m
        cphi, sphi = np.cos(phi), np.sin(phi)
        fn = q * (cl * cphi - cd * sphi)  # along t (up) [N]
        fd = q * (cl * sphi + cd * cphi)  # against e_psi [N]
        fn_sum, fd_sum = fn.sum(axis=1), fd.sum(axis=1)
        fn_mom, fd_mom = fn @ rho, fd @ rho  # ∫ ρ F dρ
        # the flap equation (module docstring): (ω×e_ψ)·t = s ω·b, (ω̇×b)·t = −s ω̇·e_ψ, (ω×(ω×b))·t = (ω·b)(ω·t),
        # (ω̇×e_r)·t = −s cos β ω̇·e_ψ, (ω×(ω×e_r))·t = (ω·e_r)(ω·t) + |ω|² sin β
        wd_e = e_psi @ rates_dot
        inertia = omega**2 * sb * cb + 2 * omega * cb * s * w_b - s * wd_e + w_b * w_t
        offset = (omega**2 * sb + 2 * omega * s * w_b - s * cb * wd_e + (e_r @ rates) * w_t
                  + float(rates @ rates) * sb)  # fmt: skip
        beta_ddot = (fn_mom - sp.flap_spring_nm_rad * beta - e * sp.flap_mass_moment_kgm * offset
                     - sp.flap_inertia_kgm2 * inertia) / sp.flap_inertia_kgm2  # fmt: skip
        # the blade's ∫ a dm (its S_β part): b̈ + 2ω×ḃ + ω̇×b + ω×(ω×b), ḃ = Ω cos β e_ψ + β̇ t
        bdot = (omega * cb)[:, None] * e_psi + beta_dot[:, None] * t
        acc = (-omega**2 * cb[:, None] * e_r - (2 * omega * beta_dot * sb)[:, None] * e_psi
               - (beta_dot**2)[:, None] * b + beta_ddot[:, None] * t + 2 * bdot @ wt + b @ at)  # fmt: skip
        f_air = fn_sum[:, None] * t - fd_sum[:, None] * e_psi
        f_hinge = f_air - sp.flap_mass_moment_kgm * acc  # what each blade exerts on the hub (B, 3)
        # moment about the hub centre: e e_r × F_hinge (e_r has no z) plus the air moment about the hinge less its
        # flap component, b × ∫ρF = −s ∫ρF_n e_ψ − s ∫ρF_d t, of which −s ∫ρF_d t passes the hinge
        m_pass = (-s * fd_mom)[:, None] * t
        arm = e * e_r  # (B, 3), no z
        moment = (m_pass + np.column_stack([arm[:, 1] * f_hinge[:, 2], -arm[:, 0] * f_hinge[:, 2],
                                            arm[:, 0] * f_hinge[:, 1] - arm[:, 1] * f_hinge[:, 0]])).sum(axis=0)
        # the drag torque against the rotation: s [e e_r × F_air + b × ∫ρF]_z, with (b × ∫ρF)_z = s ∫ρF_d cos β
        torque = float(s * (arm[:, 0] * f_air[:, 1] - arm[:, 1] * f_air[:, 0] + s * fd_mom * cb).sum())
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
        az = self._azimuths(self.psi, omega * h, n + 1, controls, inflow)  # sub-step k runs from az[k] to az[k+1]
        args = (omega, rho_air, v, w, wd, self._rate_operators(w, wd))
        for k in range(n):
            a1, f1, m1, q1, fn1, p1 = self._evaluate(az[k], self.beta, self.beta_dot, *args)
            beta_p = self.beta + h * self.beta_dot
            bdot_p = self.beta_dot + h * a1
            a2, f2, m2, q2, fn2, p2 = self._evaluate(az[k + 1], beta_p, bdot_p, *args)
            self.beta = self.beta + 0.5 * h * (self.beta_dot + bdot_p)
            self.beta_dot = self.beta_dot + 0.5 * h * (a1 + a2)
            self._history.append((p2, self.beta.copy()))
            force += 0.5 * (f1 + f2) / n
            moment += 0.5 * (m1 + m2) / n
            torque += 0.5 * (q1 + q2) / n
            fns += [fn1, fn2]
            psis += [p1, p2]
        self.psi = (self.psi + omega * dt) % (2.0 * math.pi)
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
