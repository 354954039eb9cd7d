"""The closed-loop pilot: its ``[pilot]`` table refused when bad (naming key and value), its control law's signs,
limits and anti-windup, the gain design's closed forms, and the acceleration to 100 kt flown with FGRotor."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from jsbsim_bridge.controls import StickShaping
from jsbsim_bridge.pilot import Loop, Pilot, SpeedLoop, wrap_deg
from jsbsim_bridge.pilot_design import AxisModel, design, design_speed, fit_axis, lagged, simulate
from jsbsim_bridge.scenario import PilotConfig, PilotHold, ScenarioError, SpeedHold, TargetTrack, load_scenario

BASE = """\
name = "probe"
duration_s = 10.0
[initial]
altitude_ft = 500.0
speed_kt = 0.0
"""

PILOT = """
[pilot.speed]
t_s = [0.0, 5.0]
target_kt = [0.0, 50.0]
kp = 1.7
ki = 0.5
pitch_min_deg = -15.0
pitch_max_deg = 10.0
pitch_rate_limit_deg_s = 10.0

[pilot.pitch]
kp = 0.17
kd = 0.0
ki = 0.27
limit = 1.0

[pilot.heading]
t_s = [0.0, 5.0]
target_deg = [0.0, 20.0]
kp = 0.02
kd = 0.03
ki = 0.02
limit = 0.5

