"""The ground under the aircraft (jsbsim_bridge.ground): the hub's height above the terrain and the ground's normal in
hub axes against closed forms for a pitched and a banked aircraft, JSBSim's own contact heights, the wheel height's
CG altitude, the tilt clamp, the CSV's columns, the scenarios near the ground and the ground-effect table's
arithmetic (jsbsim_bridge.ground_flights)."""

import io
import math

import jsbsim
import numpy as np
import pytest

from inflow_core.errors import InflowConfigError
from jsbsim_bridge.aircraft import DERIVED, derive, rotor_geometry
from jsbsim_bridge.coupling import BridgeError, frame_of
from jsbsim_bridge.ground import (
    MAX_TILT_DEG,
    NO_GROUND,
    GroundFeed,
    cg_altitude_for_wheel_height,
    clamp_tilt,
    gear_points_body_ft,
    ground_normal_hub,
    hub_height_m,
    wheel_height_ft,
)
from jsbsim_bridge.scenario import ScenarioError, find_scenario, load_scenario
from jsbsim_bridge.units import FT_M, HubFrame

#: an AH-1S-like hub: 0.1 m aft of the CG and 2 m above it (body z down), the shaft tilted 3° forward
FRAME = HubFrame(np.array([-0.1, 0.0, -2.0]), math.radians(3.0))


class _Node:
    def __init__(self, props, name):
        self.props, self.name = props, name

    def get_double_value(self):
        return self.props[self.name]


class _Fdm:
    """JSBSim as the feed sees it: nodes of the properties it has, None for any other (as get_node(name, False))."""

    def __init__(self, props):
        self.props = props

    def get_property_manager(self):
        return self

    def get_node(self, name, create):
        return _Node(self.props, name) if name in self.props else None


def test_a_pitched_aircraft_s_hub_height_and_ground_normal_are_the_closed_forms():
    """Nose up θ, wings level: a point (x, z) of the body (x forward, z down) stands x sin θ − z cos θ above the CG;
    the ground's normal (down) in body axes is (−sin θ, 0, cos θ), and in hub axes of a shaft tilted τ forward it is
    tilted by θ − τ: (−sin(θ − τ), 0, cos(θ − τ))."""
    theta, tau = math.radians(12.0), FRAME.shaft_tilt_rad
    h_cg_ft = 20.0
    x, z = FRAME.hub_from_cg_body_m[0], FRAME.hub_from_cg_body_m[2]
    expected = h_cg_ft * FT_M + x * math.sin(theta) - z * math.cos(theta)
    assert hub_height_m(h_cg_ft, theta, 0.0, FRAME) == pytest.approx(expected, abs=1e-12)  # rounding of a few terms
    n = ground_normal_hub(theta, 0.0, FRAME)
    assert n == pytest.approx((-math.sin(theta - tau), 0.0, math.cos(theta - tau)), abs=1e-15)


def test_a_banked_aircraft_s_hub_height_and_ground_normal_are_the_closed_forms():
    """Right wing down φ, no pitch: a point (y, z) of the body stands −y sin φ − z cos φ above the CG; the normal in
    body axes is (0, sin φ, cos φ), turned about y by the shaft's tilt: (τ ≠ 0) (sin τ cos φ, sin φ, cos τ cos φ)."""
    phi, tau = math.radians(-25.0), FRAME.shaft_tilt_rad
    r = np.array([0.3, 1.5, -2.0])  # a hub off the plane of symmetry too, so that the bank's y arm counts
    frame = HubFrame(r, tau)
    expected = 3.0 - r[1] * math.sin(phi) - r[2] * math.cos(phi)
    assert hub_height_m(3.0 / FT_M, 0.0, phi, frame) == pytest.approx(expected, abs=1e-12)
    n = ground_normal_hub(0.0, phi, frame)
    assert n == pytest.approx((math.sin(tau) * math.cos(phi), math.sin(phi), math.cos(tau) * math.cos(phi)), abs=1e-15)
    assert math.hypot(*n) == pytest.approx(1.0, abs=1e-15)


