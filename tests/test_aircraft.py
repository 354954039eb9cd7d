"""The derived AH-1S (jsbsim_bridge.aircraft): it reads the bridge's properties, and identity coupling (FGRotor's
own downwash written back one frame late) reproduces the stock aircraft."""

import jsbsim
import pytest

from jsbsim_bridge.aircraft import BRIDGE_PROPERTIES, DERIVED, STOCK, derive, rotor_geometry

DT = 1.0 / 120.0
IDENTITY = (("propulsion/engine/theta-downwash-rad", "bridge/theta-downwash-rad"),
            ("propulsion/engine/phi-downwash-rad", "bridge/phi-downwash-rad"),
            ("propulsion/engine/vi-fps", "bridge/vi-fps"),
            ("propulsion/engine/theta-downwash-rad", "bridge/theta-downwash-wing-rad"),
            ("propulsion/engine/phi-downwash-rad", "bridge/phi-downwash-wing-rad"),
            ("propulsion/engine/vi-fps", "bridge/vi-wing-fps"),
            ("aero/beta-rad", "bridge/beta-fin-rad"), ("aero/qbar-psf", "bridge/qbar-fin-psf"))  # fmt: skip


@pytest.fixture(scope="module")
def roots(tmp_path_factory):
    return {fixed: derive(tmp_path_factory.mktemp(f"ac{int(fixed)}"), fixed_rpm=fixed) for fixed in (False, True)}


def _fdm(model, aircraft_path=None, speed_fps=100.0):
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    if aircraft_path is not None:
        fdm.set_aircraft_path(str(aircraft_path / "aircraft"))
    fdm.set_dt(DT)  # before load_model
    fdm.load_model(model)
    fdm["ic/h-sl-ft"] = 1000.0
    fdm["ic/u-fps"] = speed_fps
    fdm.run_ic()
    return fdm


def test_geometry_comes_from_the_installed_files():
    g = rotor_geometry()
    assert g.hub_in == (176.0, 0.0, 153.0) and g.shaft_pitch_deg == 90.0
    assert g.radius_ft == 22.0 and g.nominal_rpm == 324.0
    assert g.htail_in[0] > g.hub_in[0]  # the tail lies aft (structural x aft)


def test_derived_aircraft_reads_the_bridge_properties(roots):
    fdm = _fdm(DERIVED, roots[False])
    for p in BRIDGE_PROPERTIES:
        assert fdm.get_property_value(p) == 0.0  # declared (a misspelt name would read as a new node)
    fdm["bridge/theta-downwash-rad"] = 0.3
    fdm["bridge/phi-downwash-rad"] = -0.1
    for _ in range(120):  # 1 s: ten time constants of the lag filter (c1 = 10 /s)
        fdm.run()
    assert fdm["aero/theta-downwash-delayed-rad"] == pytest.approx(0.3, abs=1e-3)
    assert fdm["aero/phi-downwash-delayed-rad"] == pytest.approx(-0.1, abs=1e-3)
    assert fdm["propulsion/engine/theta-downwash-rad"] != pytest.approx(0.3, abs=1e-2)  # FGRotor's no longer used


def test_external_force_reaches_the_body(roots):
    fdm = _fdm(DERIVED, roots[False])
    fdm["bridge/force-z-lbs"] = 500.0
    fdm["bridge/moment-m-lbsft"] = 200.0
    fdm.run()
    assert fdm["forces/fbz-external-lbs"] == pytest.approx(500.0)
    # the force acts at the tail, aft of the CG: its moment adds to the pure moment
    assert abs(fdm["moments/m-external-lbsft"]) > 200.0


def test_fixed_rpm_variant_holds_the_dictated_speed(roots):
    fdm = _fdm(DERIVED, roots[True])
    g = rotor_geometry()
    fdm["propulsion/engine/x-rpm-dict"] = g.nominal_rpm * g.gear_ratio  # engine rpm: the rotor turns 1/gear
    for _ in range(240):
        fdm.run()
    assert fdm["propulsion/engine/rotor-rpm"] == pytest.approx(g.nominal_rpm, rel=1e-3)


def _fly(fdm, seconds, feed=None):
    for _ in range(int(round(seconds / DT))):
        if feed is not None:
            feed(fdm)
        fdm.run()
    return [fdm[k] for k in ("position/h-sl-ft", "attitude/theta-rad", "attitude/phi-rad", "velocities/u-fps")]