[pilot.height]
kp = 0.01
kd = 0.01
ki = 0.001
limit = 0.3
"""


def _load(tmp_path: Path, text: str):
    path = tmp_path / "p.toml"
    path.write_text(text)
    return load_scenario(path), path


def test_a_pilot_table_loads_every_field(tmp_path):
    s, _ = _load(tmp_path, BASE + PILOT)
    p = s.pilot
    assert p.speed == SpeedHold(TargetTrack((0.0, 5.0), (0.0, 50.0)), 1.7, 0.5, -15.0, 10.0, 10.0)
    assert p.pitch == PilotHold(None, 0.17, 0.0, 0.27, 1.0)
    assert p.heading == PilotHold(TargetTrack((0.0, 5.0), (0.0, 20.0)), 0.02, 0.03, 0.02, 0.5)
    assert p.height == PilotHold(None, 0.01, 0.01, 0.001, 0.3)
    assert p.roll is None
    assert p.controls() == {"longitudinal": "pitch", "pedal": "heading", "collective": "height"}
    assert p.heading.target.at(2.5) == (10.0, 4.0)  # (target, its rate per second)
    assert p.heading.target.at(9.0) == (20.0, 0.0)  # held after its last point


def test_a_scenario_without_pilot_has_none(tmp_path):
    assert _load(tmp_path, BASE)[0].pilot is None


@pytest.mark.parametrize(("old", "new", "key", "value", "allowed"), [
    ("[pilot.height]", "[pilot.yaw]", "pilot.yaw", "", "keys speed, pitch, roll, heading, height"),
    ("limit = 0.3", "limit = 0.3\ngain = 1.0", "pilot.height.gain", "1.0", "keys t_s, target_ft, kp"),
    ("kp = 0.01", "kp = -0.01", "pilot.height.kp", "-0.01", "[0, 1]"),
    ("kp = 0.01", "kp = 1.5", "pilot.height.kp", "1.5", "[0, 1]"),
    ("kp = 0.01", 'kp = "0.01"', "pilot.height.kp", "'0.01'", "[0, 1]"),
    ("ki = 0.001", "ki = nan", "pilot.height.ki", "nan", "[0, 1]"),
    ("limit = 0.3", "limit = 0.0", "pilot.height.limit", "0.0", "(0, 1]"),
    ("limit = 0.3", "limit = 1.2", "pilot.height.limit", "1.2", "(0, 1]"),
    ("kd = 0.01\nki = 0.001", "ki = 0.001", "pilot.height.kd", None, "[0, 1]"),
    ("kp = 1.7", "kp = 11.0", "pilot.speed.kp", "11.0", "[0, 10]"),
    ("pitch_max_deg = 10.0", "pitch_max_deg = -20.0", "pilot.speed.pitch_max_deg", "-20.0",
     "pitch_min_deg < pitch_max_deg"),
    ("pitch_min_deg = -15.0", "pitch_min_deg = -50.0", "pilot.speed.pitch_min_deg", "-50.0", "[-45, 45]"),
    ("pitch_rate_limit_deg_s = 10.0", "pitch_rate_limit_deg_s = 0.0", "pilot.speed.pitch_rate_limit_deg_s", "0.0",
     "(0, 60]"),
    ("target_kt = [0.0, 50.0]", "target_kt = [0.0, 250.0]", "pilot.speed.target_kt[1]", "250.0", "[0, 200]"),
    ("target_kt = [0.0, 50.0]", "target_kt = [0.0]", "pilot.speed.target_kt", "[0.0]",
     "same length as pilot.speed.t_s (2)"),
    ("target_kt = [0.0, 50.0]\n", "", "pilot.speed.target_kt", None, "[0, 200]"),
    ("target_deg = [0.0, 20.0]", "target_deg = [0.0, 360.0]", "pilot.heading.target_deg[1]", "360.0", "[0, 360)"),
    ("t_s = [0.0, 5.0]\ntarget_deg", "t_s = [5.0, 5.0]\ntarget_deg", "pilot.heading.t_s[1]", "5.0",
     "strictly increasing"),
])  # fmt: skip
def test_bad_pilot_tables_name_the_key_the_value_and_the_allowed(tmp_path, old, new, key, value, allowed):
    text = BASE + PILOT
    assert text.count(old) == 1, old
    with pytest.raises(ScenarioError) as info:
        _load(tmp_path, text.replace(old, new))
    message = str(info.value)
    assert str(tmp_path / "p.toml") in message
    assert re.search(rf"(?<![\w.\[]){re.escape(key)}(?![\w\[])", message), message
    if value is not None:
        assert f"= {value}" in message, message
    else:
        assert "missing required key" in message, message
    assert allowed in message, message


GAINS = """
[pilot.gains.fmu.height]
kp = 0.025
[pilot.gains.fmu.speed]
ki = 0.3
"""


def test_a_rotor_s_gains_replace_the_holds_own_for_that_rotor_only(tmp_path):
    """[pilot.gains.<rotor>.<hold>]: the named gains in place of the hold's with that main rotor, the rest (targets,
    limits, the other holds and rotors) as the file's [pilot] tables."""
    base = _load(tmp_path, BASE + PILOT)[0].pilot
    p = _load(tmp_path, BASE + PILOT + GAINS)[0].pilot
    assert p.gains == {"fmu": {"height": {"kp": 0.025}, "speed": {"ki": 0.3}}}
    assert p.for_rotor("fgrotor") == p and p.for_rotor("blade-element") == p
    fmu = p.for_rotor("fmu")
    assert fmu.height == PilotHold(None, 0.025, 0.01, 0.001, 0.3)
    assert fmu.speed == SpeedHold(TargetTrack((0.0, 5.0), (0.0, 50.0)), 1.7, 0.3, -15.0, 10.0, 10.0)
    assert (fmu.pitch, fmu.heading) == (base.pitch, base.heading)


def test_the_rotor_names_are_the_bridge_s():
    from jsbsim_bridge.aircraft import ROTORS
    from jsbsim_bridge.rotor_kinds import ROTOR_KINDS
    from jsbsim_bridge.scenario import ROTOR_NAMES

    assert ROTOR_NAMES == ROTORS == tuple(ROTOR_KINDS)


