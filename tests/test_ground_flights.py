"""The hover in ground effect flown (rotor-inflow ground-effect's flights, jsbsim_bridge.ground_flights): hover_ige
with the rotor FMU and with FGRotor, each with the ground and without it at the same height, (4, 2), 6 s.  The
power with the ground is below the power without by what each rotor's own ground model says at that height, applied
to the flight's induced share: the inflow core's hover image for the rotor FMU, FGRotor's inflow scale for FGRotor."""

import math

import numpy as np
import pytest

from jsbsim_bridge.aircraft import rotor_geometry
from jsbsim_bridge.coupling import fmu_spec
from jsbsim_bridge.ground_flights import ground_row, read_frames, window_mean
from jsbsim_bridge.rotor_fmu import rotor_description, rotor_fmu_spec
from jsbsim_bridge.rotor_fmu_kind import ROTOR_STEP_S
from jsbsim_bridge.rotor_kinds import FGROTOR_GRID, fmu_step_s
from jsbsim_bridge.scenario import find_scenario, load_scenario
from jsbsim_bridge.sim import RunOptions, run
from jsbsim_bridge.units import FT_M

ODD, EVEN = 4, 2  # the tests' truncation: the same code as (12, 8), its FMUs built in about a minute each
DURATION_S, WINDOW_S = 6.0, (1.0, 6.0)  # the hover starts trimmed: the window leaves the pilot's first second out


@pytest.fixture(scope="module")
def fmu_cache(tmp_path_factory, fmu_build):
    """The run's FMU cache with the tests' rotor FMU (the ground on) and FGRotor's inflow FMU."""
    geom = rotor_geometry()
    cache = tmp_path_factory.mktemp("ground_flight_fmus")
    for spec in (rotor_fmu_spec(geom, rotor_description(), ODD, EVEN, ROTOR_STEP_S),
                 fmu_spec(geom, odd=ODD, even=EVEN, step_s=fmu_step_s(120), grid_radii=FGROTOR_GRID[0],
                          grid_azimuths=FGROTOR_GRID[1])):  # fmt: skip
        (cache / f"rotor_inflow_{spec.token().strip('{}')}.fmu").symlink_to(fmu_build(spec))
    return cache


def _fly(tmp_path, fmu_cache, rotor: str) -> dict:
    """hover_ige with the ground and without: {True: frames, False: frames}, and the trims."""
    scenario = load_scenario(find_scenario("hover_ige"))
    frames, trims = {}, {}
    for ground in (True, False):
        out = tmp_path / f"{rotor}_{ground}"
        opts = RunOptions(out=out, odd=ODD, even=EVEN, rotor=rotor, ground=ground, duration_s=DURATION_S,
                          fmu_cache=fmu_cache, progress=False)  # fmt: skip
        summary = run(scenario, opts)
        assert summary["exit_reason"] == "completed"
        frames[ground], trims[ground] = read_frames(out / "frames.csv"), summary["trim"]
    return frames, trims


