"""The numpy oracle of the rotor FMU (``rotor-inflow fmu build --rotor``): the blades of inflow_core.rotor.blades and
the inflow of ``ReferenceFmu`` coupled in every internal step, as fmu/runtime/rotor.c couples rotor_blades.c and
model.c.  Tests require the FMU's outputs to equal these.

One internal step of h (a doStep of H takes N = ceil(H/h − 1e-9) equal steps of H/N, ``internal_steps``):

1. the inflow's states at the step's start, M_NH α turned from the wind frame to the rotor's own azimuth, hub-fixed
   (not mirrored: the blades' azimuth runs in the rotation direction for either sense), give the on-disk field at
   the element radii as harmonics, w(r_e, ψ) = ΩR Σ_m [A_m(r_e) cos mψ + B_m(r_e) sin mψ]
   (``rotor_tables.element_inflow_map``, the Nowak–He field on the disk from the states, not a grid interpolation);
2. the blades take their Heun sub-steps over h with that field at each element's own (r, ψ);
3. the loads of the step's evaluations (the trapezoid of each sub-step's two) are projected onto τ (docs/theory.md
   §2.3, ``rotor_tables.element_tau_rows``: the midpoint-span rule, whose spans are the elements' equal spans) in
   the rotor's own azimuth, hub-fixed — the frame of the inflow FMU's ``tau`` input, which it turns into the wind
   frame and mirrors for a clockwise rotor itself;
4. the inflow takes its internal step of h with that τ (its thrust and moment inputs zero).

The coupling is explicit and first order in h: the blades see the inflow of the step's start (held over the step:
on average h/2 old), the inflow sees the step's loads in the same step (no lag).  No averaging beyond the step.

Initialisation (``initialize``; rotor.c: rotor_initialize does the same): the blades at rest at the precone, ψ = 0;
the inflow at its steady state for no load (``ReferenceFmu.initialize``); then whole revolutions are marched with
the inputs held (the body frozen), each in ceil(T/h − 1e-9) equal internal steps (T = 2π/Ω, so every revolution
ends at the same azimuth), until the largest change over a revolution of the blade states (β, ζ [rad], β̇/Ω, ζ̇/Ω)
and of λ_0, λ_1c, λ_1s is at most ``TRIM_TOLERANCE``, or ``TRIM_REVOLUTIONS`` revolutions; that change is the
``trim_residual``.  The hub loads are then the means over the last revolution; the clamp counts start afresh.
"""

from __future__ import annotations

import math

import numpy as np

from inflow_core.errors import InflowConfigError
from inflow_core.rotor.blades import BladeInputs, InflowHarmonics, RotorBlades, TauRows

from .generate import FmuSpec
from .reference import ReferenceFmu, internal_steps, rotate_states
from .rotor_tables import element_inflow_map, element_tau_rows
from .variables import ROTOR_INPUTS, SPEED_OF_SOUND_ISA, STANDARD_GRAVITY

#: the march's end: the largest change over a revolution of the blade states [rad] and of the λ's [-]
TRIM_TOLERANCE = 1e-9
#: ... or this many revolutions
TRIM_REVOLUTIONS = 40

#: the rotor FMU's scalar outputs and the BladeLoads/means they come from
_MEANS = ("hub_force_x", "hub_force_y", "hub_force_z", "hub_moment_x", "hub_moment_y", "hub_moment_z", "shaft_torque",
          "thrust_coefficient")  # fmt: skip