def test_the_feed_reads_jsbsim_s_properties_and_refuses_a_missing_one():
    props = {"position/h-agl-ft": 30.0, "attitude/theta-rad": 0.1, "attitude/phi-rad": -0.2}
    feed = GroundFeed(_Fdm(props), FRAME)
    h, *n = feed.inputs()
    assert h == hub_height_m(30.0, 0.1, -0.2, FRAME) and tuple(n) == ground_normal_hub(0.1, -0.2, FRAME)
    assert feed.hub_height_m() == h
    assert GroundFeed(_Fdm(props), FRAME, present=False).inputs() == NO_GROUND  # the reference without the ground
    with pytest.raises(BridgeError, match="position/h-agl-ft"):
        GroundFeed(_Fdm({k: v for k, v in props.items() if k != "position/h-agl-ft"}), FRAME)


def test_a_ground_steeper_than_the_fmu_takes_is_fed_at_its_limit_and_counted():
    """The normal is turned toward the shaft to MAX_TILT_DEG in its own azimuth plane (a unit vector still); a banked
    aircraft past it near the ground is counted in tilt_clamps."""
    n = (math.sin(math.radians(70.0)) * math.cos(0.4), math.sin(math.radians(70.0)) * math.sin(0.4),
         math.cos(math.radians(70.0)))  # fmt: skip
    m, clamped = clamp_tilt(n)
    assert clamped and math.degrees(math.acos(m[2])) == pytest.approx(MAX_TILT_DEG, abs=1e-9)
    assert math.hypot(*m) == pytest.approx(1.0, abs=1e-15) and math.atan2(m[1], m[0]) == pytest.approx(0.4, abs=1e-15)
    assert clamp_tilt((0.0, 0.5, math.sqrt(0.75))) == ((0.0, 0.5, math.sqrt(0.75)), False)  # 30°: untouched
    feed = GroundFeed(_Fdm({"position/h-agl-ft": 10.0, "attitude/theta-rad": 0.0, "attitude/phi-rad": 1.2}),
                      HubFrame(np.zeros(3), 0.0))  # fmt: skip
    feed.inputs()
    feed.inputs()
    assert feed.tilt_clamps == 2


@pytest.fixture(scope="module")
def fdm(tmp_path_factory):
    root = derive(tmp_path_factory.mktemp("ground_ac"), fixed_rpm=True, rotor="fmu")
    f = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    f.set_debug_level(0)
    f.set_aircraft_path(str(root / "aircraft"))
    f.set_dt(1 / 120)
    assert f.load_model(DERIVED)
    return f


@pytest.mark.parametrize(("theta_deg", "phi_deg"), [(0.0, 0.0), (8.0, 0.0), (0.0, -15.0), (-5.0, 10.0)])
def test_the_geometry_gives_jsbsim_s_own_contact_heights(fdm, theta_deg, phi_deg):
    """JSBSim's h-agl is the CG's: each skid contact's height from it by the feed's geometry equals JSBSim's own
    gear/unit[i]/AGL-ft (its contact model's independent computation from the CG's location and the attitude) to
    3e-6 ft: JSBSim's terrain is the ellipsoid, which falls away from the plane by d²/2R_e at a horizontal
    distance d, 2.9e-6 ft at the skids' 11 ft; the hub's height, the same formula at the hub's arm, then stands on
    the same footing."""
    fdm["ic/h-sl-ft"] = 40.0
    fdm["ic/theta-rad"], fdm["ic/phi-rad"] = math.radians(theta_deg), math.radians(phi_deg)
    fdm.run_ic()
    theta, phi = fdm["attitude/theta-rad"], fdm["attitude/phi-rad"]
    h = fdm["position/h-agl-ft"]
    for i, p in enumerate(gear_points_body_ft(fdm)):
        frame = HubFrame(np.array(p) * FT_M, 0.0)
        assert hub_height_m(h, theta, phi, frame) / FT_M == pytest.approx(fdm[f"gear/unit[{i}]/AGL-ft"], abs=3e-6)
    g = rotor_geometry()
    hub = hub_height_m(h, theta, phi, frame_of(g)) / FT_M
    level = h + (g.hub_in[2] - g.cg_in[2]) / 12.0  # the hub 78 in above the CG at a level attitude
    assert hub == pytest.approx(level, abs=1e-9) if theta_deg == phi_deg == 0.0 else abs(hub - level) < 2.0


