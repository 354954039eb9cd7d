"""The numpy oracle of the FMU: the same inputs, frames and fixed step as the C runtime, computed with
inflow_core.  Tests require the FMU's outputs to equal these.

Frames (hub: x to the nose, y right, z down the shaft).  A clockwise rotor (rotation_sense = −1) is handled by
mirroring y: the model works in the rotor's own orientation (ψ in the rotation direction).  The wind frame
(docs/conventions.md) has x upstream: its azimuth origin is turned by β = atan2(−f_y, −f_x) from the hub's (ψ_w = ψ_h +
β), so the states are rotated harmonic by harmonic when the wind turns, and back to the hub for the outputs.  Hub
moments are turned into the wind axes the same way.
"""

from __future__ import annotations

import math

import numpy as np

from inflow_core.ground import ground_geometry, normal_hub_to_rotor
from inflow_core.model import FiniteStateModel
from inflow_core.outputs import FieldMap
from inflow_core.stepper import FixedStepCore
from inflow_core.vrs import VRS_MODELS

from .generate import FmuSpec, Probe, output_points, probe_slots, tables
from .variables import INPUTS, default_blade_radii, station_widths
from .wake_tables import (
    WAKE_AZIMUTHS,
    WAKE_DTAN,
    WAKE_GROUPS,
    WAKE_ROWS,
    WAKE_SKEW_DEG,
    WAKE_SKEW_MAX_DEG,
    pchip_stencil,
    wake_levels,
)

#: a wake sample within this of an internal step's end is taken at the end (model.c: SAMPLE_SNAP)
SAMPLE_SNAP = 1e-9


def internal_steps(comm_step: float, step_s: float) -> tuple[int, float]:
    """The FMU's rule for a communication step H (cosim.c): N = ceil(H / h_max − 1e-9) equal steps of H / N."""
    n = max(int(math.ceil(comm_step / step_s - 1e-9)), 1)
    return n, comm_step / n


#: the probes the FMU is checked with over the manoeuvre: two above the disk and a wake probe below it, aft (the
#: horizontal tail's place), which the wake reaches in the manoeuvre's forward flight
MANOEUVRE_PROBES = (Probe("wing", 1.0, 2.0, -0.5), Probe("tail", -7.0, 0.3, 1.0), Probe("fwd", 5.0, 0.0, -1.0))


