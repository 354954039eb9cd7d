"""The rotor FMU as the AH-1S's main rotor (``rotor-inflow sim --rotor fmu``): its blades and the finite-state inflow
in one compiled step (docs/rotor_fmu.md), its hub loads into the aircraft each frame.

Per frame, before ``fdm.run()`` over [t, t + dt] (:meth:`RotorFmuCoupling.frame`): JSBSim's state at t → the FMU's
inputs in SI, hub axes (``units.py``) → one ``doStep(t, dt)`` → the hub loads of the step (their means over it) into
``bridge/rotor-*``, applied at the hub by ``<external_reactions>`` → the wake probes' induced velocity into the
downwash channels of the tail, wing and fin (``coupling.Coupling._write``).  FGRotor's main rotor is shrunk out of
the way (``aircraft.FGROTOR_SHRINK``) and turns the tail rotor only; the shaft power drives the bridge's rotor-speed
model.  The aircraft's state reaches the FMU held over the frame (zero-order hold), the loads reach the aircraft in
the same frame.

The inputs (``units.py`` for the frames):

* **Controls**: FGRotor's own, ``propulsion/engine/{collective,lateral,longitudinal}-ctrl-rad``, which the ah1s FCS
  writes (:meth:`RotorFmuCoupling.blade_pitch`).
* **Hub motion**: the air at the hub, the body rates and angular accelerations turned into hub axes, and the hub's
  specific force A = a_hub − g (JSBSim's non-gravitational force over the mass at the CG, plus ω̇ × r + ω × (ω × r)
  to the hub).
* **The blades' mass.**  The FMU's loads include the blades' weight and inertia as rigid parts of the hub: −N_b m A
  in the force (docs/rotor_physics.md §3) and −J ω̇_z about the shaft, J the blades' moment of inertia about it.
  JSBSim's mass and inertia (8500 lb, I_zz 12 330 slug ft²) already hold the blades as parts of the airframe, so
  the loads applied are F_hub + N_b m A and M_hub + J ω̇_z e_z: the air loads and the blades' motion relative to
  the hub.  J is measured on the FMU at the trim point (:func:`trim_derivatives`: 2760 slug ft² for the AH-1S,
  N_b I_β cos² β_0), and the other rigid terms are none: the coned blades' centre of mass lies on the teeter axis
  (the undersling's definition, ah1s.toml), so −N_b m A has no moment about the hub centre, and a teetering rotor
  passes no rigid moment of its blades' inertia in pitch or roll (measured: 9 N·m per rad/s² of roll acceleration
  against I_β = 1874 kg m²).
* **The ground** (an FMU built with ``FmuSpec.ground``, the bridge's default): the hub's height above the terrain and
  the level ground's normal in hub axes (``ground.GroundFeed``: JSBSim's ``position/h-agl-ft`` at the CG plus the
  hub's offset turned into the local frame), in the trim too.

In the trim (:meth:`RotorFmuCoupling.trim_frame`) the FMU stays in initialisation mode, and each evaluation's loads
are its periodic steady state (``RotorFmu.preview``) of the trim point: the FCS's settled controls, the body frozen
with no rates or angular accelerations and A = −g (steady flight).  These inputs are constant through an
evaluation, so its rotor is marched once.  The flight then starts from the periodic state of the trimmed aircraft.
"""

from __future__ import annotations

import math

from .aircraft import ROTOR_FORCE_PROPERTIES, ROTOR_MOMENT_PROPERTIES, RotorGeometry
from .coupling import BridgeError, Coupling
from .ground import GroundFeed
from .rotor_fmu import FMU_INPUTS, GROUND_INPUTS, RotorFmu
from .units import FT_M, LBF_N, LBFFT_NM, RPM_RAD_S, SLUG_FT3_KG_M3, body_to_hub_vector, freestream_hub, hub_to_body

#: FCS outputs (the lags' outputs, flown) and the lags' inputs (their settled values, trimmed): rotor_control.xml
CONTROLS = ("propulsion/engine/collective-ctrl-rad", "propulsion/engine/lateral-ctrl-rad",
            "propulsion/engine/longitudinal-ctrl-rad")  # fmt: skip