def test_the_wheel_height_puts_the_lowest_skid_there(fdm):
    """cg_altitude_for_wheel_height at an attitude, then JSBSim at that altitude and attitude: its lowest contact
    (wheel_height_ft) is at the height asked, to the ellipsoid's fall from the plane (3e-6 ft, as above)."""
    theta, phi = math.radians(-3.0), math.radians(-0.8)
    alt = cg_altitude_for_wheel_height(fdm, 5.0, theta, phi)
    fdm["ic/h-sl-ft"], fdm["ic/theta-rad"], fdm["ic/phi-rad"] = alt, theta, phi
    fdm.run_ic()
    assert wheel_height_ft(fdm) == pytest.approx(5.0, abs=3e-6)
    assert 11.0 < alt < 12.5  # the skids 6.7 ft below the CG (z 75 in against −5 in), the pitch's share of it


def test_the_recorder_writes_the_hub_height_power_and_thrust():
    from jsbsim_bridge.controls import PILOT_COMMANDS
    from jsbsim_bridge.frame_outputs import FTLBF_S_KW, GROUND_COLUMNS, STATE_COLUMNS, FrameRecorder, csv_header

    props = {p: 0.0 for p in (*STATE_COLUMNS.values(), *PILOT_COMMANDS.values())}
    props |= {"position/h-agl-ft": 12.0, "attitude/theta-rad": 0.0, "attitude/phi-rad": 0.0}
    fh = io.StringIO()

    class F(_Fdm):
        def __getitem__(self, name):
            return self.props[name]

    f = F(props)
    rec = FrameRecorder(fh, f, PILOT_COMMANDS, ground=GroundFeed(f, FRAME), power=lambda: 1000.0, thrust=lambda: 8.5e3)
    rec.row(0.0, 0.01, {}, 1.0, 2.0)
    header, row = (line.split(",") for line in fh.getvalue().splitlines())
    assert header == csv_header(PILOT_COMMANDS) and set(GROUND_COLUMNS) <= set(header)
    got = dict(zip(header, map(float, row), strict=True))
    assert got["ground_height_m"] == pytest.approx(12.0 * FT_M + 2.0, abs=1e-12)  # the hub 2 m above the CG, level
    assert got["main_power_kw"] == pytest.approx(1000.0 * FTLBF_S_KW, rel=1e-15) and got["main_thrust_lbf"] == 8.5e3
    assert FTLBF_S_KW == pytest.approx(1.3558179483314004e-3, rel=1e-15)  # 1 ft·lbf/s = 1.3558179... W (exact)


def test_the_flights_near_the_ground_load():
    """hover_ige and takeoff start at a wheel height (the CG's altitude found at run time), landing from 40 kt; all
    three hold the hover's position (the signed speed hold, the lateral speed hold)."""
    hover, takeoff, landing = (load_scenario(find_scenario(n)) for n in ("hover_ige", "takeoff", "landing"))
    assert (hover.initial.wheel_height_ft, hover.initial.speed_kt, hover.duration_s) == (5.0, 0.0, 20.0)
    assert takeoff.initial.wheel_height_ft == 1.0 and takeoff.pilot.height.target.value[-1] == 59.5
    assert landing.initial.wheel_height_ft is None
    assert (landing.initial.altitude_ft, landing.initial.speed_kt) == (100.0, 40.0)
    assert landing.pilot.speed.target.value[-1] == 0.0 and landing.pilot.height.target.value[-1] == 11.8
    # the take-off's top: a hub height of 3 R = 66 ft, the hub 78 in above the CG
    g = rotor_geometry()
    assert takeoff.pilot.height.target.value[-1] + (g.hub_in[2] - g.cg_in[2]) / 12.0 == pytest.approx(3 * g.radius_ft)
    for s in (hover, takeoff, landing):
        assert set(s.pilot.gains) == {"fmu"}  # the rotor FMU's aircraft's own design (accel_hover_to_100kt)
        assert s.pilot.speed.signed and s.pilot.lateral_speed is not None and s.pilot.speed.target is not None \
            if s is landing else s.pilot.speed.signed and s.pilot.speed.target is None  # fmt: skip