def manoeuvre(t: float) -> dict[str, float]:
    """The FMU's inputs at time t [s] of the scripted 20 s manoeuvre the FMU is checked against this oracle on:
    hover, acceleration to μ = 0.3 with a sideslip oscillation, a thrust step, a descent; rpm ±2 %."""
    speed = min(max(t - 4.0, 0.0) / 6.0, 1.0) * 0.3 * 33.93 * 6.7056
    beta = math.radians(10 * math.sin(0.5 * t))
    return dict(rotor_speed=33.93 * (1 + 0.02 * math.sin(0.3 * t)), air_density=1.2,
                freestream_x=-speed * math.cos(beta), freestream_y=-speed * math.sin(beta),
                freestream_z=-6.0 if t > 12 else 0.0, thrust=40000 + (5000 if 10 < t < 12 else 0),
                roll_moment=2000 * math.sin(t), pitch_moment=-3000 + 1000 * math.cos(0.7 * t))  # fmt: skip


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
        self.core = FixedStepCore(self.model, 1.0, stage_max_change=spec.stage_max_change,  # h is given per step: Ω dt
                                  stage_refresh=spec.refresh_steps, consistency_refresh=spec.refresh_steps)  # fmt: skip
        self.points = output_points(spec)
        self.fmap = FieldMap(self.model, self.points, downstream=False)
        self.map_nh = self.fmap._stacked @ self.model.alpha_from_nh()  # the field from M_NH α (generate.tables)
        self.sense = rotation_sense
        self.inputs = dict.fromkeys(INPUTS, 0.0)
        self.inputs.update(rotor_speed=spec.default_rotor_speed, air_density=1.225, vrs_model=0.0)
        if spec.ground:  # the FMU's ground maps in place of GroundInterference's (ground_tables, fmu/runtime/ground.c)
            from .generate import grid_azimuths, grid_radii
            from .ground_tables import TabulatedGround, ground_shapes
            from .variables import GROUND_HEIGHT_START

            self.model._ground = TabulatedGround(self.model)
            self.inputs.update(ground_height=GROUND_HEIGHT_START, ground_normal_x=0.0, ground_normal_y=0.0,
                               ground_normal_z=1.0)  # fmt: skip
            r = np.repeat(grid_radii(spec.grid_radii), spec.grid_azimuths)
            psi = np.tile(grid_azimuths(spec.grid_azimuths), spec.grid_radii)
            self.ground_slots, self.ground_grid = ground_shapes(self.model, r, psi)
        self.n_tau = self.model.cos.n_odd + self.model.sin.n_odd
        self.inputs["tau"] = np.zeros(self.n_tau)  # the optional τ input (rotor azimuth, hub-fixed)
        if spec.blades:  # the optional blade loads [N/m], blade major, and blade 1's azimuth
            self.inputs["blade_normal_force"] = np.zeros((spec.blades, spec.blade_stations))
            self.inputs["blade_azimuth"] = 0.0
            self.blade_radii = default_blade_radii(spec.blade_stations)
        self.beta = 0.0
        self.n_grid = spec.grid_radii * spec.grid_azimuths
        self.field_slots, self.wake_slots = probe_slots(spec)
        if self.wake_slots:
            t = tables(spec)
            self.n_all = self.model.cos.size + self.model.sin.size
            n_w = len(self.wake_slots)
            self.t_rows = t["T_WAKE_ROWS"].reshape(n_w, WAKE_SKEW_DEG.size, WAKE_AZIMUTHS, WAKE_ROWS, self.n_all)
            self.t_r = t["T_WAKE_R"].reshape(n_w, WAKE_SKEW_DEG.size, WAKE_AZIMUTHS, 2)
            self.t_ds = t["T_WAKE_DS"].reshape(n_w, WAKE_SKEW_DEG.size, WAKE_AZIMUTHS)
            self.t_d = t["T_WAKE_D"].reshape(4, n_w, self.n_all)
            self.t_wd = (t["T_WD_X"], t["T_WD_Y"], t["T_WD_ETA"], t["T_WAKE_Z"])
            d_points = np.column_stack(self.t_wd[:2] + (-self.t_wd[3],))  # d = −a
            self.dmap = FieldMap(self.model, d_points, downstream=False)
            self.levels = wake_levels(spec)
        self.steps = 0
        self.wake_clamps = 0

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
        tau_c, tau_s = self.model.tau_from_rotor_coefficients(ct, c_roll, c_pitch)
        given = np.array(i["tau"], dtype=float)
        if self.spec.blades and np.any(i["blade_normal_force"]):
            given += self.blade_tau()
        k = self.model.cos.n_odd
        g_c, g_s = np.zeros(self.model.cos.size), np.zeros(self.model.sin.size)
        g_c[:k], g_s[: self.n_tau - k] = given[:k], given[k:]
        w_c, w_s = rotate_states(self.model, g_c, g_s, beta)  # the rotor's own azimuth into the wind frame
        return q / omega_r, i["freestream_z"] / omega_r, beta, (tau_c + w_c, tau_s + w_s)

    def blade_tau(self) -> np.ndarray:
        """The blade loads' τ (the tau input's elements and frame): element forces = running load × R dr̄."""
        i, r, nb = self.inputs, self.spec.radius_m, self.spec.blades
        forces = np.asarray(i["blade_normal_force"], dtype=float) * r * station_widths(self.blade_radii)
        psi = i["blade_azimuth"] + 2 * math.pi * np.arange(nb) / nb
        scale = i["air_density"] * i["rotor_speed"] ** 2 * r**4
        tc, ts = self.model.tau_from_blade_forces(forces, self.blade_radii, psi, scale)
        return np.concatenate([tc[: self.model.cos.n_odd], ts[: self.model.sin.n_odd]])

    def ground(self, beta: float) -> dict:
        """The core's ground arguments for the wind azimuth β: the hub-axes normal in the wind frame
        (normal_hub_to_rotor), none where the image has faded out (ground.c: ground_geometry; checked either way)."""
        if not self.spec.ground:
            return {}
        i = self.inputs
        h = i["ground_height"] / self.spec.radius_m
        n = normal_hub_to_rotor([i["ground_normal_x"], i["ground_normal_y"], i["ground_normal_z"]], beta,
                                int(self.sense))  # fmt: skip
        n = tuple(float(v) for v in n)
        if not ground_geometry(h, n).active:
            return {}
        return {"ground_height": h, "ground_normal": n}

    def initialize(self) -> None:
        law = int(self.inputs["vrs_model"])
        self.core.vrs = None if law == 0 else VRS_MODELS[law - 1]
        mu, lf, beta, tau = self._nondim(0.0)
        self.core.initialize_steady(*tau, mu, lf, **self.ground(beta))
        self.beta = beta
        self.steps, self.wake_clamps = 0, 0
        self.tau_hub = np.concatenate(rotate_states(self.model, *tau, -beta))
        if self.wake_slots:  # a trimmed start: held for all past time
            self.hist_x = np.tile(self._hub_states(*self.core.state.nh_states(self.model)), (self.levels, 1))
            self.hist_tau = np.tile(self.tau_hub, (self.levels, 1))
            self.hist_count = self.levels
        self.since_sample = 0.0
        self._update_wake()

    def _update_wake(self) -> None:
        """The wake probes at the communication point (the C runtime evaluates them once per doStep, where its
        clamps are counted)."""
        if not self.wake_slots:
            return
        st = self.core.state
        self.wake_uvw = self._wake(self._hub_states(*st.nh_states(self.model)), st.flow)

    def _hub_states(self, a_c, a_s) -> np.ndarray:
        c, s = rotate_states(self.model, a_c, a_s, -self.beta)
        return np.concatenate([c, -s if self.sense < 0 else s])

    def do_step(self, comm_step: float) -> None:
        steps, dt = internal_steps(comm_step, self.spec.step_s)
        for _ in range(steps):
            self.internal_step(dt)
        self._update_wake()

    def internal_step(self, dt: float) -> None:
        """One internal step of dt [s] with the inputs as they are (model.c: model_step); the wake probes' outputs
        are not updated (``do_step`` does that once, at the communication point)."""
        sample_s = self.spec.wake_sample_s
        inside = self.wake_slots and self.since_sample + dt - sample_s > SAMPLE_SNAP * sample_s
        if inside:  # the next sample falls inside this step: keep its start (model.c: model_step)
            before_x = self._hub_states(*self.core.state.nh_states(self.model))
            before_tau = self.tau_hub.copy()
        mu, lf, beta, tau = self._nondim(self.beta)
        if beta != self.beta:
            st = self.core.state
            # M_NH α is what the step advances: it is rotated (M_NH is block diagonal per harmonic m, so it
            # commutes with the rotation), and α follows from it
            g_c, g_s = rotate_states(self.model, *st.nh_states(self.model), beta - self.beta)
            st.alpha_c, st.alpha_s = self.model.cos.M_NH_inv @ g_c, self.model.sin.M_NH_inv @ g_s
            st.nh = (st.alpha_c, st.alpha_s, g_c, g_s)
            self.beta = beta
        self.core.step(*tau, mu, lf, h=self.inputs["rotor_speed"] * dt, **self.ground(self.beta))
        self.steps += 1
        self.tau_hub = np.concatenate(rotate_states(self.model, *tau, -self.beta))
        if not self.wake_slots:
            return
        self.since_sample += dt
        excess = self.since_sample - sample_s
        if excess >= -SAMPLE_SNAP * sample_s:
            x, t = self._hub_states(*self.core.state.nh_states(self.model)), self.tau_hub
            if inside:  # linear in time within the step: the sample is `excess` before its end
                f = excess / dt
                x, t = (1.0 - f) * x + f * before_x, (1.0 - f) * t + f * before_tau
                self.since_sample = excess
            else:
                self.since_sample = 0.0
            slot = self.hist_count % self.levels
            self.hist_x[slot], self.hist_tau[slot] = x, t
            self.hist_count += 1

    def outputs(self) -> dict[str, np.ndarray | float]:
        st = self.core.state
        g_c, g_s = rotate_states(self.model, *st.nh_states(self.model), -self.beta)  # M_NH α, hub frame
        l0, l1c, l1s = self.model.pitt_peters_from_nh(g_c, g_s)
        dg = None
        if st.ground_nh is not None:  # plus the image's Galerkin coefficients (docs/theory.md §7.5)
            d_c, d_s = rotate_states(self.model, *st.ground_nh, -self.beta)
            l0, l1c, l1s = self.model.pitt_peters_from_nh(g_c + d_c, g_s + d_s)
            dg = np.concatenate([d_c, -d_s if self.sense < 0 else d_s])
        if self.sense < 0:
            g_s = -g_s  # mirror y back to the hub
        x, y = self.points[:, 0], self.sense * self.points[:, 1]
        cb, sb = math.cos(self.beta), math.sin(self.beta)
        skew = st.flow.skew_rad
        wmd = self.fmap.md_weight_at(x * cb + y * sb, -x * sb + y * cb, skew)
        n = self.points.shape[0]
        yv = self.map_nh @ np.concatenate([g_c, g_s])
        lam = yv[:n] + wmd * (yv[n : 2 * n] - yv[:n])
        if dg is not None:  # the image on the disk grid as its tabulated odd shapes (ground_tables.ground_shapes)
            for slot, shape in zip(self.ground_slots, self.ground_grid, strict=True):
                lam[: self.n_grid] += dg[slot] * shape
        scale = self.inputs["rotor_speed"] * self.spec.radius_m
        probes = np.zeros((len(self.spec.probes), 3))
        probes[self.field_slots] = np.column_stack([yv[2 * n : 3 * n], yv[3 * n :], lam])[self.n_grid :] * scale
        if self.wake_slots:
            probes[self.wake_slots] = self.wake_uvw * scale
        return {
            "lambda_0": l0, "lambda_1c": l1c, "lambda_1s": l1s, "mean_inflow": st.lambda_m, "wake_skew": skew,
            "mass_flow": st.flow.V_m, "disk_inflow": lam[: self.n_grid] * scale, "probes": probes,
            "clamp_count": st.clamp_count + self.wake_clamps,
        }  # fmt: skip

    # ---- wake probes (wake_tables; the C runtime's wake_outputs) ----
    def _adjoint_hub(self, tau_hm: np.ndarray, flow) -> np.ndarray:
        """M_NH Λ = L(X) V⁻¹ S τ per set in the wind frame (Λ the adjoint states, docs/theory.md §5.2), returned in the
        hub frame: the wake tables act on M_NH-products (wake_tables)."""
        m, nc = self.model, self.model.cos.size
        wc, ws = rotate_states(m, tau_hm[:nc], tau_hm[nc:], self.beta)
        lam = [s_.influence(flow.X) @ (s_.S * w / s_.v_vector(flow)) if s_.size else w
               for s_, w in ((m.cos, wc), (m.sin, ws))]  # fmt: skip
        return self._hub_states(*lam)

    def _delayed(self, now: np.ndarray, hist: np.ndarray, back: float) -> np.ndarray:
        age0 = self.since_sample
        if back <= age0:
            f = back / age0 if age0 > 0 else 0.0
            a, b = now, hist[(self.hist_count - 1) % self.levels]
        else:
            k = (back - age0) / self.spec.wake_sample_s
            lo = min(math.floor(k), self.levels - 2)
            f = min(k - lo, 1.0)
            a, b = hist[(self.hist_count - 1 - lo) % self.levels], hist[(self.hist_count - 2 - lo) % self.levels]
        return (1.0 - f) * a + f * b

    def _wake(self, hub: np.ndarray, flow) -> np.ndarray:
        lam_now = self._adjoint_hub(self.tau_hub, flow)
        chi = flow.skew_rad
        chi_max = math.radians(WAKE_SKEW_MAX_DEG)
        if chi > chi_max:
            chi = chi_max
            self.wake_clamps += 1
        u = math.tan(chi) / WAKE_DTAN
        n_chi = WAKE_SKEW_DEG.size
        i = min(math.floor(u), n_chi - 2)
        fc = u - i
        bh = math.atan2(self.sense * math.sin(self.beta), math.cos(self.beta)) % (2 * math.pi)
        u = bh / (2 * math.pi / WAKE_AZIMUTHS)
        j = math.floor(u)
        fb = u - j
        j = j % WAKE_AZIMUTHS
        has0, has3 = i > 0, i + 2 < n_chi
        rows_a = [a for a in range(4) if (a > 0 or has0) and (a < 3 or has3)]  # the stencil's skew rows in the table
        ia = np.clip(np.arange(i - 1, i + 3), 0, n_chi - 1)
        jb = np.arange(j - 1, j + 3) % WAKE_AZIMUTHS
        x_d, y_d, eta_d, z = self.t_wd
        cb, sb = math.cos(self.beta), math.sin(self.beta)
        ym = self.sense * y_d
        w_d = self.dmap.md_weight_at(x_d * cb + ym * sb, -x_d * sb + ym * cb, flow.skew_rad)
        out = np.zeros((len(self.wake_slots), 3))
        to_s = 1.0 / (flow.V_T * self.inputs["rotor_speed"])  # path [R] → delay [s]
        for p in range(len(self.wake_slots)):
            rows = self.t_rows[p][np.ix_(ia, jb)]  # (4, 4, WAKE_ROWS, n_states): the stencil's nodes
            ds = self.t_ds[p][np.ix_(ia, jb)][rows_a]
            reach = [pchip_stencil(self.t_r[p][np.ix_(ia, jb)][..., k].tolist(), has0, has3, fc, fb) for k in (0, 1)]
            r_b, r_c = reach
            s_path = z[p] / math.cos(chi)
            vn = np.zeros((3, 4, 4))
            held = False
            paths = {"s": s_path, "s+r_b": s_path + r_b, "s-r_c": max(s_path - r_c, 0.0), "0": 0.0}
            groups = WAKE_GROUPS if np.any(ds) else WAKE_GROUPS[:2]  # wake.c: the downstream groups where present
            for lo, hi, source, label in groups:
                back = paths[label] * to_s
                if back > self.spec.wake_history_s:
                    back, held = self.spec.wake_history_s, True
                if source == "D":
                    vec = self._delayed(hub, self.hist_x, back)
                else:
                    vec = self._adjoint_hub(self._delayed(self.tau_hub, self.hist_tau, back), flow)
                acc = rows[:, :, lo:hi] @ vec  # (4, 4, hi − lo)
                for r in range(lo, hi):
                    vn[r % 3 if r < 6 else 2] += acc[:, :, r - lo]
            self.wake_clamps += held  # a delay held at the history: once per probe and step
            v = np.array([pchip_stencil(vn[k].tolist(), has0, has3, fc, fb) for k in range(3)])
            yd = self.t_d[:, p] @ lam_now
            out[p] = v - np.array([yd[2], yd[3], yd[0] + w_d[p] * (yd[1] - yd[0])])
        return out