@pytest.mark.parametrize(("old", "new", "key", "value", "allowed"), [
    ("[pilot.gains.fmu.height]", "[pilot.gains.rotor.height]", "pilot.gains.rotor", "{'height': {'kp': 0.025}}",
     "keys fgrotor, blade-element, fmu"),
    ("[pilot.gains.fmu.height]", "[pilot.gains.fmu.roll]", "pilot.gains.fmu.roll", "{'kp': 0.025}",
     "keys speed, pitch, heading, height"),
    ("kp = 0.025", "limit = 0.5", "pilot.gains.fmu.height.limit", "0.5", "keys kp, kd, ki"),
    ("kp = 0.025", "kp = 1.5", "pilot.gains.fmu.height.kp", "1.5", "[0, 1]"),
    ("ki = 0.3", "kd = 0.3", "pilot.gains.fmu.speed.kd", "0.3", "keys kp, ki"),
    ("ki = 0.3", "ki = 11.0", "pilot.gains.fmu.speed.ki", "11.0", "[0, 10]"),
])  # fmt: skip
def test_bad_rotor_gains_name_the_key_the_value_and_the_allowed(tmp_path, old, new, key, value, allowed):
    text = BASE + PILOT + GAINS
    assert text.count(old) == 1, old
    with pytest.raises(ScenarioError) as info:
        _load(tmp_path, text.replace(old, new))
    message = str(info.value)
    assert re.search(rf"(?<![\w.\[]){re.escape(key)}(?![\w\[])", message), message
    assert f"= {value}" in message and allowed in message, message


def test_the_loops_that_need_one_another_are_refused_alone(tmp_path):
    no_pitch = BASE + PILOT.replace(PILOT[PILOT.index("[pilot.pitch]") : PILOT.index("[pilot.heading]")], "")
    with pytest.raises(ScenarioError, match=r"pilot\.speed = .*a speed hold without a pitch hold"):
        _load(tmp_path, no_pitch)
    both = BASE + PILOT.replace("[pilot.pitch]\n", "[pilot.pitch]\nt_s = [0.0]\ntarget_deg = [-5.0]\n")
    with pytest.raises(ScenarioError, match=r"pilot\.pitch\.t_s = \[0\.0\]: a pitch target with \[pilot\.speed\]"):
        _load(tmp_path, both)
    with pytest.raises(ScenarioError, match=r"pilot = \{\}: no hold; allowed: at least one of the tables"):
        _load(tmp_path, BASE + "[pilot]\n")
    with pytest.raises(ScenarioError, match=r"pilot = 3: not a table"):
        _load(tmp_path, BASE.replace('name = "probe"', 'pilot = 3\nname = "probe"'))


# --------------------------------------------------------------------------------------------------------------------
# The control law


class FakeSensors:
    """The aircraft's state as the pilot reads it (pilot.Sensors' interface), set by the test."""

    def __init__(self, **state):
        self.state = {"theta_deg": 0.0, "phi_deg": 0.0, "psi_deg": 0.0, "p_deg_s": 0.0, "q_deg_s": 0.0,
                      "r_deg_s": 0.0, "cas_kt": 0.0, "h_ft": 500.0, "hdot_fps": 0.0} | state  # fmt: skip

    def __getattr__(self, name):
        return lambda: self.state[name]


def _pilot(config, sensors, **kw):
    ref = {"theta0_deg": 2.0, "phi0_deg": -3.0, "psi0_deg": 0.0, "h0_ft": 500.0, "speed0_kt": 0.0} | kw
    return Pilot(config, sensors, **ref)


def test_the_pid_is_k_p_e_plus_k_d_rate_plus_k_i_integral():
    loop = Loop(kp=0.5, kd=0.2, ki=0.1)
    assert loop.command(2.0, -1.0, 0.5, -10.0, 10.0) == pytest.approx(0.5 * 2.0 - 0.2)  # I = 0 in the first step
    assert loop.integral == 1.0
    assert loop.command(2.0, 0.0, 0.5, -10.0, 10.0) == pytest.approx(1.0 + 0.1 * 1.0)