class ReferenceRotorFmu:
    """The rotor FMU's oracle (module docstring): ``inputs`` by the FMU's variable names, ``initialize``,
    ``do_step(H)``, ``outputs()``."""

    def __init__(self, spec: FmuSpec) -> None:
        if spec.rotor is None:
            raise InflowConfigError("ReferenceRotorFmu needs an FmuSpec with a rotor")
        self.spec = spec
        self.rotor = spec.rotor
        self.inflow = ReferenceFmu(spec, rotation_sense=float(self.rotor.rotation_sense))
        model = self.inflow.model
        r_bar = self.rotor.element_radii()
        self.shape_cos, self.shape_sin = element_inflow_map(model, r_bar)
        self.m_cos = np.array([m for m, _ in model.cos.states], dtype=int)
        self.m_sin = np.array([m for m, _ in model.sin.states], dtype=int)
        self.m_max = int(max(self.m_cos.max(), self.m_sin.max() if self.m_sin.size else 0))
        odd_m = [m for s in model.sets for m, _ in s.states[: s.n_odd]]  # the tau input's order: cos, then sin
        tau = TauRows(element_tau_rows(model, self.rotor), np.array(odd_m, dtype=int), model.cos.n_odd)
        self.blades = RotorBlades(self.rotor, tau_rows=tau)
        self.inputs: dict[str, float] = dict.fromkeys(ROTOR_INPUTS, 0.0)
        self.inputs.update(rotor_speed=spec.default_rotor_speed, air_density=1.225, freestream_x=0.0,
                           freestream_y=0.0, freestream_z=0.0, speed_of_sound=SPEED_OF_SOUND_ISA,
                           hub_specific_force_z=-STANDARD_GRAVITY)  # fmt: skip
        if spec.ground:
            from .ground_tables import ground_shapes, odd_shape
            from .variables import GROUND_HEIGHT_START

            self.ground_slots = ground_shapes(model, r_bar, np.zeros_like(r_bar))[0]
            states = model.cos.states + model.sin.states
            self.ground_m = [states[s][0] for s in self.ground_slots]
            self.ground_elem = [odd_shape(*states[s], r_bar) for s in self.ground_slots]
            self.inputs.update(ground_height=GROUND_HEIGHT_START, ground_normal_x=0.0, ground_normal_y=0.0,
                               ground_normal_z=1.0)  # fmt: skip
        self.inputs["vrs_model"] = 0.0
        self.mach_clamps = 0
        self.trim_residual = 0.0
        self.trim_revolutions = 0
        self._means = dict.fromkeys(_MEANS, 0.0)
        self.last = None

    # ---- the parts of one internal step ----
    def blade_inputs(self) -> BladeInputs:
        i = self.inputs
        return BladeInputs(
            omega=i["rotor_speed"], rho=i["air_density"], sound_speed=i["speed_of_sound"],
            v_air=(i["freestream_x"], i["freestream_y"], i["freestream_z"]),
            rates=tuple(i[f"hub_rate_{a}"] for a in "xyz"),
            rates_dot=tuple(i[f"hub_angular_acceleration_{a}"] for a in "xyz"),
            specific_force=tuple(i[f"hub_specific_force_{a}"] for a in "xyz"),
            theta=(i["theta_0"], i["theta_1c"], i["theta_1s"]),
        )  # fmt: skip

    def element_inflow(self) -> InflowHarmonics:
        """The on-disk inflow at the elements from the inflow's current states (module docstring, step 1)."""
        fmu = self.inflow
        g_c, g_s = rotate_states(fmu.model, *fmu.core.state.nh_states(fmu.model), -fmu.beta)
        ne = self.rotor.elements
        a, b = np.zeros((self.m_max + 1, ne)), np.zeros((self.m_max + 1, ne))
        np.add.at(a, self.m_cos, self.shape_cos * g_c[:, None])
        np.add.at(b, self.m_sin, self.shape_sin * g_s[:, None])
        scale = self.inputs["rotor_speed"] * self.rotor.radius_m
        a, b = a * scale, b * scale
        st = fmu.core.state
        if st.ground_nh is not None:  # the ground's image at the elements as its odd shapes (ground_tables)
            d = np.concatenate(rotate_states(fmu.model, *st.ground_nh, -fmu.beta))
            n_c = fmu.model.cos.size
            for slot, m, shape in zip(self.ground_slots, self.ground_m, self.ground_elem, strict=True):
                (a if slot < n_c else b)[m] += (d[slot] * scale) * shape
        return InflowHarmonics(a, b)

    def internal_step(self, dt: float):
        """One coupled internal step of dt [s] (module docstring, steps 1–4); returns the blades' BladeLoads."""
        self._pass_inputs()
        loads = self.blades.step(dt, self.blade_inputs(), self.element_inflow())
        self.inflow.inputs["tau"] = loads.tau
        self.inflow.internal_step(dt)
        self.mach_clamps += loads.mach_clamps
        self.last = loads
        return loads

    def _pass_inputs(self) -> None:
        i, f = self.inputs, self.inflow.inputs
        for k in ("rotor_speed", "air_density", "freestream_x", "freestream_y", "freestream_z", "vrs_model"):
            f[k] = i[k]
        if self.spec.ground:
            for k in ("ground_height", "ground_normal_x", "ground_normal_y", "ground_normal_z"):
                f[k] = i[k]
        f["thrust"] = f["roll_moment"] = f["pitch_moment"] = 0.0

    def _march(self, steps: int, dt: float) -> None:
        """``steps`` internal steps of dt, the hub loads their means."""
        sums = dict.fromkeys(_MEANS, 0.0)
        for _ in range(steps):
            ld = self.internal_step(dt)
            for k, v in zip(_MEANS[:6], [*ld.force, *ld.moment], strict=True):
                sums[k] += v
            sums["shaft_torque"] += ld.torque
            sums["thrust_coefficient"] += ld.ct
        self._means = {k: v / steps for k, v in sums.items()}

    # ---- the FMU's calls ----
    def initialize(self) -> None:
        """The periodic steady state for the inputs as they are (module docstring)."""
        self.blades.reset()
        self._pass_inputs()
        self.inflow.inputs["tau"] = np.zeros(self.inflow.n_tau)
        self.inflow.initialize()
        omega = self.inputs["rotor_speed"]
        rev_s = 2.0 * math.pi / omega
        steps = max(1, math.ceil(rev_s / self.spec.step_s - 1e-9))
        change = math.inf
        for rev in range(TRIM_REVOLUTIONS):
            start = self.blades.state()
            lam = self._lambdas()
            self._march(steps, rev_s / steps)
            change = max(self.blades.change(start, omega), *np.abs(self._lambdas() - lam))
            self.trim_revolutions = rev + 1
            if change <= TRIM_TOLERANCE:
                break
        self.inflow._update_wake()
        self.trim_residual = float(change)
        self.mach_clamps = 0
        self.inflow.core.state.clamp_count = 0
        self.inflow.wake_clamps = 0

    def _lambdas(self) -> np.ndarray:
        o = self.inflow.outputs()
        return np.array([o["lambda_0"], o["lambda_1c"], o["lambda_1s"]])

    def do_step(self, comm_step: float) -> None:
        steps, dt = internal_steps(comm_step, self.spec.step_s)
        self._march(steps, dt)
        self.inflow._update_wake()
        self.trim_residual = 0.0

    def outputs(self) -> dict[str, np.ndarray | float]:
        out = self.inflow.outputs()
        out["clamp_count"] += self.mach_clamps
        out.update(self._means)
        out["shaft_power"] = self._means["shaft_torque"] * self.inputs["rotor_speed"]
        flap, lag, mbc = self.blades.state_outputs(self.inputs["rotor_speed"])
        out.update(flap_angle=flap, lag_angle=lag, beta_0=mbc[0], beta_1c=mbc[1], beta_1s=mbc[2],
                   blade1_azimuth=self.blades.psi, trim_residual=self.trim_residual)  # fmt: skip
        return out
