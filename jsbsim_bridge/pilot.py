"""The closed-loop pilot of a scenario's ``[pilot]`` table: holds flown as a pilot flies them.

* **Speed → pitch attitude** (outer loop): too slow, nose down.  θ_cmd = θ(0) − (k_p e_V + k_i ∫e_V),
  e_V = V_target − CAS [kt] (``signed``: the CAS's forward part CAS u/V_t, for a deceleration to a hover),
  bounded to [pitch_min_deg, pitch_max_deg] and moving at most pitch_rate_limit_deg_s.
  The integral makes the loop follow a ramp of the target without a standing error (the attitude the
  acceleration needs and the drag's trim change are both its output).
* **Pitch attitude → longitudinal cyclic** (inner loop, with pitch-rate damping): forward stick is nose down, so
  the stick is −(k_p e_θ + k_d (θ̇_target − q) + k_i ∫e_θ), e_θ = θ_cmd − θ [deg], q in deg/s.
* **Roll attitude → lateral cyclic** (wings level: the target defaults to the trimmed φ): right stick rolls right.
  With ``[pilot.lateral_speed]`` its target is that outer loop's: the sideways velocity through the roll attitude,
  drifting right, roll left (:class:`LateralSpeedLoop`).
* **Heading → pedal**: a positive pedal offset yaws the nose left (more tail-rotor thrust against the main rotor's
  torque; measured, ``pilot_design``); the heading error wrapped to ±180°, the yaw rate r as its rate.
* **Height → collective**: collective up climbs; ḣ as the rate.

Each stick hold's command is an offset from trim in normalised units of the control the rotor sees, |·| ≤ its
``limit`` (``controls.ControlInputs`` turns it into the stick through the FCS's centre-sensitivity map).  The
integrators have anti-windup by conditional integration: while the command is held at a limit, the error that
would drive it further is not integrated (and ``ki ∫e`` alone never exceeds the limit).  Each clamp is counted
(``report()``: frames at a limit per hold, and frames the attitude command was rate-limited).

The gains and limits come from the scenario file; how the shipped ones were derived: docs/scenarios.md (the pilot).
"""

from __future__ import annotations

import math

from inflow_core.errors import InflowRuntimeError

from .scenario import PilotConfig, PilotHold, SpeedHold

#: each control's FCS sum of the shaped stick and its trim input, clipped to [−1, 1] (rotor_control.xml)
TRIM_SUMS = {"longitudinal": "fcs/longitudinal-cmd-trim-sum", "lateral": "fcs/lateral-cmd-trim-sum",
             "pedal": "fcs/pedal-cmd-trim-sum", "collective": "fcs/collective-cmd-trim-sum"}  # fmt: skip
DEG = 180.0 / math.pi
FPS_KT = 0.3048 * 3600.0 / 1852.0  # [kt per ft/s] exact


def wrap_deg(angle_deg: float) -> float:
    """An angle in [−180°, 180°)."""
    return (angle_deg + 180.0) % 360.0 - 180.0


class Loop:
    """A PID loop with bounds and anti-windup by conditional integration: u = k_p e + k_d ė + k_i I, clamped to
    [lo, hi]; I integrates e only while the clamp does not hold u against the direction e pushes."""

    def __init__(self, kp: float, kd: float, ki: float) -> None:
        self.kp, self.kd, self.ki = kp, kd, ki
        self.integral = 0.0
        self.saturated_frames = 0

    def command(self, error: float, rate_error: float, dt: float, lo: float, hi: float) -> float:
        u = self.kp * error + self.kd * rate_error + self.ki * self.integral
        pushing = False
        if u > hi or u < lo:
            self.saturated_frames += 1
            u, pushing = (hi, error > 0.0) if u > hi else (lo, error < 0.0)
        if not pushing and self.ki > 0.0:
            # the integral term alone within the bounds: a long saturation leaves no stored command behind
            self.integral = min(max(self.integral + error * dt, lo / self.ki), hi / self.ki)
        return u


class StickHold:
    """One stick hold (a ``PilotHold``): the command [control offset] from the error to its target, within
    ±limit and within the control's travel from trim ``travel = (lo, hi)`` (the FCS clips beyond it)."""

    def __init__(self, hold: PilotHold, sign: float, initial: float,
                 travel: tuple[float, float] = (-math.inf, math.inf)) -> None:  # fmt: skip
        self.hold, self.sign, self.initial = hold, sign, initial
        self.loop = Loop(hold.kp, hold.kd, hold.ki)
        lo, hi = max(-hold.limit, travel[0]), min(hold.limit, travel[1])
        if not lo < 0.0 < hi:
            raise InflowRuntimeError(f"the control's travel from trim {travel} leaves the pilot no room")
        self.lo, self.hi = (lo, hi) if sign > 0 else (-hi, -lo)  # the bounds of the law's u = sign · command

    def target(self, t: float) -> tuple[float, float]:
        """(target, its rate) at t; the value at t = 0 held without a target track."""
        return self.hold.target.at(t) if self.hold.target is not None else (self.initial, 0.0)

    def command(self, error: float, rate_error: float, dt: float) -> float:
        return self.sign * self.loop.command(error, rate_error, dt, self.lo, self.hi)


