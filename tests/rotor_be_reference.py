"""The blade-element rotor's first, vector-form evaluation (every cross product formed), kept as the test oracle of
``jsbsim_bridge.rotor_be``, whose production form has the products of the blade frame worked out by hand."""

from __future__ import annotations

import numpy as np

from jsbsim_bridge.blade_element import airfoil
from jsbsim_bridge.rotor_be import BladeRotor


def _cross(a, b) -> np.ndarray:
    """a × b over the last axis (broadcast): numpy's cross costs ~40 µs a call in its axis handling, this ~4 µs."""
    a, b = np.asarray(a), np.asarray(b)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)  # fmt: skip


class ReferenceBladeRotor(BladeRotor):
    """``BladeRotor`` with the vector-form evaluation; the frame loop (``step``) is the production one, which hands
    each evaluation what ``_azimuths`` returned for its azimuth."""

    def _azimuths(self, psi0, step_rad, count, controls, inflow):
        return [(psi0 + k * step_rad, controls, inflow) for k in range(count)]

    def _evaluate(self, az, beta, beta_dot, omega, rho_air, v_air, rates, rates_dot, rate_ops):
        psi0, controls, inflow = az
        return self._evaluate_vector(psi0, beta, beta_dot, omega, rho_air, v_air, rate_ops, controls, inflow)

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

    def _evaluate_vector(self, psi0, beta, beta_dot, omega, rho_air, v_air, rate_ops, controls, inflow):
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