def test_identity_coupling_reproduces_the_stock_aircraft(roots):
    """5 s of free flight from 100 ft/s (untrimmed: the stock aircraft pitches down by 0.9 rad and sinks 330 ft).

    FGRotor's own downwash is fed back one frame late (the bridge's stated delay).  Measured: 0.46 ft, 3.2e-4 rad
    (pitch), 1.8e-3 rad (roll), 0.2 ft/s.  Bounds about twice that: 1 ft, 0.004 rad, 0.5 ft/s.  The same run with
    the downwash angle offset by 0.5 rad moves the trajectory by 3.6 ft and 0.037 rad (the test below), so this
    one can fail."""
    stock = _fly(_fdm(STOCK), 5.0)

    def identity(fdm):
        for src, dst in IDENTITY:
            fdm[dst] = fdm[src]

    coupled = _fly(_fdm(DERIVED, roots[False]), 5.0, identity)
    assert abs(coupled[0] - stock[0]) < 1.0
    assert abs(coupled[1] - stock[1]) < 0.004 and abs(coupled[2] - stock[2]) < 0.004
    assert abs(coupled[3] - stock[3]) < 0.5


def test_injected_downwash_changes_the_flight(roots):
    """A 0.5 rad change of the downwash angle the wing and tail see: measured 3.6 ft and 0.037 rad after 5 s."""
    stock = _fly(_fdm(STOCK), 5.0)

    def offset(fdm):
        for wing in ("", "-wing"):
            fdm[f"bridge/theta-downwash{wing}-rad"] = fdm["propulsion/engine/theta-downwash-rad"] + 0.5
            fdm[f"bridge/phi-downwash{wing}-rad"] = fdm["propulsion/engine/phi-downwash-rad"]
        fdm["bridge/vi-fps"] = fdm["bridge/vi-wing-fps"] = fdm["propulsion/engine/vi-fps"]
        fdm["bridge/beta-fin-rad"], fdm["bridge/qbar-fin-psf"] = fdm["aero/beta-rad"], fdm["aero/qbar-psf"]

    changed = _fly(_fdm(DERIVED, roots[False]), 5.0, offset)
    assert abs(changed[0] - stock[0]) > 2.0 and abs(changed[1] - stock[1]) > 0.02


def _installed_table(function_name):
    """(x, y) of a 1-D <tableData> of the installed ah1s (read at test time: JSBSim's files are not committed)."""
    import re

    from jsbsim_bridge.aircraft import stock_dir

    xml = (stock_dir() / f"{STOCK}.xml").read_text()
    block = re.search(rf'<function name="{re.escape(function_name)}">.*?<tableData>(.*?)</tableData>', xml, re.S)
    rows = [list(map(float, line.split())) for line in block.group(1).strip().splitlines()]
    return [r[0] for r in rows], [r[1] for r in rows]


@pytest.mark.parametrize(("theta_dw", "vi_fps"), [(0.05, 30.0), (0.4, 30.0), (0.05, 60.0), (-0.3, 45.0)])
def test_injected_wake_changes_the_tail_moment_as_the_tables_predict(roots, theta_dw, vi_fps):
    """The bridge's downwash angle and speed at the tail give the horizontal tail's downwash pitching moment of the
    aircraft's own tables: M = −q̄_dw S_h l_h CL_ht_dw(α), q̄_dw = ½ρ(v_i + V_t)², α = −π/2 − θ_dw + i_ht
    (aero/moment/Ma_ht_dw; CLa_ht_dw read from the installed file and interpolated here).  To rounding."""
    import numpy as np

    fdm = _fdm(DERIVED, roots[True], speed_fps=20.0)
    g = rotor_geometry()
    fdm["propulsion/engine/x-rpm-dict"] = g.nominal_rpm * g.gear_ratio
    fdm["bridge/theta-downwash-rad"] = theta_dw
    fdm["bridge/vi-fps"] = vi_fps
    fdm.suspend_integration()
    for _ in range(240):  # the downwash-delay lag (c1 = 10 /s) settles; the state stays put
        fdm.run()
    fdm.resume_integration()
    theta = fdm["aero/theta-downwash-delayed-rad"]
    assert theta == pytest.approx(theta_dw, abs=1e-9)
    raw = -1.570796 - theta + fdm["fcs/var-incidence-ht-rad"]
    alpha = 2.0 * np.arctan(np.tan(0.5 * raw))
    xs, ys = _installed_table("aero/coefficient/CLa_ht_dw")
    cl = np.interp(alpha, xs, ys) * fdm["aero/downwash-window-ht-value"] * np.cos(fdm["aero/beta-rad"]) ** 2
    qbar = 0.5 * fdm["atmosphere/rho-slugs_ft3"] * (vi_fps + fdm["velocities/vt-fps"]) ** 2
    predicted = -qbar * fdm["metrics/Sh-sqft"] * fdm["metrics/lh-ft"] * cl
    assert fdm["aero/downwash-qbar-psf"] == pytest.approx(qbar, rel=1e-12)
    assert fdm["aero/moment/Ma_ht_dw"] == pytest.approx(predicted, rel=1e-9, abs=1e-9)