class SpeedLoop:
    """The speed hold (a ``SpeedHold``): the pitch-attitude command [deg] from the CAS error, moving at most
    ``pitch_rate_limit_deg_s`` (a pilot eases the attitude in)."""

    def __init__(self, hold: SpeedHold, speed0_kt: float, theta0_deg: float) -> None:
        self.hold, self.speed0_kt, self.theta0_deg = hold, speed0_kt, theta0_deg
        self.loop = Loop(hold.kp, 0.0, hold.ki)
        self.theta_cmd_deg = theta0_deg
        self.rate_limited_frames = 0

    def pitch_command_deg(self, t: float, cas_kt: float, dt: float) -> float:
        h = self.hold
        target = h.target.at(t)[0] if h.target is not None else self.speed0_kt
        base = self.theta0_deg
        # nose-down demand v = θ(0) − θ_cmd, bounded so that θ_cmd stays in [pitch_min, pitch_max]
        v = self.loop.command(target - cas_kt, 0.0, dt, base - h.pitch_max_deg, base - h.pitch_min_deg)
        step, max_step = base - v - self.theta_cmd_deg, h.pitch_rate_limit_deg_s * dt
        if abs(step) > max_step:
            step = math.copysign(max_step, step)
            self.rate_limited_frames += 1
        self.theta_cmd_deg += step
        return self.theta_cmd_deg


class LateralSpeedLoop:
    """The lateral speed hold (a ``LateralSpeedHold``): the roll-attitude command [deg] from the error of the air's
    sideways velocity [kt]: drifting right of the target, roll left.  φ_cmd = φ(0) + k_p e + k_i ∫e within
    ±roll_limit_deg of φ(0), moving at most roll_rate_limit_deg_s.  A bank Δφ tilts the thrust (≈ the weight), so
    v̇ = g Δφ: the speed loop's plant, whose gains it takes."""

    def __init__(self, hold, v0_kt: float, phi0_deg: float) -> None:
        self.hold, self.v0_kt, self.phi0_deg = hold, v0_kt, phi0_deg
        self.loop = Loop(hold.kp, 0.0, hold.ki)
        self.phi_cmd_deg = phi0_deg
        self.rate_limited_frames = 0

    def roll_command_deg(self, t: float, v_kt: float, dt: float) -> float:
        h = self.hold
        target = h.target.at(t)[0] if h.target is not None else self.v0_kt
        u = self.loop.command(target - v_kt, 0.0, dt, -h.roll_limit_deg, h.roll_limit_deg)
        step, max_step = self.phi0_deg + u - self.phi_cmd_deg, h.roll_rate_limit_deg_s * dt
        if abs(step) > max_step:
            step = math.copysign(max_step, step)
            self.rate_limited_frames += 1
        self.phi_cmd_deg += step
        return self.phi_cmd_deg


