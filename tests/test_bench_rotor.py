"""bench/rotor_bench.py and its rows in bench/bench_table.py: the step's accuracy measure, the bridge's choice, the
hover trim it rests on, the collective's travel, and the table."""

from __future__ import annotations

import math

import pytest

from bench.bench_table import markdown
from bench.rotor_bench import (
    POWER_TOLERANCE,
    TRIM_THRUST_TOLERANCE,
    TRIM_TRAVEL_TOLERANCE,
    accuracy,
    choose,
    collective_travel_rad,
    hover_trim,
    hub_weight_n,
    richardson,
)


def test_richardson_recovers_the_limit_of_a_first_order_quantity():
    # x(h) = a + b h exactly: the extrapolation is exact to rounding (|x| ~ 1: 1e-15)
    a, b = 0.2781, -3.9
    assert richardson(1e-3, a + b * 1e-3, 1 / 240, a + b / 240) == pytest.approx(a, abs=1e-15)


def test_accuracy_against_the_limit_in_percent_and_within_the_tolerances():
    travel, theta, power = 0.44, 0.28, 6.0e5
    # collective first order in h with slope -4 rad/s, power with -40e6 W/s: at 1/120 s -0.0333 rad (-7.6 % of the
    # travel) and -3.33e5 W (-56 %), at 1 ms -0.004 rad (-0.91 %) and -4e4 W (-6.7 %)
    trims = {h: {"theta_0_rad": theta - 4.0 * h, "shaft_power_w": power - 40e6 * h} for h in (1e-3, 1 / 240, 1 / 120)}
    limit, rows = accuracy(trims, travel)
    assert limit["theta_0_rad"] == pytest.approx(theta, abs=1e-14)
    assert limit["shaft_power_w"] == pytest.approx(power, rel=1e-12)
    assert rows[1e-3]["collective_error_pct_travel"] == pytest.approx(-100 * 0.004 / 0.44, rel=1e-9)
    assert rows[1e-3]["power_error_pct"] == pytest.approx(-100 * 4e4 / 6e5, rel=1e-9)
    assert rows[1e-3]["within_accuracy"]
    assert not rows[1 / 120]["within_accuracy"]  # both beyond: 7.6 % > 5 % of travel, 56 % > 10 %
    # 1/240 s: 3.8 % of travel (within 5 %) but power -28 % (beyond 10 %): power alone rules it out
    assert abs(rows[1 / 240]["collective_error_pct_travel"]) < 100 * TRIM_TRAVEL_TOLERANCE
    assert abs(rows[1 / 240]["power_error_pct"]) > 100 * POWER_TOLERANCE
    assert not rows[1 / 240]["within_accuracy"]


def _row(h, us, ok, col):
    return {"internal_step_s": h, "c_us_median": us, "within_accuracy": ok, "collective_error_pct_travel": col}


def test_choose_the_fastest_step_within_accuracy_else_the_most_accurate():
    rows = [_row(1e-3, 500.0, True, -0.8), _row(1 / 240, 150.0, True, -3.5), _row(1 / 120, 120.0, False, -6.2)]
    assert choose(rows)["internal_step_s"] == 1 / 240
    rows = [_row(1e-3, 500.0, False, -0.8), _row(1 / 120, 120.0, False, -6.2)]
    assert choose(rows)["internal_step_s"] == 1e-3


def test_collective_travel_is_jsbsims_gain_over_the_normalised_command():
    """The regular expression against JSBSim's own reading of the same property."""
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("ah1s")
    assert collective_travel_rad() == pytest.approx(2.0 * fdm["fcs/adj/collective-gain"], rel=1e-15)


@pytest.fixture(scope="module")
def small_rotor_fmu(fmu_build):
    """The AH-1S rotor FMU at (4, 2), no probes (a build of seconds; the trim does not depend on the truncation's
    size for this test's purpose)."""
    from rotor_inflow_fmu.generate import FmuSpec

    from inflow_core.rotor.load import find_rotor, load_rotor

    rotor = load_rotor(find_rotor("ah1s"))
    return fmu_build(FmuSpec(odd=4, even=2, step_s=1 / 240, rotor=rotor)), rotor