SETTLED_CONTROLS = ("fcs/collective-ctrl-rad", "fcs/lateral-ctrl-rad", "fcs/longitudinal-ctrl-rad")
#: the collective lag's output clip [rad] (rotor_control.xml, fcs/collective-ctrl-rad-lag): the settled value is
#: the clipped input
COLLECTIVE_CLIP_RAD = (0.0, 0.7)


def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class RotorFmuCoupling(Coupling):
    """``Coupling`` with the main rotor's loads from the rotor FMU (module docstring)."""

    def __init__(self, fdm, fmu: RotorFmu, geom: RotorGeometry, rotor, trim_tolerance: float | None = None,
                 ground: bool = True) -> None:  # fmt: skip
        super().__init__(fdm, fmu, geom, mode="fmu")
        self.rotor = rotor
        self.sense = float(rotor.rotation_sense)
        #: N_b m [kg]: the blades' mass, whose rigid part of the hub force JSBSim's mass already holds
        self.blade_mass_kg = rotor.blades * rotor.mass.mass_kg
        self.trim_tolerance = trim_tolerance
        pm = fdm.get_property_manager()

        def node(name: str):
            n = pm.get_node(name, False)
            if n is None:
                raise BridgeError(f"JSBSim has no property {name!r}")
            return n

        self.ctrl = [node(p) for p in CONTROLS]
        self.ctrl_settled = [node(p) for p in SETTLED_CONTROLS]
        self.rates = [node(f"velocities/{c}-rad_sec") for c in "pqr"]
        self.rates_dot = [node(f"accelerations/{c}dot-rad_sec2") for c in "pqr"]
        self.body_force = [node(f"forces/fb{c}-total-lbs") for c in "xyz"]
        self.mass = node("inertia/mass-slugs")
        self.gravity = node("accelerations/gravity-ft_sec2")
        self.attitude = (node("attitude/theta-rad"), node("attitude/phi-rad"))
        self.sound = node("atmosphere/a-fps")
        self.force_nodes = [node(p) for p in ROTOR_FORCE_PROPERTIES]
        self.moment_nodes = [node(p) for p in ROTOR_MOMENT_PROPERTIES]
        self._a_hub = (0.0, 0.0, 0.0)  # the specific force of the last inputs [m/s², hub axes]
        self._wdot_hub = (0.0, 0.0, 0.0)  # the angular acceleration of the last inputs [rad/s², hub axes]
        #: J [kg m²]: the blades' moment of inertia about the shaft, whose rigid reaction −J ω̇_z JSBSim's inertia
        #: already holds (module docstring); measured at the trim point (trim_derivatives)
        self.shaft_inertia_kgm2 = 0.0
        self.inputs: list[float] = []  # the last inputs, in the FMU's input_names order
        #: the ground plane's inputs (None: the FMU has none; ``ground`` False: fed no ground, GroundFeed.present)
        self.ground = GroundFeed(fdm, self.frame_hub, present=ground) if getattr(fmu, "ground", False) else None
        #: the inputs' names in the order fmu_inputs gives them (RotorFmu.input_names)
        self.input_names = (*FMU_INPUTS, *GROUND_INPUTS) if self.ground is not None else FMU_INPUTS

    # ---- the inputs ----
    def blade_pitch(self, settled: bool = False) -> tuple[float, float, float]:
        """(θ_0, θ_1c, θ_1s) [rad] from FGRotor's control inputs (``settled``: the FCS lags' inputs, clipped as
        their outputs are).

        FGRotor's cyclic tilts its control axes, lateral to the right and longitudinal forward, and its flapping is
        taken relative to them (FGRotor::calc_flapping_angles, [SH79] eqs. 30–32): the no-feathering plane.  For
        a blade flapping at ν = 1 (the teetering hub), cyclic pitch is exactly a tilt of that plane (Gessow's
        equivalence of the no-feathering plane and the shaft), with β_1s = θ_1c and β_1c = −θ_1s: so the same tilts
        are θ_1c = −s · lateral, θ_1s = −longitudinal (θ = θ_0 + twist + θ_1c cos ψ + θ_1s sin ψ, ψ from the tail
        in the rotation direction, s the rotation sense; docs/rotor_physics.md §1).  No mixing: the flapping's
        phase behind the cyclic is the rotor's own (:func:`cyclic_response`).  θ_0 is FGRotor's collective, the
        pitch at the root, where the rotor file's twist is zero (twist from JSBSim, docs/rotor.md §2.3)."""
        if settled:
            col, lat, lon = (n.get_double_value() for n in self.ctrl_settled)
            col = min(max(col, COLLECTIVE_CLIP_RAD[0]), COLLECTIVE_CLIP_RAD[1])
        else:
            col, lat, lon = (n.get_double_value() for n in self.ctrl)
        return col, -self.sense * lat, -lon

    def fmu_inputs(self, trimming: bool = False) -> list[float]:
        """The FMU's inputs (``RotorFmu.input_names`` order: :data:`rotor_fmu.FMU_INPUTS`, then the ground's) from
        the aircraft's state now; ``trimming``: at the trim point (settled controls, no angular acceleration,
        A = −g)."""
        n = self.nodes
        uvw = [x.get_double_value() for x in n.uvw]
        pqr_aero = [x.get_double_value() for x in n.pqr]
        frame = self.frame_hub
        v = freestream_hub(frame, uvw, pqr_aero)
        pqr = [x.get_double_value() for x in self.rates]
        if trimming:
            g = self.gravity.get_double_value() * FT_M
            theta, phi = (x.get_double_value() for x in self.attitude)
            # steady flight: a_hub = 0, so A = −g, gravity (−sin θ, cos θ sin φ, cos θ cos φ) g in body axes
            a_body = (g * math.sin(theta), -g * math.cos(theta) * math.sin(phi), -g * math.cos(theta) * math.cos(phi))
            pqr_dot = (0.0, 0.0, 0.0)
        else:
            m = self.mass.get_double_value()
            pqr_dot = [x.get_double_value() for x in self.rates_dot]
            r = frame.hub_from_cg_body_m
            f = [x.get_double_value() * FT_M / m for x in self.body_force]  # JSBSim's specific force at the CG
            wr = _cross(pqr, r)
            rot = _cross(pqr_dot, r)
            cen = _cross(pqr, wr)
            a_body = (f[0] + rot[0] + cen[0], f[1] + rot[1] + cen[1], f[2] + rot[2] + cen[2])
        self._a_hub = body_to_hub_vector(frame, a_body)
        rates = body_to_hub_vector(frame, pqr)
        rates_dot = self._wdot_hub = body_to_hub_vector(frame, pqr_dot)
        th0, th1c, th1s = self.blade_pitch(settled=trimming)
        values = [n.rpm.get_double_value() * RPM_RAD_S, n.rho.get_double_value() * SLUG_FT3_KG_M3, v[0], v[1], v[2],
                  th0, th1c, th1s, self.sound.get_double_value() * FT_M, rates[0], rates[1], rates[2],
                  rates_dot[0], rates_dot[1], rates_dot[2], *self._a_hub]  # fmt: skip
        if self.ground is not None:
            values.extend(self.ground.inputs())
        self.inputs = values
        return values

    def input_dict(self) -> dict[str, float]:
        """The last inputs by name (for reports and tests)."""
        return dict(zip(self.input_names, self.inputs, strict=True))

    # ---- the loads ----
    def _write_loads(self) -> None:
        """The hub loads of the last outputs into ``bridge/rotor-*`` (body axes, lbf and lbf·ft) with the blades'
        rigid inertia taken out of the force (module docstring)."""
        o, a, mb = self.last, self._a_hub, self.blade_mass_kg
        force = hub_to_body(self.frame_hub, (o["hub_force_x"] + mb * a[0], o["hub_force_y"] + mb * a[1],
                                             o["hub_force_z"] + mb * a[2]))  # fmt: skip
        moment = hub_to_body(self.frame_hub, (o["hub_moment_x"], o["hub_moment_y"],
                                              o["hub_moment_z"] + self.shaft_inertia_kgm2 * self._wdot_hub[2]))
        for node, v in zip(self.force_nodes, force, strict=True):
            if not math.isfinite(v):
                raise BridgeError("the rotor FMU's hub force is not finite")
            node.set_double_value(v / LBF_N)
        for node, v in zip(self.moment_nodes, moment, strict=True):
            if not math.isfinite(v):
                raise BridgeError("the rotor FMU's hub moment is not finite")
            node.set_double_value(v / LBFFT_NM)

    def main_rotor_power_ftlbf_s(self) -> float:
        """The FMU's shaft power [ft·lbf/s] (0 before its first output)."""
        return self.last["shaft_power"] / LBFFT_NM if self.last else 0.0

    # ---- trim, start, flight ----
    def begin_trim(self, rotation_sense: float = 1.0) -> None:
        """The FMU in initialisation mode: each trim evaluation reads its periodic steady state."""
        self.fmu.enter_initialization(tolerance=self.trim_tolerance)

    def trim_frame(self) -> None:
        """A settling frame of the trim: the periodic steady state of the trim point's inputs (module docstring)."""
        self.last = self.fmu.preview(self.fmu_inputs(trimming=True))
        self._write_loads()
        self._write()

    def start(self) -> None:
        """After the trim: the FMU starts at the periodic steady state of the trimmed aircraft."""
        self.last = self.fmu.exit_initialization(self.fmu_inputs(trimming=True))
        self._write_loads()
        self._write()

    def frame(self, t: float, dt: float) -> dict:
        """One doStep over [t, t + dt] with the state at t; its loads and downwash into the aircraft."""
        self.last = self.fmu.step(t, dt, self.fmu_inputs())
        self._write_loads()
        self._write()
        return self.last