def test_too_slow_commands_nose_down_and_forward_cyclic():
    """A speed error of +10 kt (too slow): the attitude command goes nose down of the trimmed 2°, and the pitch
    hold answers a nose-high attitude with forward (positive) longitudinal cyclic."""
    speed = SpeedHold(TargetTrack((0.0,), (10.0,)), kp=1.0, ki=0.0, pitch_min_deg=-15.0, pitch_max_deg=10.0,
                      pitch_rate_limit_deg_s=60.0)  # fmt: skip
    config = PilotConfig(speed=speed, pitch=PilotHold(None, 0.1, 0.0, 0.0, 1.0))
    sensors = FakeSensors(theta_deg=2.0, cas_kt=0.0)
    pilot = _pilot(config, sensors)
    out = pilot.commands(0.0, 1.0)
    assert pilot.speed.theta_cmd_deg == pytest.approx(2.0 - 10.0)  # θ(0) − k_p e_V
    assert out["longitudinal"] == pytest.approx(0.1 * (2.0 - (2.0 - 10.0)))  # forward: nose down


def test_the_attitude_command_is_bounded_and_rate_limited():
    speed = SpeedHold(None, kp=10.0, ki=0.0, pitch_min_deg=-15.0, pitch_max_deg=10.0, pitch_rate_limit_deg_s=5.0)
    loop = SpeedLoop(speed, speed0_kt=100.0, theta0_deg=0.0)
    cmds = [loop.pitch_command_deg(k * 0.1, 0.0, 0.1) for k in range(50)]  # 100 kt too slow: full nose down
    assert cmds[0] == pytest.approx(-0.5)  # 5 °/s × 0.1 s
    assert np.allclose(np.diff(cmds[:30]), -0.5)
    assert min(cmds) == pytest.approx(-15.0)  # held at pitch_min_deg
    assert loop.rate_limited_frames == 29 and loop.loop.saturated_frames == 50  # the 30th step is exactly 0.5°


@pytest.mark.parametrize(("hold", "state", "control", "sign"), [
    ("roll", {"phi_deg": -5.0}, "lateral", 1.0),  # rolled left of the target −3°: right stick
    ("heading", {"psi_deg": 350.0}, "pedal", -1.0),  # nose 10° left of the target: right yaw, a negative pedal
    ("heading", {"psi_deg": 10.0}, "pedal", 1.0),  # nose right: a positive pedal yaws left
    ("height", {"h_ft": 480.0}, "collective", 1.0),  # 20 ft low: collective up
    ("pitch", {"theta_deg": 5.0}, "longitudinal", 1.0),  # nose 3° above the trimmed 2°: forward stick
])  # fmt: skip
def test_each_hold_moves_its_control_the_right_way(hold, state, control, sign):
    config = PilotConfig(**{hold: PilotHold(None, 0.01, 0.0, 0.0, 1.0)})
    out = _pilot(config, FakeSensors(**state)).commands(0.0, 0.01)
    assert set(out) == {control}
    assert math.copysign(1.0, out[control]) == sign and abs(out[control]) > 0.0


def test_the_heading_error_is_wrapped_across_north():
    assert wrap_deg(350.0 - 10.0) == -20.0 and wrap_deg(10.0 - 350.0) == 20.0 and wrap_deg(180.0) == -180.0
    config = PilotConfig(heading=PilotHold(TargetTrack((0.0,), (355.0,)), 0.01, 0.0, 0.0, 1.0))
    out = _pilot(config, FakeSensors(psi_deg=5.0)).commands(0.0, 0.01)
    assert out["pedal"] == pytest.approx(-0.01 * -10.0)  # 10° to the left, not 350° to the right


