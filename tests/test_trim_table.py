"""``rotor-inflow trim-table`` (jsbsim_bridge.trim_table): the differences in % of travel and of power, the criteria,
the tables, and a two-speed sweep of all three trims (FGRotor, FGRotor at e = 0, the rotor FMU) converging within
issue 18's bounds, each speed started from the one before."""

import numpy as np
import pytest

from jsbsim_bridge import trim_table as tt


def _row(collective, longitudinal, lateral, pedal, power_hp, theta=0.0, phi=0.0, iterations=3):
    return {"controls": {"collective": collective, "longitudinal": longitudinal, "lateral": lateral, "pedal": pedal},
            "power_hp": power_hp, "theta_deg": theta, "phi_deg": phi, "iterations": iterations}  # fmt: skip


def test_the_differences_are_in_percent_of_each_control_s_travel_and_of_fgrotor_s_power():
    """Collective travel 1, cyclic and pedal 2 (trim_table.TRAVEL); power relative to FGRotor's; met only when the
    three controls are within ±5 % and the power within ±10 %."""
    fg = _row(0.40, 0.04, 0.06, 0.04, 440.0)
    d = tt.compare(fg, _row(0.43, 0.10, 0.02, 0.00, 480.0))
    assert d["collective"] == pytest.approx(3.0) and d["longitudinal"] == pytest.approx(3.0)
    assert d["lateral"] == pytest.approx(-2.0) and d["pedal"] == pytest.approx(-2.0)
    assert d["power"] == pytest.approx(100.0 * 40.0 / 440.0) and d["met"]
    assert not tt.compare(fg, _row(0.46, 0.04, 0.06, 0.04, 440.0))["met"]  # collective +6 % of travel
    assert not tt.compare(fg, _row(0.40, 0.04, 0.06, 0.04, 390.0))["met"]  # power −11.4 %
    assert tt.compare(fg, _row(0.40, 0.04, 0.06, 0.9, 440.0))["met"]  # the pedal is reported, not a criterion


def test_the_tables_carry_each_speed_and_the_verdict(tmp_path):
    fg = _row(0.40, 0.04, 0.06, 0.04, 440.0)
    fmu = {**_row(0.46, 0.04, 0.06, 0.04, 440.0), "cyclic": {"lag_1c_deg": 90.9, "lag_1s_deg": 91.2}}
    rows = [{"speed_kt": 0.0, "fgrotor": fg, "fgrotor_e0": fg, "fmu": fmu, "difference": tt.compare(fg, fmu),
             "difference_e0": tt.compare(fg, fmu)}]  # fmt: skip
    text = tt.markdown(rows)
    assert "| 0 | 0.400 / 0.460 (+6.0 %)" in text and "**no**" in text and "90.9 / 91.2" in text
    failed = {"rotor": "fmu", "speed_kt": 80.0, "failed": "no trim at 80 kt"}
    assert tt.compare(fg, failed) is None  # a failed trim is a row of its own, not a number
    rows.append({"speed_kt": 80.0, "fgrotor": fg, "fgrotor_e0": fg, "fmu": failed, "difference": None,
                 "difference_e0": None})  # fmt: skip
    assert "| 80 | no trim (the rotor FMU) |" in tt.markdown(rows)
    doc = tmp_path / "bridge.md"
    doc.write_text(f"a\n{tt.BEGIN}\nold\n{tt.END}\nb\n")
    tt.write_doc(doc, text)
    assert doc.read_text() == f"a\n{tt.BEGIN}\n{text}\n{tt.END}\nb\n"


@pytest.mark.slow
def test_a_sweep_trims_every_rotor_within_six_iterations(tmp_path, fmu_build):
    """0 and 20 kt at (4, 2): each of the three trims converges to body accelerations below 0.01 ft/s² and
    0.001 rad/s² (trim.ANGULAR_ARM_FT = 20 ft) in at most 6 Newton iterations (issue 18 §3), 20 kt from 0 kt's."""
    from jsbsim_bridge.aircraft import rotor_geometry
    from jsbsim_bridge.coupling import fmu_spec
    from jsbsim_bridge.rotor_fmu import rotor_description, rotor_fmu_spec
    from jsbsim_bridge.rotor_fmu_kind import ROTOR_STEP_S
    from jsbsim_bridge.sim import fmu_step_s

    geom = rotor_geometry()
    cache = tmp_path / "fmu"
    cache.mkdir()
    for spec in (fmu_spec(geom, odd=4, even=2, step_s=fmu_step_s(120)),
                 rotor_fmu_spec(geom, rotor_description(), 4, 2, ROTOR_STEP_S)):  # fmt: skip
        (cache / f"rotor_inflow_{spec.token().strip('{}')}.fmu").symlink_to(fmu_build(spec))
    rows = tt.trim_table((0.0, 20.0), odd=4, even=2, fmu_cache=cache)
    for row in rows:
        for kind in ("fgrotor", "fgrotor_e0", "fmu"):
            r = np.array(row[kind]["residual"])
            assert row[kind]["iterations"] <= 6, (row["speed_kt"], kind, row[kind])
            assert np.max(np.abs(r[:3])) < 0.01 and np.max(np.abs(r[3:])) / 20.0 < 0.001, (kind, r)
    assert rows[1]["fmu"]["speed_kt"] == 20.0 and "cyclic" in rows[1]["fmu"]