class Pilot:
    """The ``[pilot]`` holds flown on the aircraft's state (:class:`Sensors`); :meth:`commands` gives, per frame,
    each driven control's offset from trim (the control the rotor sees, normalised).  ``travel``: control → the
    (lo, hi) offsets its travel allows (none: unbounded but for the holds' limits)."""

    def __init__(self, config: PilotConfig, sensors, theta0_deg: float, phi0_deg: float, psi0_deg: float,
                 h0_ft: float, speed0_kt: float, travel: dict | None = None) -> None:  # fmt: skip
        self.config, self.sensors = config, sensors
        travel = travel or {}
        free = (-math.inf, math.inf)

        def hold(h, sign, initial, control):
            return StickHold(h, sign, initial, travel.get(control, free)) if h is not None else None

        # signs from the controls' conventions (scenario.py): longitudinal forward is nose down, lateral right
        # rolls right, a positive pedal yaws left, collective up climbs
        self.pitch = hold(config.pitch, -1.0, theta0_deg, "longitudinal")
        self.roll = hold(config.roll, 1.0, phi0_deg, "lateral")
        self.heading = hold(config.heading, -1.0, psi0_deg, "pedal")
        self.height = hold(config.height, 1.0, h0_ft, "collective")
        self.speed = SpeedLoop(config.speed, speed0_kt, theta0_deg) if config.speed else None
        self.lateral_speed = (LateralSpeedLoop(config.lateral_speed, sensors.lateral_kt(), phi0_deg)
                              if config.lateral_speed else None)  # fmt: skip
        self._out = dict.fromkeys(config.controls(), 0.0)

    @classmethod
    def on_aircraft(cls, config: PilotConfig, fdm, trim_result) -> Pilot:
        """The pilot on JSBSim's aircraft, at the trimmed state (the holds' values at t = 0), each control's travel
        the room its FCS sum of stick and trim, clipped to [−1, 1], leaves (rotor_control.xml)."""
        s = Sensors(fdm)
        travel = {}
        for control, prop in TRIM_SUMS.items():
            s0 = fdm[prop]
            travel[control] = (-1.0 - s0, 1.0 - s0)
        return cls(config, s, math.degrees(trim_result.theta_rad), math.degrees(trim_result.phi_rad),
                   s.psi_deg(), s.h_ft(), s.cas_kt(), travel)  # fmt: skip

    def commands(self, t: float, dt: float) -> dict[str, float]:
        """The offsets of the driven controls for the frame [t, t + dt], from the state at t."""
        s, out = self.sensors, self._out
        if self.pitch is not None:
            if self.speed is not None:
                speed = s.forward_cas_kt() if self.speed.hold.signed else s.cas_kt()
                target, rate = self.speed.pitch_command_deg(t, speed, dt), 0.0
            else:
                target, rate = self.pitch.target(t)
            out["longitudinal"] = self.pitch.command(target - s.theta_deg(), rate - s.q_deg_s(), dt)
        if self.roll is not None:
            if self.lateral_speed is not None:
                target, rate = self.lateral_speed.roll_command_deg(t, s.lateral_kt(), dt), 0.0
            else:
                target, rate = self.roll.target(t)
            out["lateral"] = self.roll.command(target - s.phi_deg(), rate - s.p_deg_s(), dt)
        if self.heading is not None:
            target, rate = self.heading.target(t)
            out["pedal"] = self.heading.command(wrap_deg(target - s.psi_deg()), rate - s.r_deg_s(), dt)
        if self.height is not None:
            target, rate = self.height.target(t)
            out["collective"] = self.height.command(target - s.h_ft(), rate - s.hdot_fps(), dt)
        return out

    def report(self) -> dict:
        """Frames each hold spent at a limit (its command, or the speed hold's attitude command, clamped)."""
        holds = {"speed": self.speed, "pitch": self.pitch, "roll": self.roll, "heading": self.heading,
                 "height": self.height, "lateral_speed": self.lateral_speed}  # fmt: skip
        report = {"saturated_frames": {k: h.loop.saturated_frames for k, h in holds.items() if h is not None}}
        if self.speed is not None:
            report["pitch_rate_limited_frames"] = self.speed.rate_limited_frames
        if self.lateral_speed is not None:
            report["roll_rate_limited_frames"] = self.lateral_speed.rate_limited_frames
        return report


class Sensors:
    """The aircraft's state the pilot flies on, from cached JSBSim property nodes (deg, deg/s, ft, ft/s, kt)."""

    def __init__(self, fdm) -> None:
        pm = fdm.get_property_manager()

        def node(name: str):
            n = pm.get_node(name, False)
            if n is None:
                raise InflowRuntimeError(f"JSBSim has no property {name!r} (the pilot's sensors)")
            return n.get_double_value

        self.theta_deg, self.phi_deg, self.psi_deg = (node(f"attitude/{a}-deg") for a in ("theta", "phi", "psi"))
        self._p, self._q, self._r = (node(f"velocities/{c}-rad_sec") for c in "pqr")
        self.cas_kt = node("velocities/vc-kts")
        self._u, self._vt = node("velocities/u-aero-fps"), node("velocities/vt-fps")
        self._v = node("velocities/v-aero-fps")
        self.h_ft = node("position/h-sl-ft")
        self.hdot_fps = node("velocities/h-dot-fps")

    def forward_cas_kt(self) -> float:
        """The CAS's forward part, CAS u/V_t [kt] (u, V_t of the air relative to the aircraft): signed, negative
        flying backwards, continuous through the hover (0 at V_t = 0)."""
        vt = self._vt()
        return self.cas_kt() * self._u() / vt if vt > 0.0 else 0.0

    def lateral_kt(self) -> float:
        """The aircraft's sideways velocity through the air at the CG (body y, right positive) [kt]."""
        return self._v() * FPS_KT

    def p_deg_s(self) -> float:
        return self._p() * DEG

    def q_deg_s(self) -> float:
        return self._q() * DEG

    def r_deg_s(self) -> float:
        return self._r() * DEG