def test_saturation_and_anti_windup():
    """A long error the command cannot follow (held at its limit): the integral stops growing, so the command
    leaves the limit as soon as the error reverses.  A plain integrator would have stored 100 × the limit and
    stayed saturated for as long again."""
    loop = Loop(kp=0.1, kd=0.0, ki=0.5)
    for _ in range(1000):  # 10 s of a 10° error: k_p e alone would ask 1.0, the limit is 0.3
        u = loop.command(10.0, 0.0, 0.01, -0.3, 0.3)
    assert u == 0.3 and loop.saturated_frames == 1000
    assert loop.integral == 0.0  # nothing wound up: saturated from the first step
    assert loop.command(-1.0, 0.0, 0.01, -0.3, 0.3) == pytest.approx(-0.1)  # out of the limit at once
    # a clamp the error does not push (the rate term drives past the limit): counted, and the error integrated
    rate_driven = Loop(kp=0.1, kd=1.0, ki=0.5)
    assert rate_driven.command(-1.0, 1.0, 0.01, -0.3, 0.3) == 0.3
    assert rate_driven.saturated_frames == 1 and rate_driven.integral == -0.01
    windup = Loop(kp=0.1, kd=0.0, ki=0.5)
    for _ in range(1000):  # an error the command follows: the integral term alone never exceeds the limit
        windup.command(0.5, 0.0, 0.01, -0.3, 0.3)
    assert windup.ki * windup.integral <= 0.3 + 1e-12


def test_a_hold_stays_inside_the_control_s_travel_from_trim():
    """The FCS clips the sum of stick and trim to [−1, 1]: with the trim at 0.8, only 0.2 of travel is left."""
    config = PilotConfig(height=PilotHold(None, 1.0, 0.0, 0.0, 1.0))
    pilot = Pilot(config, FakeSensors(h_ft=0.0), 0.0, 0.0, 0.0, 500.0, 0.0, travel={"collective": (-1.8, 0.2)})
    assert pilot.commands(0.0, 0.01)["collective"] == 0.2
    assert pilot.report() == {"saturated_frames": {"height": 1}}


def test_the_stick_map_is_inverted_exactly():
    """The pilot commands the control after the FCS's centre-sensitivity map: the stick it writes, shaped, is
    the trimmed stick's shaped value plus the command (for any trimmed stick)."""
    s = StickShaping(1.5)
    for trimmed in (0.0, 0.3, -0.4):
        for c in (0.0, 0.05, -0.2, 0.6):
            stick = trimmed + s.stick_offset(c, trimmed)
            assert s.shaped(stick) == pytest.approx(s.shaped(trimmed) + c, abs=1e-14)  # rounding of the powers
    assert s.stick_offset(0.1, 0.0) == pytest.approx(0.1 ** (1 / 1.5))
    with pytest.raises(ValueError, match="allowed a finite number > 0"):
        StickShaping(0.0)


# --------------------------------------------------------------------------------------------------------------------
# The gain design (pilot_design)


def _poly(roots):
    return np.real(np.poly(roots))


@pytest.mark.parametrize("model", [AxisModel(0.3, 3.0, 100.0, 0.0), AxisModel(0.4, -0.15, 65.0, 0.0)])
def test_the_design_puts_the_roots_where_asked(model):
    """An axis less damped than asked: the closed loop's roots are (s² + 2ζω s + ω²)(s + ω/4) exactly."""
    g = design(model, omega=2.0, damping=0.7)
    want = _poly([-1.4 + 2.0 * math.sqrt(0.51) * 1j, -1.4 - 2.0 * math.sqrt(0.51) * 1j, -0.5])
    got = [1.0, model.a1 + model.b * g["kd"], model.a0 + model.b * g["kp"], model.b * g["ki"]]
    assert np.allclose(got, want, rtol=1e-12)
    assert g["kd"] > 0.0


def test_a_well_damped_axis_gets_no_rate_gain_and_keeps_its_pair_at_the_crossover():
    model = AxisModel(60.0, 24.0, 840.0, 0.0)  # FGRotor's pitch with the AFCS (docs/scenarios.md)
    g = design(model, omega=2.0, damping=0.7)
    assert g["kd"] == 0.0
    pair = [z for z in g["roots"] if abs(z.imag) > 1e-9]
    assert abs(pair[0]) == pytest.approx(2.0, rel=1e-9) and -pair[0].real / abs(pair[0]) == pytest.approx(0.7)
    with pytest.raises(ValueError, match="k_p = .* < 0"):
        design(AxisModel(0.2, 30.0, 100.0, 0.0), omega=1.0)  # the AFCS's hold is stiffer than ω² asks
    with pytest.raises(ValueError, match="not positive"):
        design(AxisModel(0.2, 3.0, -100.0, 0.0), omega=1.0)


