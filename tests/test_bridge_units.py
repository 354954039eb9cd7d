"""The bridge's units/frames module and budget monitor (no JSBSim run)."""

import math

import numpy as np
import pytest

from jsbsim_bridge.budget import BudgetMiss, BudgetMonitor
from jsbsim_bridge.units import (
    FT_M,
    LBF_N,
    LBFFT_NM,
    SLUG_FT3_KG_M3,
    air_velocity_at_point_body,
    body_to_hub_point,
    downwash_angles,
    freestream_hub,
    hub_frame,
    hub_to_body,
    structural_to_body_m,  # fmt: skip
)


def test_conversion_factors_against_their_definitions():
    assert FT_M == 0.3048 and LBF_N == pytest.approx(0.45359237 * 9.80665, rel=1e-15)
    assert LBFFT_NM == pytest.approx(1.3558179483314004, rel=1e-15)
    assert SLUG_FT3_KG_M3 == pytest.approx(LBF_N / FT_M / FT_M**3, rel=1e-8)  # 1 slug = 1 lbf s²/ft


def test_structural_to_body_flips_x_and_z():
    # 10 in aft and 20 in above the CG: body x −0.254 m (aft), z −0.508 m (up)
    assert np.allclose(structural_to_body_m((182.0, 5.0, 95.0), (172.0, 0.0, 75.0)), [-0.254, 0.127, -0.508])


def test_untilted_shaft_hub_frame_is_the_body_frame():
    f = hub_frame((176.0, 0.0, 153.0), (172.0, 0.0, 75.0), 90.0)
    assert f.shaft_tilt_rad == 0.0 and np.allclose(f.body_to_hub, np.eye(3))
    assert np.allclose(f.hub_from_cg_body_m, [-4 * 0.0254, 0.0, -78 * 0.0254])


