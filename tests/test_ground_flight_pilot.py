"""The pilot's holds for a hover near the ground (jsbsim_bridge.pilot, scenario.py): the speed hold's signed speed
(the CAS's forward part) and the lateral speed hold (the sideways velocity through the roll attitude), their signs,
bounds and schema."""

import math

import pytest

from jsbsim_bridge.pilot import LateralSpeedLoop, Pilot, Sensors
from jsbsim_bridge.scenario import LateralSpeedHold, PilotConfig, PilotHold, ScenarioError, SpeedHold, load_scenario


class FakeSensors:
    """The aircraft's state as the pilot reads it (pilot.Sensors' interface), set by the test."""

    def __init__(self, **state):
        self.state = {"theta_deg": 0.0, "phi_deg": 0.0, "psi_deg": 0.0, "p_deg_s": 0.0, "q_deg_s": 0.0,
                      "r_deg_s": 0.0, "cas_kt": 0.0, "forward_cas_kt": 0.0, "lateral_kt": 0.0, "h_ft": 500.0,
                      "hdot_fps": 0.0} | state  # fmt: skip

    def __getattr__(self, name):
        return lambda: self.state[name]


def _pilot(config, sensors):
    return Pilot(config, sensors, theta0_deg=2.0, phi0_deg=-3.0, psi0_deg=0.0, h0_ft=500.0, speed0_kt=0.0)


def _speed(signed: bool) -> SpeedHold:
    return SpeedHold(None, kp=1.0, ki=0.0, pitch_min_deg=-15.0, pitch_max_deg=15.0, pitch_rate_limit_deg_s=60.0,
                     signed=signed)  # fmt: skip


def test_a_signed_speed_hold_reads_a_backward_drift_as_too_slow():
    """Hovering (target 0) and drifting backwards at 5 kt: the CAS (a magnitude) reads 5 kt too fast and pitches up,
    which drives the drift on; the signed hold reads −5 kt, too slow, and pitches down."""
    sensors = FakeSensors(theta_deg=2.0, cas_kt=5.0, forward_cas_kt=-5.0)
    unsigned = _pilot(PilotConfig(speed=_speed(False), pitch=PilotHold(None, 0.1, 0.0, 0.0, 1.0)), sensors)
    unsigned.commands(0.0, 1.0)
    assert unsigned.speed.theta_cmd_deg == pytest.approx(2.0 + 5.0)  # nose up: the runaway
    signed = _pilot(PilotConfig(speed=_speed(True), pitch=PilotHold(None, 0.1, 0.0, 0.0, 1.0)), sensors)
    signed.commands(0.0, 1.0)
    assert signed.speed.theta_cmd_deg == pytest.approx(2.0 - 5.0)  # nose down: forward, toward the hover


class _Node:
    def __init__(self, v):
        self.v = v

    def get_double_value(self):
        return self.v


class _Fdm:
    def __init__(self, props):
        self.props = props

    def get_property_manager(self):
        return self

    def get_node(self, name, create):
        return _Node(self.props.get(name, 0.0))


@pytest.mark.parametrize(("u", "v", "cas", "forward"), [(-8.0, 6.0, 6.0, -4.8), (10.0, 0.0, 6.0, 6.0),
                                                         (0.0, 0.0, 0.0, 0.0)])  # fmt: skip
def test_the_signed_speed_is_the_cas_s_forward_part(u, v, cas, forward):
    """CAS u/V_t, u and V_t of the air relative to the aircraft [ft/s] (V_t = 10 ft/s here; 0 in a still hover)."""
    vt = math.hypot(u, v)
    s = Sensors(_Fdm({"velocities/u-aero-fps": u, "velocities/v-aero-fps": v, "velocities/vt-fps": vt,
                      "velocities/vc-kts": cas}))  # fmt: skip
    assert s.forward_cas_kt() == pytest.approx(forward, abs=1e-12)
    assert s.lateral_kt() == pytest.approx(v * 0.3048 * 3600.0 / 1852.0, rel=1e-15)