def test_the_speed_loop_design_is_g_over_the_thrust_tilt():
    """V̇ = c k_p e + c k_i ∫e with c = g π/180 per (m/s per kt): the roots of s² + c k_p s + c k_i at ω, ζ."""
    g = design_speed(0.4, 0.7)
    c = 9.80665 * math.pi / 180.0 / (1852.0 / 3600.0)
    assert c * g["kp"] == pytest.approx(2 * 0.7 * 0.4) and c * g["ki"] == pytest.approx(0.16)


def test_the_fit_recovers_a_known_axis_from_its_response():
    """A doublet through the 50 ms lag into ẍ = −a1 ẋ − a0 x + b u + c, sampled at 120 Hz: the fit returns the
    model it was made with (to 1e-6: the optimiser's tolerance on an exact, noise-free record)."""
    t = np.arange(0.0, 6.0, 1.0 / 120.0)
    u = lagged(np.where((t >= 1.0) & (t < 2.0), 0.05, np.where((t >= 2.0) & (t < 3.0), -0.05, 0.0)), 1 / 120)
    truth = (8.0, 4.0, 300.0, 0.02)
    x, xdot = simulate(truth, t, u, 0.0, 0.0).T
    m = fit_axis(t, x, xdot, u)
    assert (m.a1, m.a0, m.b) == pytest.approx(truth[:3], rel=1e-6)
    assert m.rms_fit < 1e-6


# --------------------------------------------------------------------------------------------------------------------
# The flight


