"""The rotor FMU as the AH-1S's main rotor (``--rotor fmu``: jsbsim_bridge.rotor_fmu, rotor_fmu_kind, rotor_kinds):
the controls as FGRotor's control plane, the hub loads less the blades' rigid weight and inertia, the specific force
at the hub, the trim on the FMU's periodic steady states (two speeds, the iteration bound, the flapping's phase and
J against closed forms), the trim table, the CLI's defaults, and the acceleration to 100 kt flown by the pilot."""

import argparse
import dataclasses
import math

import jsbsim
import numpy as np
import pytest

from inflow_core.errors import InflowConfigError
from jsbsim_bridge.aircraft import DERIVED, ROTOR_FORCE_PROPERTIES, ROTOR_MOMENT_PROPERTIES, derive, rotor_geometry
from jsbsim_bridge.coupling import BridgeError
from jsbsim_bridge.rotor_fmu import rotor_description, rotor_fmu_spec
from jsbsim_bridge.rotor_fmu_kind import ROTOR_STEP_S, RotorFmuCoupling
from jsbsim_bridge.units import LBF_N, LBFFT_NM, hub_to_body

#: the tests' truncation: (4, 2) builds its three wake probes in about a minute; (12, 8) flies the same code
ODD, EVEN = 4, 2


class _FakeFmu:
    path = "fake.fmu"


def _fdm(tmp_path):
    root = derive(tmp_path, fixed_rpm=True, rotor="fmu")
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(root / "aircraft"))
    fdm.set_dt(1 / 120)
    assert fdm.load_model(DERIVED)
    fdm["ic/h-sl-ft"] = 500.0
    fdm.run_ic()
    return fdm


@pytest.fixture(scope="module")
def coupling(tmp_path_factory):
    """A rotor-FMU coupling on the derived aircraft with no FMU behind it (the parts that do not step it)."""
    fdm = _fdm(tmp_path_factory.mktemp("rotor_fmu_ac"))
    return RotorFmuCoupling(fdm, _FakeFmu(), rotor_geometry(), rotor_description())


@pytest.fixture(scope="module")
def fmu_cache(tmp_path_factory, fmu_build):
    """The cache folder holding the tests' rotor FMU ((4, 2), the three probes, the default internal step)."""
    spec = rotor_fmu_spec(rotor_geometry(), rotor_description(), ODD, EVEN, ROTOR_STEP_S)
    cache = tmp_path_factory.mktemp("rotor_fmu_cache")
    (cache / f"rotor_inflow_{spec.token().strip('{}')}.fmu").symlink_to(fmu_build(spec))
    return cache


def test_the_cyclic_is_fgrotor_s_control_plane(coupling):
    """FGRotor tilts its control plane by lateral (right) and longitudinal (forward); at ν = 1 the same tilts are
    θ_1c = −s · lateral and θ_1s = −longitudinal (Gessow's equivalence; the AH-1S turns counter-clockwise, s = +1);
    the collective is the root pitch.  The trim reads the FCS lags' inputs, the collective clipped as its output."""
    fdm = coupling.fdm
    assert coupling.sense == 1.0
    for prop, v in (("collective", 0.25), ("lateral", 0.01), ("longitudinal", -0.02)):
        fdm[f"propulsion/engine/{prop}-ctrl-rad"] = v
    assert coupling.blade_pitch() == (0.25, -0.01, 0.02)
    for prop, v in (("collective", 0.9), ("lateral", -0.03), ("longitudinal", 0.04)):
        fdm[f"fcs/{prop}-ctrl-rad"] = v
    assert coupling.blade_pitch(settled=True) == (0.7, 0.03, -0.04)  # 0.7: the collective lag's clip