def _derivative(coupling, name: str, outputs: tuple[str, ...], delta: float) -> list[float]:
    """Central differences of the FMU's periodic steady states at the last inputs: d(outputs)/d(input ``name``)."""
    base = list(coupling.inputs)
    i = coupling.input_names.index(name)
    ys = []
    for sign in (1.0, -1.0):
        x = list(base)
        x[i] += sign * delta
        o = coupling.fmu.preview(x)
        ys.append([o[k] for k in outputs])
    return [(a - b) / (2.0 * delta) for a, b in zip(*ys, strict=True)]


def trim_derivatives(coupling, cyclic_rad: float = 0.005, yaw_acceleration: float = 0.1) -> dict:
    """At the trim point, from the FMU's periodic steady states (initialisation mode, the trim's last inputs):

    * the flapping's response to cyclic pitch, G = ∂(β_1c, β_1s)/∂(θ_1c, θ_1s), and each input's phase lag: how far
      in azimuth the flapping's peak lies behind the pitch's peak (θ_1c peaks at ψ = 0, θ_1s at 90°; the flap at
      atan2(β_1s, β_1c)): 90° with gain 1 for a blade flapping at ν = 1 in hover (docs/rotor_physics.md §8);
    * J = −∂M_z/∂ω̇_z [kg m²], the blades' moment of inertia about the shaft (module docstring).

    Sets ``coupling.shaft_inertia_kgm2`` and leaves the FMU at the trim point's steady state."""
    base = list(coupling.inputs)
    g = [_derivative(coupling, k, ("beta_1c", "beta_1s"), cyclic_rad) for k in ("theta_1c", "theta_1s")]
    j = -_derivative(coupling, "hub_angular_acceleration_z", ("hub_moment_z",), yaw_acceleration)[0]
    coupling.fmu.preview(base)
    coupling.shaft_inertia_kgm2 = j
    lag_c = math.degrees(math.atan2(g[0][1], g[0][0]))
    lag_s = math.degrees(math.atan2(g[1][1], g[1][0])) - 90.0
    return {"G": [[g[0][0], g[1][0]], [g[0][1], g[1][1]]],
            "lag_1c_deg": (lag_c + 180.0) % 360.0 - 180.0, "lag_1s_deg": (lag_s + 180.0) % 360.0 - 180.0,
            "gain_1c": math.hypot(*g[0]), "gain_1s": math.hypot(*g[1]), "shaft_inertia_kgm2": j}  # fmt: skip


#: the AFCS's gains with this rotor, relative to the ah1s's (tuned on FGRotor)
AFCS_GAIN_SCALES: dict[str, float] = {}

#: the rotor FMU's internal step [s] (a 120 Hz frame: 9 steps of 0.93 ms).  Its coupling of blades and inflow is
#: first order in the step (docs/rotor_fmu.md), with a large constant for the two-bladed rotor's blade-passage
#: harmonics: the hover trim's collective and power move by 1.6 % of travel and 6 % between 2.08 and 1.04 ms, and at
#: one step per frame (8.3 ms) the (12, 8) aircraft does not trim (docs/bridge.md, the rotor FMU's step)
ROTOR_STEP_S = 1.0e-3

