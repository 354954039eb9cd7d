"""The blade-element rotor and the Elliott et al. (1988) validation [E88] (jsbsim_bridge.blade_element, validate)."""

import math
from pathlib import Path

import numpy as np
import pytest

from inflow_core.errors import InflowConfigError
from inflow_core.model import FiniteStateModel
from jsbsim_bridge.blade_element import BladeElementRotor, Operating, RotorGeometryBE, airfoil, solve
from jsbsim_bridge.validate import load_case, run_case

CASES = Path(__file__).resolve().parents[1] / "scenarios" / "elliott"


def test_airfoil_is_odd_in_lift_and_even_in_drag():
    a = np.radians(np.linspace(-179, 179, 359))
    cl, cd = airfoil(a)
    assert np.allclose(cl, -airfoil(-a)[0]) and np.allclose(cd, airfoil(-a)[1])
    assert airfoil(np.array([math.radians(5.0)]))[0][0] == pytest.approx(2 * math.pi * math.radians(5.0))
    assert np.all(cd > 0)


def test_trim_reaches_the_thrust_and_zero_hub_moments_and_uniform_inflow_is_momentum_theory():
    geom = RotorGeometryBE(4, 0.0767, math.radians(-8.0), 0.75)
    op = Operating(mu=0.15, lambda_f=0.0078, ct=0.0064)
    rotor = BladeElementRotor(geom, 20, 36)
    res = solve(rotor, None, op, [0.15, 0.0, 0.0])
    assert np.max(np.abs(res["residual"])) < 1e-9
    lam = float(res["lambda_i"].flat[0])
    v_t = math.hypot(op.mu, op.lambda_f + lam)
    ct = rotor.thrust_coefficient(rotor.loads(res["controls"], res["lambda_i"], op))
    assert lam * v_t == pytest.approx(ct / 2, rel=1e-8)  # λ V_T = C_T/2 at the fixed point (inner tolerance 1e-10)
    assert ct == pytest.approx(op.ct, abs=1e-9)  # the trim's tolerance


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_finite_state_inflow_beats_uniform_and_three_state_against_the_measurement(case):
    """The issue's target at both advance ratios.  Measured RMS errors, case 1 (μ = 0.15): uniform 0.0221, 3-state
    0.0169, (4, 2) 0.0090 (the measurement's own std: 0.008).  Case 2 (μ = 0.23): uniform 0.0160, 3-state 0.0115,
    (4, 2) 0.0111 (std 0.015).  The higher truncations are further from the measurement at μ = 0.23 (README)."""
    result = run_case(load_case(CASES / f"{case}.toml"), truncations=((4, 2),), check=(case == "case1"))
    m = result["models"]
    fs = m["finite-state (4,2)"]["rms_error"]
    assert fs < m["3-state"]["rms_error"] and fs < m["uniform"]["rms_error"], m
    for v in m.values():
        assert v["trim_residual"] < 1e-9
    if case == "case1":  # radial and azimuth steps halved (80 × 144 → 160 × 288): measured 4.4e-4 and 0.2 %
        d = result["discretisation"]
        assert d["max_change_of_inflow"] < 1e-3  # 2 % of the peak inflow (0.05)
        assert abs(d["rms_error"][1] - d["rms_error"][0]) < 0.01 * d["rms_error"][0]


def test_bad_case_files_are_refused(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[rotor]\nblades = 4\n")
    with pytest.raises(InflowConfigError, match=r"\[rotor\] missing"):
        load_case(bad)
    text = (CASES / "case1.toml").read_text().replace("rpm = 2113.0", 'rpm = "fast"')
    bad.write_text(text.replace('csv = "data/', f'csv = "{CASES}/data/'))
    with pytest.raises(InflowConfigError, match="rotor.rpm"):
        load_case(bad)


def test_finite_model_used_by_the_validation_has_the_three_state_special_case():
    m = FiniteStateModel(1, None)
    assert m.cos.states == [(0, 1), (1, 2)] and m.sin.states == [(1, 2)]
