"""The rotor FMU's refresh interval of the inflow core (``rotor_tables.rotor_refresh_steps``,
``FmuSpec.refresh_steps``): an interval of time, not of steps, that divides a revolution of the initialisation's
march where it can; the inflow FMU keeps the core's STAGE_REFRESH (its spec, manifest and token unchanged); the
oracle at 1 ms (62 steps) against an LU every step."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rotor_inflow_fmu import rotor_reference
from rotor_inflow_fmu.generate import FmuSpec, render_config_h
from rotor_inflow_fmu.rotor_reference import ReferenceRotorFmu
from rotor_inflow_fmu.rotor_tables import ROTOR_REFRESH_S, rotor_refresh_steps

from inflow_core.errors import InflowConfigError
from inflow_core.rotor.load import find_rotor, load_rotor
from inflow_core.stepper import STAGE_REFRESH

AH1S_SPEED = 324.0 * math.pi / 30.0  # [rad/s] the AH-1S's nominal 324 rpm


@pytest.mark.parametrize(("step_s", "want"), [(1e-3, 62), (1 / 240, 15), (1 / 120, 8), (1 / 60, 8), (2e-3, 31)])
def test_the_interval_is_a_time_and_divides_the_marchs_revolution_where_it_can(step_s, want):
    """The AH-1S at the bridge's internal steps: at most ROTOR_REFRESH_S (66.7 ms) of them, the largest divisor of
    a revolution's ceil(T / h) steps (186 at 1 ms: 62 = 186 / 3; 45 at 1/240 s: 15; 93 at 2 ms: 31); 1/120 s has
    23 steps a revolution, no divisor in [8, 8], so STAGE_REFRESH itself, and so has any longer step."""
    got = rotor_refresh_steps(step_s, AH1S_SPEED)
    assert got == want
    revolution = math.ceil(2 * math.pi / AH1S_SPEED / step_s - 1e-9)
    assert STAGE_REFRESH <= got and (got * step_s <= ROTOR_REFRESH_S + 1e-12 or got == STAGE_REFRESH)
    assert revolution % got == 0 or got == max(STAGE_REFRESH, math.floor(ROTOR_REFRESH_S / step_s + 1e-9))


@pytest.mark.parametrize("steps_per_rev", [40, 80, 160])
@pytest.mark.parametrize("rpm", [324.0, 2113.0])
def test_a_whole_number_of_steps_a_revolution_gets_an_interval_that_divides_it(rpm, steps_per_rev):
    """jsbsim_bridge.validate_rotor marches whole revolutions of steps_per_rev (a multiple of 8) equal steps at the
    rotor's nominal speed and needs the schedule to repeat every revolution: the interval divides steps_per_rev."""
    omega = rpm * math.pi / 30.0
    got = rotor_refresh_steps(2 * math.pi / omega / steps_per_rev, omega)
    assert steps_per_rev % got == 0 and got >= STAGE_REFRESH


@pytest.mark.parametrize("bad", [(0.0, AH1S_SPEED), (1e-3, 0.0), (math.nan, AH1S_SPEED), (1e-3, math.inf)])
def test_bad_steps_or_speeds_are_refused(bad):
    with pytest.raises(InflowConfigError, match="must be finite and > 0"):
        rotor_refresh_steps(*bad)


def test_the_spec_takes_the_rule_for_a_rotor_and_leaves_the_inflow_fmu_as_it_was():
    rotor = load_rotor(find_rotor("ah1s"))
    spec = FmuSpec(odd=4, even=2, step_s=1e-3, rotor=rotor)
    assert spec.refresh_steps == 62 and spec.manifest()["refresh_steps"] == 62
    config = render_config_h(spec)
    assert "#define STAGE_REFRESH 62" in config and "#define CONSISTENCY_REFRESH 62" in config
    assert FmuSpec(odd=4, even=2, step_s=1e-3, rotor=rotor, refresh_steps=8).token() != spec.token()
    inflow = FmuSpec(odd=4, even=2, step_s=1e-3)
    assert inflow.refresh_steps is None and "refresh_steps" not in inflow.manifest()
    assert f"#define STAGE_REFRESH {STAGE_REFRESH}" in render_config_h(inflow)
    with pytest.raises(InflowConfigError, match="refresh_steps must be a whole number of steps >= 1, got 0"):
        FmuSpec(odd=4, even=2, rotor=rotor, refresh_steps=0)


def _oracle(refresh: dict, duration_s: float) -> np.ndarray:
    """The oracle at (12, 8), the AH-1S, 1 ms internal steps, 120 Hz: λ_0, λ_1c, λ_1s, λ_m, the hub thrust and the
    shaft power at each frame over the manoeuvre of test_fmu_rotor (collective, cyclic, rotor speed, to μ = 0.15
    with a sideslip and a descent, hub rates and a varying load factor)."""
    from test_fmu_rotor import manoeuvre

    rotor = load_rotor(find_rotor("ah1s"))
    ref = ReferenceRotorFmu(FmuSpec(odd=12, even=8, step_s=1e-3, rotor=rotor, **refresh))
    ref.inputs.update(manoeuvre(0.0, rotor))
    ref.initialize()
    rows = []
    for k in range(round(duration_s * 120)):
        ref.inputs.update(manoeuvre(k / 120, rotor))
        ref.do_step(1 / 120)
        o = ref.outputs()
        rows.append([o[n] for n in ("lambda_0", "lambda_1c", "lambda_1s", "mean_inflow", "hub_force_z",
                                    "shaft_power")])  # fmt: skip
    return np.array(rows)


def test_the_oracle_at_1_ms_stays_near_an_lu_every_step(monkeypatch):
    """0.4 s of the manoeuvre at 1 ms with the rule (62 steps) against an LU and a mean-inflow row every step: the
    λ's within 1e-3 of λ_0's peak, the thrust and power within 6e-4 of theirs (measured 3.3e-4, 1.8e-4, 1.5e-4, and
    2.2e-4, 1.1e-4, 5.5e-5 refreshing every 8 steps: the refinement's O(ε²), ε the coefficients' change since the
    refresh, bounded by ROTOR_STAGE_MAX_CHANGE; the tolerances allow 3×, far below the coupling's own first-order
    error at 1 ms, bench.rotor_bench)."""
    monkeypatch.setattr(rotor_reference, "TRIM_REVOLUTIONS", 2)
    got = _oracle({}, 0.4)
    want = _oracle({"stage_max_change": 0.0, "refresh_steps": 1}, 0.4)
    d = np.max(np.abs(got - want), axis=0)
    peak = np.max(np.abs(want), axis=0)
    assert np.max(d[:4]) <= 1e-3 * peak[0], d[:4] / peak[0]
    assert np.all(d[4:] <= 6e-4 * peak[4:]), d[4:] / peak[4:]