def test_drifting_right_rolls_left_within_the_limit_and_the_rate():
    """v = +5 kt (right), target 0: φ_cmd = φ(0) + k_p e = −3° − 5° in one 1 s step at 60 °/s; at 10 °/s it
    moves 1° a 0.1 s frame and stops at φ(0) − roll_limit_deg; the roll hold then gives left (negative) stick."""
    fast = LateralSpeedLoop(LateralSpeedHold(None, 1.0, 0.0, 10.0, 60.0), v0_kt=0.0, phi0_deg=-3.0)
    assert fast.roll_command_deg(0.0, 5.0, 1.0) == pytest.approx(-8.0)  # 60 °/s over 1 s: no rate limit
    slow = LateralSpeedLoop(LateralSpeedHold(None, 4.0, 0.0, 10.0, 10.0), v0_kt=0.0, phi0_deg=-3.0)
    cmds = [slow.roll_command_deg(0.1 * k, 5.0, 0.1) for k in range(20)]
    assert cmds[0] == pytest.approx(-4.0) and min(cmds) == pytest.approx(-13.0)
    assert slow.rate_limited_frames == 9 and slow.loop.saturated_frames == 20
    config = PilotConfig(roll=PilotHold(None, 0.1, 0.0, 0.0, 1.0), lateral_speed=LateralSpeedHold(None, 1.0, 0.0,
                                                                                                   10.0, 60.0))
    pilot = _pilot(config, FakeSensors(phi_deg=-3.0, lateral_kt=0.0))
    pilot.sensors.state["lateral_kt"] = 5.0
    out = pilot.commands(0.0, 1.0)
    assert set(out) == {"lateral"} and out["lateral"] == pytest.approx(0.1 * (-8.0 + 3.0))
    assert pilot.report()["saturated_frames"]["lateral_speed"] == 0 and "roll_rate_limited_frames" in pilot.report()


BASE = """\
name = "probe"
duration_s = 10.0
[initial]
wheel_height_ft = 5.0
speed_kt = 0.0
[pilot.roll]
kp = 0.1
kd = 0.0
ki = 0.0
limit = 1.0
"""
LATERAL = """
[pilot.lateral_speed]
kp = 1.7
ki = 0.48
roll_limit_deg = 10.0
roll_rate_limit_deg_s = 10.0
"""


def test_the_lateral_speed_hold_loads_and_takes_a_rotor_s_gains(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(BASE + LATERAL + "[pilot.gains.fmu.lateral_speed]\nkp = 1.5\nki = 0.4\n")
    s = load_scenario(p)
    assert s.pilot.lateral_speed == LateralSpeedHold(None, 1.7, 0.48, 10.0, 10.0)
    assert s.pilot.controls() == {"lateral": "roll"}  # an outer loop drives no control of its own
    assert s.pilot.for_rotor("fmu").lateral_speed == LateralSpeedHold(None, 1.5, 0.4, 10.0, 10.0)


@pytest.mark.parametrize(("text", "match"), [
    (BASE.split("[pilot.roll]")[0] + "[pilot.height]\nkp = 0.0\nkd = 0.0\nki = 0.0\nlimit = 1.0\n" + LATERAL,
     "pilot.lateral_speed.*without a roll hold"),
    (BASE + "t_s = [0.0]\ntarget_deg = [1.0]\n" + LATERAL, "pilot.roll.t_s.*a roll target with"),
    (BASE + LATERAL.replace("roll_limit_deg = 10.0", "roll_limit_deg = 50.0"), r"roll_limit_deg = 50.0.*\(0, 45\]"),
    (BASE + LATERAL.replace("kp = 1.7", "kp = 1.7\npitch_min_deg = 1.0"), "pilot.lateral_speed.pitch_min_deg.*unknown"),
    (BASE + LATERAL + "t_s = [0.0]\ntarget_kt = [70.0]\n", r"target_kt\[0\] = 70.0.*\[-60, 60\]"),
])  # fmt: skip
def test_bad_lateral_speed_tables_are_refused(tmp_path, text, match):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_scenario(p)