def test_hover_trim_carries_the_target_and_its_power_is_above_momentum_theorys(small_rotor_fmu, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    path, rotor = small_rotor_fmu
    target = hub_weight_n(rotor)
    trim = hover_trim(path, target)
    # a fresh instance at the trimmed collective: the same thrust and power (the trim's own evaluation, repeated)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path)), modelIdentifier="rotor_inflow")
    fmu.instantiate()
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([vr["theta_0"]], [trim["theta_0_rad"]])
    fz, power, rho = fmu.getFloat64([vr["hub_force_z"], vr["shaft_power"], vr["air_density"]])
    fmu.freeInstance()
    assert -fz == pytest.approx(target, rel=TRIM_THRUST_TOLERANCE)
    assert power == trim["shaft_power_w"]
    # momentum theory's ideal power T^1.5 / sqrt(2 rho A) [W] bounds it from below; a figure of merit in (0.5, 0.85),
    # the range of helicopter rotors in hover, catches a power in the wrong unit or sign
    ideal = target**1.5 / math.sqrt(2.0 * rho * math.pi * rotor.radius_m**2)
    assert 0.5 < ideal / power < 0.85


def _figures(with_rotor: bool) -> dict:
    f = {
        "machine": {"python": "3", "numpy": "2", "cpus": 2}, "case": "c", "inflow_step_c_us_median": 8.0,
        "inflow_step_c_us_p99": 9.0, "fmpy_step_us_median": 10.0, "fmpy_step_us_p99": 11.0,
        "numpy_step_us_median": 100.0, "numpy_step_us_p99": 120.0, "jsbsim_frame_us_median": 20.0,
        "jsbsim_frame_us_p99": 30.0, "instantiate_initialize_ms_median": 2.0, "precompute_ms": 100.0,
        "fmu_build_s": 3.0, "fmu_instance_bytes": 1024, "fmu_instance_bytes_with_wake_history": 2048,
        "flops_per_step": 1e5, "c_step_fraction_of_peak": 0.1, "machine_peak_gflops": 100.0, "peers": {},
        "exact_vs_finite_state": {"exact_point_us": 200.0, "finite_state_point_us": 0.1,
                                  "exact_over_finite_state": 2000.0, "finite_state_w_rms_pct": 1.5},
        "scaling": {"truncations": [], "step_cost_exponent_in_states": 0.7, "points": [],
                    "field_cost_exponent_in_points": 0.9},
    }  # fmt: skip
    if with_rotor:
        rows = [{"internal_step_s": h, "internal_steps_per_frame": n, "c_us_median": us, "c_us_p99": 2 * us,
                 "over_jsbsim_frame": us / 20.0, "collective_error_pct_travel": col, "power_error_pct": pw,
                 "within_accuracy": abs(col) <= 5 and abs(pw) <= 10}
                for h, n, us, col, pw in ((1e-3, 9, 560.0, -0.84, -5.0), (1 / 240, 2, 150.0, -3.5, -21.0),
                                          (1 / 120, 1, 130.0, -6.2, -37.0))]  # fmt: skip
        f.update({"rotor_case": "AH-1S", "rotor_steps": rows, "rotor_step_internal_s": 1e-3,
                  "rotor_step_c_us_median": 560.0,
                  "rotor_step_choice": "fastest within accuracy", "rotor_step_over_jsbsim_frame": 28.0,
                  "rotor_hover_limit": {"theta_0_rad": 0.272, "shaft_power_w": 6.05e5, "hub_thrust_n": 35358.0,
                                        "collective_travel_rad": 0.44},
                  "python_blade_rotor_step_us_median": 1800.0, "python_blade_rotor_step_us_p99": 3000.0,
                  "python_blade_rotor_over_jsbsim_frame": 90.0, "python_blade_rotor_over_rotor_step": 3.2})  # fmt: skip
    return f


def test_table_has_a_row_per_internal_step_the_bridges_marked_and_the_python_rotor():
    table = markdown(_figures(True))
    rows = [line for line in table.splitlines() if line.startswith("| rotor FMU doStep")]
    assert len(rows) == 3
    assert [r for r in rows if "(the bridge's)" in r] == [rows[0]]
    assert "| 560 | 1.12e+03 | µs |" in rows[0] and "28 JSBSim frames" in rows[0]
    assert "| Python blade elements of a 120 Hz frame | 1.8e+03 |" in table
    assert "rotor FMU frame ≤ 3 JSBSim frames: not met (28)" in table
    assert "rotor FMU frame 28," in table  # 560 µs over the JSBSim frame's 20 µs


def test_table_without_the_rotor_figures_has_no_rotor_rows():
    table = markdown(_figures(False))
    assert "rotor FMU doStep" not in table and "Rotor FMU:" not in table
