"""Below the disk by the adjoint theorem (THEORY 5.1), frequency domain and steady, against the exact solution."""

import math

import numpy as np
import pytest

from inflow_core.errors import InflowConfigError
from inflow_core.exact import exact_velocity
from inflow_core.loading import Loading
from inflow_core.model import FiniteStateModel
from inflow_core.spheroidal import Mode
from inflow_core.wake import WakeMap

MODEL = FiniteStateModel(12, 8)
_MAPS: dict[float, WakeMap] = {}


def _wake_map(chi, pts):
    if chi not in _MAPS:  # the maps cost seconds to precompute; the loadings and frequencies share them
        _MAPS[chi] = WakeMap(MODEL, pts, chi)
    return _MAPS[chi]


def wake_points(skew_rad, r_max=0.85):
    """Points at z = 0.1 … 1.5 below the disk whose upstream stream line crosses the disk at r <= r_max."""
    pts = []
    for z in (0.1, 0.25, 0.5, 1.0, 1.5):
        for x0 in np.linspace(-r_max, r_max, 18):
            for y0 in (0.0, 0.4):
                if x0 * x0 + y0 * y0 <= r_max**2:
                    pts.append((x0 - z * math.tan(skew_rad), y0, z))  # the stream line is shifted downstream
    return np.array(pts)


@pytest.mark.parametrize("skew_deg", [0, 30, 60])
@pytest.mark.parametrize("omega", [0.0, 1.0])
@pytest.mark.parametrize("loading", [Loading.elliptic(), Loading({Mode(1, 2): 1.0})], ids=["elliptic", "(1,2)"])
def test_inside_the_wake_within_eight_percent(skew_deg, omega, loading):
    """Issue target: RMS error <= 8 % of the peak for all three components (measured: <= 4 %, u at 60°, ω = 1)."""
    chi = math.radians(skew_deg)
    pts = wake_points(chi)
    fs = _wake_map(chi, pts).velocity(*MODEL.tau_from_loading(loading), omega)
    ex = exact_velocity(pts, loading, chi, omega).velocity
    rms = np.sqrt(np.mean(np.abs(fs - ex) ** 2, axis=0)) / np.max(np.abs(ex))
    assert np.all(rms <= 0.08), rms


def test_far_wake_doubles_the_disk_inflow_in_axial_flow():
    """χ = 0, steady elliptic loading: on the axis far below the disk λ → 2√3 (THEORY 6: Φ̃ plus the jump)."""
    pts = np.array([[0.0, 0.0, 6.0]])
    w = WakeMap(MODEL, pts, 0.0).velocity(*MODEL.tau_from_loading(Loading.elliptic()))[0, 2]
    # closed form on the axis; (12, 8) truncation error at the disk centre (NH, b) and above (MD, d): 0.2 %
    assert w == pytest.approx(math.sqrt(3) * (1 + 6.0 * math.atan(1 / 6.0)), rel=5e-3)


def test_wake_points_must_be_below_the_disk():
    with pytest.raises(InflowConfigError, match="below the disk"):
        WakeMap(FiniteStateModel(4, 2), np.array([[0.0, 0.0, -0.5]]), 0.3)
    with pytest.raises(InflowConfigError, match="0 <= χ < 90°"):
        WakeMap(FiniteStateModel(4, 2), np.array([[0.0, 0.0, 0.5]]), math.pi / 2)


def test_step_response_below_the_disk_arrives_with_the_convection_delay():
    """Linear mode, χ = 30°, elliptic loading switched on at t = 0 (from rest), dt = 0.02, (12, 8).

    Against the exact time-domain convolution (the stream line truncated at the convected distance t): once the
    stream line from a probe has convected past the disk (t >= s + 0.3, s = z/cos χ its delay) every component is
    within 3 % of the peak, measured 2.3 %.  The delayed terms switch on at t = s: the inflow rises by more than
    40 % of its final value within ±2 steps of the delay, after staying flat (< 5 %) over the 4 steps before.
    (Before t = s the quasi-steady adjoint has no pre-arrival response: the exact one grows along the stream line
    below the disk — reported, not asserted.)
    """
    from inflow_core.exact import exact_step_response
    from inflow_core.stepper import FixedStepCore
    from inflow_core.wake import WakeHistory

    chi, dt = math.radians(30), 0.02
    t_ = math.tan(chi)
    pts = np.array([[-t_, 0, 1.0], [0.3 - 0.5 * t_, 0.2, 0.5], [-0.5 - 1.5 * t_, 0, 1.5]])
    hist = WakeHistory(MODEL, pts, chi, dt)
    core = FixedStepCore(MODEL, dt, mode="linear", skew_rad=chi)
    tau = MODEL.tau_from_loading(Loading.elliptic())
    series = {}
    for k in range(1, int(4.0 / dt) + 1):
        st = core.step(*tau)
        series[k] = hist.push(st.alpha_c, st.alpha_s, *tau)
    peak = 0.0
    for k in range(25, int(4.0 / dt) + 1, 25):
        t = k * dt
        ex = exact_step_response(pts, Loading.elliptic(), chi, t)
        peak = max(peak, np.max(np.abs(ex)))
        ready = t >= hist.wake.s + 0.3
        if np.any(ready):
            assert np.max(np.abs(series[k][ready] - ex[ready])) <= 0.03 * 3.2  # 3.2: the steady peak of w
    for i, s in enumerate(hist.wake.s):
        k = int(round(s / dt))
        final = series[int(4.0 / dt)][i, 2]
        assert series[k + 2][i, 2] - series[k - 2][i, 2] > 0.4 * final
        assert abs(series[k - 2][i, 2] - series[k - 6][i, 2]) < 0.05 * final