def _frames(folder: Path) -> dict[str, np.ndarray]:
    import csv

    with (folder / "frames.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.mark.slow
@pytest.mark.parametrize("rotor", ["fgrotor", "fmu"])
def test_the_pilot_flies_the_acceleration_to_100_kt_with_either_rotor(tmp_path, fmu_build, rotor):
    """A real flight test, not a check of the code's shape: the shipped accel_hover_to_100kt (the pilot on, gains
    from pilot_design: the holds' own with FGRotor, [pilot.gains.fmu] with the rotor FMU), governed rpm, AFCS on,
    45 s at 120 Hz.  It fails if the pilot's signs, gains, limits or anti-windup break, or if the aircraft changes
    under it.  The brief's criteria: 100 kt by 45 s, |φ| ≤ 5°, heading within ±5°, height within ±50 ft, with
    both rotors.  Measured, (4, 2) here: FGRotor 100 kt at 34 s, |φ| 2.9° (the trimmed roll attitude of the hover
    is −2.8°), heading 1.3°, height 19.7 ft, the same as (12, 8) to 0.1 kt and 0.1° since FGRotor's loads do not
    see the truncation; the rotor FMU (its loads do see it) 100 kt at 36.5 s, |φ| 1.7°, heading 1.1°, height
    26.0 ft.  (12, 8), make demo: the rotor FMU 100 kt
    at 35.5 s, |φ| 3.3°, heading 2.5°, height 27.4 ft."""
    from jsbsim_bridge.aircraft import rotor_geometry
    from jsbsim_bridge.coupling import fmu_spec
    from jsbsim_bridge.rotor_fmu import rotor_description, rotor_fmu_spec
    from jsbsim_bridge.rotor_fmu_kind import ROTOR_STEP_S
    from jsbsim_bridge.scenario import find_scenario
    from jsbsim_bridge.sim import RunOptions, fmu_step_s, run

    if rotor == "fmu":
        spec = rotor_fmu_spec(rotor_geometry(), rotor_description(), 4, 2, ROTOR_STEP_S)
    else:
        spec = fmu_spec(rotor_geometry(), odd=4, even=2, step_s=fmu_step_s(120))
    cache = tmp_path / "fmu"
    cache.mkdir()
    (cache / f"rotor_inflow_{spec.token().strip('{}')}.fmu").symlink_to(fmu_build(spec))  # the session's build
    scenario = load_scenario(find_scenario("accel_hover_to_100kt"))
    assert scenario.pilot is not None and scenario.inputs == ()  # flown by the pilot alone
    out = tmp_path / "run"
    summary = run(scenario, RunOptions(out=out, odd=4, even=2, fmu_cache=cache, rotor=rotor))
    assert summary["exit_reason"] == "completed" and summary["frames"] == 5400 and summary["rotor"] == rotor
    d = _frames(out)
    t, cas = d["t_s"], d["vc_kt"]
    assert cas[t <= 45.0 + 1e-9].max() >= 100.0  # reached by 45 s
    assert abs(cas[-1] - 100.0) < 2.0  # and held there: not an overshoot on the way to somewhere else
    ex = summary["excursions"]
    assert ex["phi_deg"] <= 5.0 and ex["heading_change_deg"] <= 5.0 and ex["altitude_change_ft"] <= 50.0
    # the summary's excursions are the CSV's maxima (the reference: the trim point, the scenario's initial state;
    # 1e-9: the state at t = 0 equals it to rounding)
    heading = (d["psi_deg"] - scenario.initial.heading_deg + 180.0) % 360.0 - 180.0
    assert ex["phi_deg"] == pytest.approx(np.abs(d["phi_deg"]).max(), abs=1e-9)
    assert ex["theta_deg"] == pytest.approx(np.abs(d["theta_deg"]).max(), abs=1e-9)
    assert ex["heading_change_deg"] == pytest.approx(np.abs(heading).max(), abs=1e-9)
    assert ex["altitude_change_ft"] == pytest.approx(np.abs(d["h_ft"] - 500.0).max(), abs=1e-9)
    assert summary["final"] == {"cas_kt": cas[-1], "altitude_ft": d["h_ft"][-1]}
    # the pilot flew it without hitting its limits (the acceleration is within the aircraft's means)
    assert set(summary["pilot"]["saturated_frames"]) == {"speed", "pitch", "roll", "heading", "height"}


@pytest.mark.slow
def test_the_shipped_gains_are_the_design_s_from_the_measured_aircraft(tmp_path, fmu_build):
    """accel_hover_to_100kt's gains are pilot_design's, from the aircraft identified now (four doublet flights from
    the hover trim, FGRotor, AFCS on): within 5 %, the file's rounding to two figures (0.115 → 0.11 is 4.3 %).  A
    change of the aircraft, the AFCS or the FCS that moves the loops fails here, so the gains do not go stale.
    (4, 2) here: the identified axes equal (12, 8)'s to four figures, FGRotor's loads not seeing the truncation.)"""
    from jsbsim_bridge.aircraft import rotor_geometry
    from jsbsim_bridge.coupling import fmu_spec
    from jsbsim_bridge.pilot_design import gains, identify
    from jsbsim_bridge.scenario import find_scenario
    from jsbsim_bridge.sim import fmu_step_s

    spec = fmu_spec(rotor_geometry(), odd=4, even=2, step_s=fmu_step_s(120))
    cache = tmp_path / "fmu"
    cache.mkdir()
    (cache / f"rotor_inflow_{spec.token().strip('{}')}.fmu").symlink_to(fmu_build(spec))
    models = identify("fgrotor", 0.0, odd=4, even=2, fmu_cache=cache)
    assert all(m.rms_fit < 0.3 for m in models.values()), models  # the model fits (measured 0.007–0.21)
    derived = gains(models)
    pilot = load_scenario(find_scenario("accel_hover_to_100kt")).pilot
    for axis in ("pitch", "roll", "heading", "height"):
        hold = getattr(pilot, axis)
        for k in ("kp", "kd", "ki"):
            assert getattr(hold, k) == pytest.approx(derived[axis][k], rel=0.05, abs=1e-12), (axis, k)
    assert (pilot.speed.kp, pilot.speed.ki) == pytest.approx((derived["speed"]["kp"], derived["speed"]["ki"]), rel=0.05)