def test_the_rotor_fmu_s_hover_in_ground_effect_takes_its_model_s_saving(tmp_path, fmu_cache):
    """Skids 5 ft up (the hub 5.6 m, z/R = 0.83): the trim puts the lowest skid at 5 ft (JSBSim's own contact height,
    to the trim's 0.01 ft); both flights hold the same thrust; the power falls by the inflow core's own hover saving
    at that height (docs/validation.md's hover table, 0.946 of the induced power) on the flight's induced share.
    The tolerance, 30 % of the saving: the share is T λ_0 Ω R, the uniform inflow's, while the blade elements'
    induced power holds the inflow's radial shape (κ ≈ 1.1–1.2 over momentum theory) and tip loss, which the
    ground's image changes otherwise than the mean; and the lower collective with the ground changes the profile
    power a little.  Without the ground feed (the ground FMU at its start values, or no ground inputs) the two
    flights are the same: the ratio is 1 and the test fails."""
    frames, trims = _fly(tmp_path, fmu_cache, "fmu")
    assert trims[True]["wheel_height_ft"] == pytest.approx(5.0, abs=0.011)
    assert trims[True]["controls"]["collective"] < trims[False]["controls"]["collective"]  # less pitch, same thrust
    radius = rotor_geometry().radius_ft * FT_M
    row = ground_row("hover_ige", "fmu", frames[True], frames[False], radius, ODD, EVEN, window=WINDOW_S)
    assert row["z_over_r"] == pytest.approx(0.835, abs=0.01)
    thrust = [window_mean(f["t_s"], f["main_thrust_lbf"], WINDOW_S) for f in (frames[True], frames[False])]
    assert thrust[0] == pytest.approx(thrust[1], rel=5e-3)  # the same weight held: constant thrust
    saving, expected = 1.0 - row["ratio"], 1.0 - row["core_power"]
    assert 0.02 < expected < 0.06  # 5.4 % of the induced power on a share of about 0.7
    assert saving == pytest.approx(expected, rel=0.3)


def test_fgrotor_s_hover_in_ground_effect_is_its_own_inflow_scale(tmp_path, fmu_cache):
    """FGRotor scales its inflow each frame by f = 1 − exp(−0.056 V_t) exp(−0.19 (h_cg + 10 ft)) (the ah1s's
    groundeffect-scale and its rotor file; FGRotor::CalcStatePart1): ν ← f((ν − c₀)a + c₀), a = exp(−dt/τ), whose
    fixed point at constant thrust (c₀ = C_T/2ν in hover) is ν²/ν∞² = f(1 − a)/(1 − f a).  Its power is
    P₀(C_T) + T ν Ω R, so at constant thrust P/P∞ = 1 − (1 − ν/ν∞) P_i/P∞ exactly.  Tolerances: the induced
    velocity to 1e-4 (the thrusts differ by 1e-4, taken into account; the hover's drift moves V_t by mm/s), the
    power ratio to 1e-3 (the profile power's C_T² term at thrusts equal to 1e-4)."""
    frames, trims = _fly(tmp_path, fmu_cache, "fgrotor")
    on, off = frames[True], frames[False]
    assert trims[True]["wheel_height_ft"] == pytest.approx(5.0, abs=0.011)
    mean = lambda d, c: window_mean(d["t_s"], d[c], WINDOW_S)  # noqa: E731
    h_cg = mean(on, "h_ft")  # the terrain at sea level: the CG's height
    vt = window_mean(on["t_s"], np.sqrt(on["u_fps"] ** 2 + on["v_fps"] ** 2 + on["w_fps"] ** 2), WINDOW_S)
    f = 1.0 - math.exp(-0.056 * vt) * math.exp(-0.19 * (h_cg + 10.0))
    a = math.exp(-(1.0 / 120.0) / 0.09)
    nu_ratio = math.sqrt(f * (1.0 - a) / (1.0 - f * a))
    t_on, t_off = mean(on, "main_thrust_lbf"), mean(off, "main_thrust_lbf")
    assert t_on == pytest.approx(t_off, rel=1e-3)
    assert mean(on, "fg_vi_fps") / mean(off, "fg_vi_fps") == pytest.approx(nu_ratio * math.sqrt(t_on / t_off),
                                                                           rel=1e-4)  # fmt: skip
    radius = rotor_geometry().radius_ft * FT_M
    row = ground_row("hover_ige", "fgrotor", on, off, radius, ODD, EVEN, window=WINDOW_S)
    assert 0.6 < row["induced_share"] < 0.8
    assert row["ratio"] == pytest.approx(1.0 - (1.0 - nu_ratio) * row["induced_share"], abs=1e-3)
    assert row["ratio"] < 0.96  # a saving of over 4 %: FGRotor's inflow scale 0.92 at this height
