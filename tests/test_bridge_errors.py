"""The bridge's errors reach the user as one message and exit code 2, and its progress reports go to stderr only.

Every error the bridge raises on purpose is an InflowError (TrimError and AircraftError as InflowRuntimeError, which is
still a RuntimeError); a failure before the first frame writes no frames.csv.  The runs here use the identity
coupling (FGRotor's own inflow, no FMU build) and fail before or at the trim, so each takes seconds.
"""

from __future__ import annotations

import pytest

import jsbsim_bridge.aircraft as aircraft
import jsbsim_bridge.trim as trim_module
from inflow_core.cli import main
from inflow_core.errors import InflowConfigError, InflowError, InflowRuntimeError
from inflow_core.progress import progress
from jsbsim_bridge.aircraft import AircraftError
from jsbsim_bridge.budget import BudgetMiss, BudgetMonitor
from jsbsim_bridge.trim import TrimError


def _sim(tmp_path, *extra: str) -> int:
    return main(["sim", "hover", "--coupling", "identity", "--duration", "0.5", "--out", str(tmp_path / "out"),
                 *extra])  # fmt: skip


def _one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err  # one message, no traceback
    assert lines[0].startswith("rotor-inflow sim: error: "), lines[0]
    return lines[0]


def test_bridge_errors_are_in_the_project_hierarchy():
    for cls in (TrimError, AircraftError, BudgetMiss):
        assert issubclass(cls, InflowRuntimeError) and issubclass(cls, InflowError)
        assert issubclass(cls, RuntimeError)  # what callers catching RuntimeError relied on
    with pytest.raises(InflowConfigError, match="budget_us = -1"):
        BudgetMonitor(-1.0)


def test_a_trim_that_does_not_converge_is_one_message_and_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(trim_module, "MAX_ITERATIONS", 0)  # the start point's residual is far above the tolerance
    assert _sim(tmp_path) == 2
    line = _one_line_error(capsys)
    assert "no trim at 0 kt, 500 ft after 0 Newton iterations" in line
    assert not (tmp_path / "out" / "frames.csv").exists()  # nothing flown, nothing written


def test_a_missing_aircraft_is_one_message_and_exit_2(tmp_path, monkeypatch, capsys):
    nowhere = tmp_path / "no_jsbsim_here"
    monkeypatch.setattr(aircraft, "stock_dir", lambda: nowhere)
    assert _sim(tmp_path) == 2
    line = _one_line_error(capsys)
    assert str(nowhere / "ah1s.xml") in line and "No such file" in line


def test_an_aircraft_without_what_the_bridge_edits_is_one_message(tmp_path, monkeypatch, capsys):
    stock = tmp_path / "ah1s"
    stock.mkdir()
    (stock / "ah1s.xml").write_text("<fdm_config name='ah1s'></fdm_config>\n")
    monkeypatch.setattr(aircraft, "stock_dir", lambda: stock)
    assert _sim(tmp_path) == 2
    assert "has no main-rotor thruster ah1s_rotor" in _one_line_error(capsys)


@pytest.mark.parametrize(("extra", "message"), [
    (("--flightgear", "localhost"), "invalid address 'localhost': no ':' before the port"),
    (("--budget-us", "-5"), "budget_us = -5.0: allowed a finite number > 0"),
    (("--duration", "inf"), "--duration inf: allowed a finite number > 0"),
])  # fmt: skip
def test_bad_options_are_one_message_and_exit_2(tmp_path, capsys, extra, message):
    assert main(["sim", "hover", "--coupling", "identity", "--out", str(tmp_path / "out"), *extra]) == 2
    assert message in _one_line_error(capsys)


# ---- progress (inflow_core.progress) ----


def test_progress_is_shown_when_enabled_and_silent_otherwise(capsys):
    with progress(3, "work", enabled=True) as bar:
        bar.update(3)
        bar.set_postfix(step="first", misses=0)  # drawn at once
    err = capsys.readouterr()
    assert "work" in err.err and "step=first, misses=0" in err.err  # the caller's order, not sorted
    assert err.out == ""  # stdout stays the command's result
    for enabled in (False, None):  # None: only on a terminal, and pytest's stderr is none
        with progress(3, "work", enabled=enabled) as bar:
            assert not bar.enabled
            bar.set_postfix(step="first")
            bar.update(3)
        assert capsys.readouterr().err == ""
    with pytest.raises(TypeError, match="enabled = 'yes'"):
        progress(3, "work", enabled="yes")


def test_quiet_turns_the_progress_of_sim_off(tmp_path, monkeypatch):
    import jsbsim_bridge.sim as sim

    seen = []

    def fake_run(scenario, opts):
        seen.append(opts.progress)
        raise InflowRuntimeError("stop here")

    monkeypatch.setattr(sim, "run", fake_run)
    assert _sim(tmp_path, "--quiet") == 2
    assert _sim(tmp_path) == 2
    assert seen == [False, None]  # --quiet: never; without it: when stderr is a terminal


def test_the_flight_reports_progress_on_stderr_when_enabled(tmp_path, capsys):
    from jsbsim_bridge.scenario import find_scenario, load_scenario
    from jsbsim_bridge.sim import RunOptions, run

    summary = run(load_scenario(find_scenario("hover")),
                  RunOptions(out=tmp_path, mode="identity", duration_s=1.0, progress=True))  # fmt: skip
    assert summary["exit_reason"] == "completed"
    err = capsys.readouterr()
    assert "trim: " in err.err and "residual=" in err.err  # the trim's iterations
    # a simulated second's report (misses: a loaded machine can overrun the 500 µs budget even with identity)
    assert "flight hover" in err.err and "t=1 s" in err.err and "misses=" in err.err
    assert "ft" in err.err and "kt" in err.err
    assert err.out == ""


def test_the_trim_s_newton_steps_stay_inside_the_controls_travel(monkeypatch):
    """A control that saturates (the FCS clips stick plus trim to its travel) has a zero Jacobian column beyond it:
    an unprojected Newton step that lands there never comes back (a trim-table run reached a lateral trim of −1e5).
    Here the roll residual answers the lateral trim command only inside [−1, 1], as tanh(4 (δ + 0.5)): the first
    Newton step from 0 asks for δ = −3.4 (the tanh's flank); projected onto the travel, the iterations converge to
    the root at −0.5 and never evaluate a point outside the bounds."""
    import numpy as np

    from jsbsim_bridge import trim as trim_mod

    seen = []

    def fake_residual(fdm, coupling, x, ic):
        seen.append(np.array(x, dtype=float))
        lat = float(np.clip(x[2], -1.0, 1.0))
        r = np.array(x, dtype=float) - np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0])
        r[2] = np.tanh(4.0 * (lat + 0.5))  # steep at the root, flat far from it
        return r

    monkeypatch.setattr(trim_mod, "residual", fake_residual)
    result = trim_mod.trim(None, None, 500.0, 60.0, show_progress=False)
    assert abs(result.controls[2] + 0.5) < 1e-2 and abs(result.controls[0] - 0.4) < 1e-2
    xs = np.array(seen)
    assert np.all(xs >= trim_mod.TRIM_LOWER - 1e-12) and np.all(xs <= trim_mod.TRIM_UPPER + 1e-12)