def test_the_wing_has_its_own_downwash_channel_as_its_tables_predict(roots):
    """The wing's downwash (bridge/*-wing-*) drives the wing's lift by its own tables — cos(α_dw − α) q̄_dw,wing S_w
    CL_wing_dw(α_dw,w + i_w) (aero/force/Lc_La_wing_dw) — and leaves the tail's moment alone."""
    import numpy as np

    fdm = _fdm(DERIVED, roots[True], speed_fps=20.0)
    g = rotor_geometry()
    fdm["propulsion/engine/x-rpm-dict"] = g.nominal_rpm * g.gear_ratio
    for k, v in (("theta-downwash-rad", 0.05), ("vi-fps", 30.0), ("theta-downwash-wing-rad", 0.3),
                 ("vi-wing-fps", 50.0)):  # fmt: skip
        fdm[f"bridge/{k}"] = v
    fdm.suspend_integration()
    for _ in range(240):
        fdm.run()
    fdm.resume_integration()
    tail_moment = fdm["aero/moment/Ma_ht_dw"]
    theta_w = fdm["aero/theta-downwash-wing-delayed-rad"]
    assert theta_w == pytest.approx(0.3, abs=1e-9) and fdm["aero/theta-downwash-delayed-rad"] == pytest.approx(0.05)
    alpha_dw = -1.570796 - theta_w
    raw = alpha_dw + fdm["metrics/iw-rad"]
    xs, ys = _installed_table("aero/coefficient/CLa_wing_dw")
    cl = np.interp(2 * np.arctan(np.tan(0.5 * raw)), xs, ys) * fdm["aero/downwash-window-wing-value"]
    cl *= np.cos(fdm["aero/beta-rad"]) ** 2
    qbar = 0.5 * fdm["atmosphere/rho-slugs_ft3"] * (50.0 + fdm["velocities/vt-fps"]) ** 2
    predicted = np.cos(alpha_dw - fdm["aero/alpha-rad"]) * qbar * fdm["metrics/Sw-sqft"] * cl
    assert abs(predicted) > 1.0  # not a trivial zero
    assert fdm["aero/force/Lc_La_wing_dw"] == pytest.approx(predicted, rel=1e-9)
    fdm["bridge/theta-downwash-wing-rad"] = -0.2  # the wing's channel moves; the tail's moment does not
    fdm.suspend_integration()
    for _ in range(240):
        fdm.run()
    fdm.resume_integration()
    # rel: the tail's own lag filter still converges between the readings, by e^(−20) ≈ 2e-9
    assert fdm["aero/moment/Ma_ht_dw"] == pytest.approx(tail_moment, rel=1e-7)


def test_the_fin_sees_its_local_flow_as_its_table_predicts(roots):
    """The fin's yawing moment from the bridge's local sideslip and dynamic pressure: q̄_fin S_v l_v CNb_vt(β_fin)
    (aero/moment/Nb_vt; CNb_vt read from the installed file), whatever the aircraft's own β."""
    import numpy as np

    fdm = _fdm(DERIVED, roots[True], speed_fps=60.0)
    fdm["bridge/beta-fin-rad"], fdm["bridge/qbar-fin-psf"] = 0.3, 12.0
    fdm.run()
    xs, ys = _installed_table("aero/coefficient/CNb_vt")
    predicted = 12.0 * fdm["metrics/Sv-sqft"] * fdm["metrics/lv-ft"] * np.interp(0.3, xs, ys)
    assert abs(predicted) > 100.0 and abs(fdm["aero/beta-rad"]) < 0.05  # not the aircraft's own sideslip
    assert fdm["aero/moment/Nb_vt"] == pytest.approx(predicted, rel=1e-12)