def test_the_hub_loads_applied_are_the_fmu_s_less_the_blades_rigid_weight_and_inertia(coupling):
    """The FMU's hub force holds −N_b m A and its moment about the shaft −J ω̇_z (rigid parts JSBSim's mass and
    inertia already hold): a hub with no air and no blade motion applies nothing; an air load passes through,
    turned from hub to body axes (the shaft's tilt), in lbf and lbf·ft; the shaft power feeds the rotor speed."""
    mb = coupling.blade_mass_kg
    assert mb == pytest.approx(2 * 125.013, rel=1e-4)  # 3 I_β / R² per blade (ah1s.toml's uniform blade)
    coupling.shaft_inertia_kgm2 = 3700.0
    a, wdot = (0.5, -0.3, -9.7), (0.2, -0.1, 0.4)
    coupling._a_hub, coupling._wdot_hub = a, wdot
    rigid = {"hub_force_x": -mb * a[0], "hub_force_y": -mb * a[1], "hub_force_z": -mb * a[2], "hub_moment_x": 0.0,
             "hub_moment_y": 0.0, "hub_moment_z": -3700.0 * wdot[2], "shaft_power": 4.0e5}  # fmt: skip
    coupling.last = dict(rigid)
    coupling._write_loads()
    fdm = coupling.fdm
    for p in (*ROTOR_FORCE_PROPERTIES, *ROTOR_MOMENT_PROPERTIES):
        assert abs(fdm[p]) < 1e-9, p
    air_f, air_m = (100.0, -50.0, -30000.0), (400.0, -200.0, 15000.0)
    loaded = {f"hub_force_{c}": v for c, v in zip("xyz", air_f, strict=True)}
    loaded.update({f"hub_moment_{c}": v for c, v in zip("xyz", air_m, strict=True)})
    coupling.last = {k: rigid[k] + loaded.get(k, 0.0) for k in rigid}
    coupling._write_loads()
    want_f, want_m = hub_to_body(coupling.frame_hub, air_f), hub_to_body(coupling.frame_hub, air_m)
    assert [fdm[p] for p in ROTOR_FORCE_PROPERTIES] == pytest.approx([v / LBF_N for v in want_f], rel=1e-12)
    assert [fdm[p] for p in ROTOR_MOMENT_PROPERTIES] == pytest.approx([v / LBFFT_NM for v in want_m], rel=1e-9)
    assert coupling.main_rotor_power_ftlbf_s() == pytest.approx(4.0e5 / LBFFT_NM, rel=1e-15)
    coupling.last = {**rigid, "hub_force_z": math.nan}
    with pytest.raises(BridgeError, match="not finite"):
        coupling._write_loads()


def test_the_trim_s_specific_force_is_gravity_s_reaction(coupling):
    """In the trim (steady flight) A = −g in hub axes: magnitude JSBSim's gravity, along the body's up vertical."""
    fdm = coupling.fdm
    fdm["ic/theta-rad"], fdm["ic/phi-rad"] = 0.1, -0.2
    fdm.run_ic()
    coupling.fmu_inputs(trimming=True)
    x = coupling.input_dict()
    a = np.array([x[f"hub_specific_force_{c}"] for c in "xyz"])
    g = fdm["accelerations/gravity-ft_sec2"] * 0.3048
    assert np.linalg.norm(a) == pytest.approx(g, rel=1e-12)
    up_body = np.array([math.sin(0.1), -math.cos(0.1) * math.sin(-0.2), -math.cos(0.1) * math.cos(-0.2)])
    assert np.array(hub_to_body(coupling.frame_hub, a)) / g == pytest.approx(up_body, abs=1e-12)
    assert [x[f"hub_angular_acceleration_{c}"] for c in "xyz"] == [0.0, 0.0, 0.0]


def test_the_cli_flies_the_rotor_fmu_by_default(monkeypatch):
    """``rotor-inflow sim`` takes the rotor FMU unless asked otherwise; ``--coupling identity`` (the stock aircraft)
    takes FGRotor; --rotor-step is the rotor FMU's, within [0.1 ms, 50 ms]."""
    import jsbsim_bridge.sim as sim
    from jsbsim_bridge.cli import register, run_sim

    seen = []
    monkeypatch.setattr(sim, "run", lambda scenario, opts: seen.append(opts) or {"exit_reason": "completed"})
    monkeypatch.setattr(sim, "summary_text", lambda summary, out: "")
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    for argv, rotor, step in ((["sim", "hover"], "fmu", ROTOR_STEP_S),
                              (["sim", "hover", "--coupling", "identity"], "fgrotor", ROTOR_STEP_S),
                              (["sim", "hover", "--rotor", "fgrotor"], "fgrotor", ROTOR_STEP_S),
                              (["sim", "hover", "--rotor-step", "0.002"], "fmu", 0.002)):  # fmt: skip
        assert run_sim(parser.parse_args(argv)) == 0
        assert (seen[-1].rotor, seen[-1].rotor_step_s) == (rotor, step), argv
    for bad in (["--rotor-step", "0"], ["--rotor-step", "nan"], ["--rotor-step", "0.06"],
                ["--rotor", "fgrotor", "--rotor-step", "0.002"]):
        with pytest.raises(InflowConfigError, match="--rotor-step"):
            run_sim(parser.parse_args(["sim", "hover", *bad]))


def test_the_rotor_fmu_refuses_the_identity_coupling(tmp_path):
    """FGRotor's own downwash means nothing with its main rotor shrunk: a usage error before anything is built."""
    from jsbsim_bridge.scenario import find_scenario, load_scenario
    from jsbsim_bridge.sim import RunOptions, prepare

    with pytest.raises(BridgeError, match="needs the FMU's inflow"):
        prepare(load_scenario(find_scenario("hover")), RunOptions(out=tmp_path, rotor="fmu", mode="identity"),
                tmp_path)  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("speed_kt", [0.0, 100.0])