def test_a_wheel_height_with_an_altitude_is_refused(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('name = "x"\nduration_s = 1.0\n[initial]\naltitude_ft = 10.0\nwheel_height_ft = 5.0\nspeed_kt = 0.0\n')
    with pytest.raises(ScenarioError, match="initial.wheel_height_ft.*given with initial.altitude_ft"):
        load_scenario(p)
    p.write_text('name = "x"\nduration_s = 1.0\n[initial]\nwheel_height_ft = 0.0\nspeed_kt = 0.0\n')
    with pytest.raises(ScenarioError, match=r"initial.wheel_height_ft = 0.0.*\(0, 20000\]"):
        load_scenario(p)


def test_the_derived_aircraft_without_ground_effect_has_groundeffectexp_zero(tmp_path):
    engine = derive(tmp_path / "a", ground_effect=False) / "aircraft" / DERIVED / "Engines" / "ah1s_rotor.xml"
    assert "<groundeffectexp> 0.0 </groundeffectexp>" in engine.read_text()
    stock = derive(tmp_path / "b") / "aircraft" / DERIVED / "Engines" / "ah1s_rotor.xml"
    assert "0.19" in stock.read_text().split("<groundeffectexp>")[1].split("</groundeffectexp>")[0]


def test_the_table_s_window_mean_and_ratios():
    """A Hann-weighted mean removes a 2/rev oscillation of ±70 % to 1e-4 over 15 s at 120 Hz; Cheeseman & Bennett
    at z = R: 1 − 1/16; the core's own hover at z/R = 0.75 and 1 is docs/validation.md's hover table (0.9361, 0.9598);
    a row's expected whole-power ratio applies the induced ratio to the induced share only."""
    from jsbsim_bridge.ground_flights import cheeseman_bennett, core_hover_ratio, ground_row, window_mean

    t = np.arange(1, 2401) / 120.0
    y = 500.0 * (1.0 + 0.7 * np.sin(2 * math.pi * 10.8 * t + 0.3))
    assert window_mean(t, y, (5.0, 20.0)) == pytest.approx(500.0, rel=1e-4)
    assert cheeseman_bennett(1.0) == 1.0 - 1.0 / 16.0
    assert core_hover_ratio(0.75, 6, 4) == pytest.approx(0.9361, abs=5e-5)  # the table's four digits
    assert core_hover_ratio(1.0, 6, 4) == pytest.approx(0.9598, abs=5e-5)
    radius = 6.7056
    frames = {"t_s": t, "ground_height_m": np.full_like(t, radius), "main_power_kw": np.full_like(t, 900.0),
              "main_thrust_lbf": np.full_like(t, 8500.0), "fg_vi_fps": np.full_like(t, 30.0),
              "lambda_0": np.zeros_like(t), "rotor_rpm": np.full_like(t, 324.0)}  # fmt: skip
    off = dict(frames, main_power_kw=np.full_like(t, 1000.0))
    row = ground_row("hover_ige", "fgrotor", frames, off, radius, 4, 2)
    share = 8500.0 * 30.0 * 1.3558179483314004e-3 / 1000.0
    assert row["ratio"] == pytest.approx(0.9, rel=1e-12) and row["induced_share"] == pytest.approx(share, rel=1e-9)
    assert row["cb_power"] == pytest.approx(1.0 - share / 16.0, rel=1e-9)
    with pytest.raises(InflowConfigError, match="too short"):
        window_mean(t[:10], y[:10], (5.0, 20.0))