def test_forward_tilted_shaft():
    f = hub_frame((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 85.0)  # thrust axis 5° forward of vertical
    assert f.shaft_tilt_rad == pytest.approx(math.radians(5.0))
    thrust_axis_body = f.body_to_hub.T @ np.array([0.0, 0.0, -1.0])  # up the shaft, in body axes
    assert thrust_axis_body[0] == pytest.approx(math.sin(math.radians(5.0)))  # leans to the nose
    assert np.allclose(f.body_to_hub @ f.body_to_hub.T, np.eye(3))
    assert np.allclose(hub_to_body(f, f.body_to_hub @ [1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])


def test_freestream_at_the_hub_includes_the_rotation():
    f = hub_frame((176.0, 0.0, 153.0), (172.0, 0.0, 75.0), 90.0)
    # forward flight at 100 ft/s: the air comes from the nose (freestream_x < 0)
    assert np.allclose(freestream_hub(f, (100.0, 0.0, 0.0), (0.0, 0.0, 0.0)), [-30.48, 0.0, 0.0])
    # pitching nose-up at q = 0.1 rad/s moves the hub (1.98 m above the CG) aft: the air meets it from behind;
    # the hub 0.10 m aft of the CG moves down: the air meets it from below (freestream_z < 0, up)
    v = freestream_hub(f, (0.0, 0.0, 0.0), (0.0, 0.1, 0.0))
    assert v[0] == pytest.approx(0.1 * 78 * 0.0254) and v[2] == pytest.approx(-0.1 * 4 * 0.0254)


def test_probe_position_relative_to_the_hub():
    f = hub_frame((176.0, 0.0, 153.0), (172.0, 0.0, 75.0), 90.0)
    tail = structural_to_body_m((370.0, 0.0, 75.0), (172.0, 0.0, 75.0))
    assert np.allclose(body_to_hub_point(f, tail), [-194 * 0.0254, 0.0, 78 * 0.0254])  # aft and below the hub


def test_downwash_angles_reproduce_fgrotor_formula():
    """FGRotor: θ = atan2(−u, v_i − w), φ = atan2(v, v_i − w) with the aircraft's velocity (u, v, w)."""
    u, v, w, vi = 30.0, -4.0, 2.0, 10.0
    theta, phi, speed = downwash_angles(air_velocity_at_point_body((u / FT_M, v / FT_M, w / FT_M), (0, 0, 0),
                                                                   (0, 0, 0)), np.array([0.0, 0.0, vi]))  # fmt: skip
    assert theta == pytest.approx(math.atan2(-u, vi - w)) and phi == pytest.approx(math.atan2(v, vi - w))
    assert speed == pytest.approx(math.sqrt(u * u + v * v + (vi - w) ** 2))


class FakeClock:
    def __init__(self, ticks_ns):
        self.ticks = list(ticks_ns)

    def __call__(self):
        return self.ticks.pop(0)


def test_budget_monitor_counts_misses_and_reports_percentiles():
    mon = BudgetMonitor(100.0, "count", clock_ns=FakeClock([]))
    for us in [50.0] * 998 + [150.0, 400.0]:
        mon.record(0, int(us * 1000), 0, int((us + 20.0) * 1000))
    rep = mon.report()
    assert rep["frames"] == 1000 and rep["inflow_step_us"]["misses"] == 2
    assert rep["inflow_step_us"]["p50"] == 50.0 and rep["inflow_step_us"]["max"] == 400.0
    assert 150.0 <= rep["inflow_step_us"]["p999"] <= 400.0
    assert rep["fits_frame_rates_hz"] == [60, 120, 240]  # the worst whole frame, 420 µs, fits 4.17 ms


def test_budget_monitor_fails_at_the_first_miss_and_uses_the_injected_clock():
    clock = FakeClock([0, 40_000, 100_000, 250_000])
    mon = BudgetMonitor(100.0, "fail", clock_ns=clock)
    a, b = mon.now(), mon.now()
    mon.record(a, b, a, b)  # 40 µs: fine
    c, d = mon.now(), mon.now()
    with pytest.raises(BudgetMiss, match="150.0 µs, over the budget of 100 µs"):
        mon.record(c, d, c, d)
    assert mon.misses == 1


def test_frame_rates_the_frames_fit():
    mon = BudgetMonitor(1000.0)
    mon.record(0, 1000, 0, 20_000_000)  # a 20 ms frame fits none of 60/120/240 Hz
    assert mon.report()["fits_frame_rates_hz"] == []
    mon = BudgetMonitor(1000.0)
    mon.record(0, 1000, 0, 5_000_000)  # 5 ms: 60 and 120 Hz
    assert mon.report()["fits_frame_rates_hz"] == [60, 120]


@pytest.mark.parametrize(("kwargs", "message"), [({"budget_us": 0.0}, "budget_us"), ({"budget_us": float("nan")},
                         "budget_us"), ({"budget_us": 10.0, "on_miss": "ignore"}, "on_miss")])  # fmt: skip
def test_budget_monitor_refuses_bad_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BudgetMonitor(**kwargs)


# ---- the bridge's rotor-speed model (rotor_speed.py) ----
from jsbsim_bridge.rotor_speed import HP_FTLBF_S, RotorSpeed  # noqa: E402

OMEGA_REF = 324.0 * 2 * math.pi / 60.0


def _rotor():
    return RotorSpeed(2900.0, OMEGA_REF, 1500.0)


def test_trimmed_rotor_speed_stays_put():
    r = _rotor()
    r.trim(768.0 * HP_FTLBF_S)
    for _ in range(1200):
        r.step(1 / 120, 768.0 * HP_FTLBF_S)
    assert r.omega_rad_s == pytest.approx(OMEGA_REF, rel=1e-12)


def test_power_cut_decays_at_the_rate_of_the_energy_balance():
    """I Ω dΩ/dt = −P with P constant: Ω² = Ω0² − 2 P t / I exactly.  Explicit Euler per frame errs by O(dt): the
    drop after 0.1 s is within 0.2 % of the exact one (measured 0.05 %)."""
    r = _rotor()
    r.trim(768.0 * HP_FTLBF_S)
    r.power_on = False
    for _ in range(12):
        r.step(1 / 120, 768.0 * HP_FTLBF_S)
    expected = math.sqrt(OMEGA_REF**2 - 2 * 768.0 * HP_FTLBF_S * 0.1 / 2900.0) - OMEGA_REF
    assert r.omega_rad_s - OMEGA_REF == pytest.approx(expected, rel=2e-3)


def test_governor_recovers_a_load_step_without_steady_error():
    r = _rotor()
    r.trim(500.0 * HP_FTLBF_S)
    low = OMEGA_REF
    for _ in range(120 * 30):  # a 300 hp load step held for 30 s: the integrator takes it
        low = min(low, r.step(1 / 120, 800.0 * HP_FTLBF_S))
    assert low < OMEGA_REF * 0.995  # it drooped first
    assert r.omega_rad_s == pytest.approx(OMEGA_REF, rel=1e-4)
    assert r.power_ftlbf_s == pytest.approx(800.0 * HP_FTLBF_S, rel=1e-3)


def test_governor_power_is_limited():
    r = _rotor()
    r.trim(1400.0 * HP_FTLBF_S)
    for _ in range(600):
        r.step(1 / 120, 2000.0 * HP_FTLBF_S)  # more than the engine has: the rotor slows, power at its limit
    assert r.power_ftlbf_s == 1500.0 * HP_FTLBF_S and r.omega_rad_s < OMEGA_REF


def test_rotor_speed_refuses_bad_parameters():
    with pytest.raises(ValueError, match="polar_moment_slugft2"):
        RotorSpeed(0.0, OMEGA_REF, 1500.0)