def test_the_trim_converges_on_the_rotor_fmu_s_periodic_states(tmp_path, fmu_cache, speed_kt):
    """The bridge's Newton trim on the FMU's initialisation-mode periodic states, level flight at 500 ft: at most 6
    iterations from the default start to body accelerations below 0.01 ft/s² and 0.001 rad/s² (issue 18 §3).  At
    the trim point (``trim_derivatives``): the flapping lags the cyclic by 90° within 2° in hover (a blade flapping
    at ν = 1, no hinge offset or spring: exactly 90° with uniform inflow; the inflow's first harmonics and the
    undersling turn it by about 1°, measured 90.9° and 91.2°), with the gain within 3 % of 1; and the blades' moment
    of inertia about the shaft is I_β Σ_k cos² β_k averaged over a revolution, I_β (1 + cos 2β_p J_0(2a)), a the
    teeter amplitude of the FMU's own β_1c, β_1s: to 0.2 % (the undersling's and the blades' motion's share)."""
    from scipy.special import j0

    from jsbsim_bridge.scenario import Initial, find_scenario, load_scenario
    from jsbsim_bridge.sim import RunOptions, prepare

    base = load_scenario(find_scenario("level_60kt"))
    scenario = dataclasses.replace(base, afcs=False, initial=Initial(500.0, speed_kt))
    opts = RunOptions(out=tmp_path / "out", rotor="fmu", odd=ODD, even=EVEN, fmu_cache=fmu_cache, progress=False)
    fdm, main, result, _ = prepare(scenario, opts, tmp_path)
    try:
        r = np.array(result.residual)
        assert result.iterations <= 6, result
        assert np.max(np.abs(r[:3])) < 0.01 and np.max(np.abs(r[3:])) / 20.0 < 0.001, r  # trim.ANGULAR_ARM_FT
        cyc = main.cyclic
        if speed_kt == 0.0:
            assert abs(cyc["lag_1c_deg"] - 90.0) < 2.0 and abs(cyc["lag_1s_deg"] - 90.0) < 2.0, cyc
            assert abs(cyc["gain_1c"] - 1.0) < 0.03 and abs(cyc["gain_1s"] - 1.0) < 0.03, cyc
        rotor = rotor_description()
        out = main.coupling.last
        a = math.hypot(out["beta_1c"], out["beta_1s"])
        j = rotor.mass.flap_inertia_kgm2 * (1.0 + math.cos(2.0 * rotor.hub.precone_rad) * j0(2.0 * a))
        assert cyc["shaft_inertia_kgm2"] == pytest.approx(j, rel=2e-3)
        assert main.coupling.shaft_inertia_kgm2 == cyc["shaft_inertia_kgm2"]
    finally:
        main.close()


def test_the_vrs_law_reaches_the_rotor_fmu_s_parameter_and_only_with_the_rotor_fmu(fmu_cache, monkeypatch):
    """--vrs sets the rotor FMU's fixed parameter vrs_model before initialisation (1 baseline, 2 empirical, 0 without:
    fmu/variables.py); a name outside inflow_core.vrs.VRS_MODELS is refused naming it, as is --vrs with FGRotor."""
    import jsbsim_bridge.sim as sim
    from jsbsim_bridge.cli import register, run_sim
    from jsbsim_bridge.rotor_fmu import RotorFmu

    path = next(fmu_cache.glob("*.fmu"))
    for vrs, want in ((None, 0.0), ("baseline", 1.0), ("empirical", 2.0)):
        f = RotorFmu(path, vrs=vrs)
        try:
            assert f.fmu.getFloat64([f.vr["vrs_model"]]) == [want], vrs
        finally:
            f.close()
    with pytest.raises(BridgeError, match="vrs 'johnson'"):
        RotorFmu(path, vrs="johnson")
    seen = []
    monkeypatch.setattr(sim, "run", lambda scenario, opts: seen.append(opts) or {"exit_reason": "completed"})
    monkeypatch.setattr(sim, "summary_text", lambda summary, out: "")
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    assert run_sim(parser.parse_args(["sim", "hover", "--vrs", "empirical"])) == 0 and seen[-1].vrs == "empirical"
    assert run_sim(parser.parse_args(["sim", "hover"])) == 0 and seen[-1].vrs is None
    with pytest.raises(InflowConfigError, match="--vrs empirical"):
        run_sim(parser.parse_args(["sim", "hover", "--rotor", "fgrotor", "--vrs", "empirical"]))
