"""The FMU's ground plane and vortex-ring option (docs/theory.md §7.5, §7.6; fmu/ground_tables.py, runtime/ground.c,
runtime/vrs.c): the FMU equals its numpy oracle with the ground on, the tables equal the core's maps to their stated
interpolation error, the ground-less behaviour is unchanged to the bit, and bad input is refused."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmu_host import instantiate3
from rotor_inflow_fmu.generate import VR, VR_PROBE0, FmuSpec
from rotor_inflow_fmu.ground_tables import interpolation_error
from rotor_inflow_fmu.reference import MANOEUVRE_PROBES, ReferenceFmu, manoeuvre

from inflow_core.ground import GroundGeometry
from inflow_core.model import FiniteStateModel

OUTS = ["lambda_0", "lambda_1c", "lambda_1s", "mean_inflow", "wake_skew", "mass_flow"]
R = 6.7056  # the specs' radius [m]: the AH-1S's


@pytest.fixture(scope="module")
def fmus(fmu_build):
    base = dict(odd=4, even=2, step_s=0.002, probes=MANOEUVRE_PROBES)
    specs = {"ground": FmuSpec(**base, ground=True), "plain": FmuSpec(**base)}
    return {k: (s, fmu_build(s)) for k, s in specs.items()}


def _hover(t: float) -> dict:
    return dict(rotor_speed=33.93, air_density=1.225, thrust=40000.0 + 4000.0 * math.sin(2.0 * t),
                roll_moment=500.0 * math.sin(t), pitch_moment=-800.0 * math.cos(1.3 * t))  # fmt: skip


def _run(spec, path, inputs, duration=2.0, comm=0.02, params=None, sense=1.0):
    """The worst relative difference FMU against oracle over the run (as tests/test_fmu.py: outputs relative to
    max(|want|, 1e-3), the disk grid and the probes relative to their largest), and the last outputs and clamps."""
    fmu = instantiate3(path)
    ref = ReferenceFmu(spec, rotation_sense=sense)
    fmu.enterInitializationMode(startTime=0.0)
    fixed = dict(params or {}, rotation_sense=sense)
    fmu.setFloat64([VR[k] for k in fixed], list(fixed.values()))
    ref.inputs.update(fixed)

    def set_inputs(t):
        d = inputs(t)
        fmu.setFloat64([VR[k] for k in d], list(d.values()))
        ref.inputs.update(d)

    set_inputs(0.0)
    fmu.exitInitializationMode()
    ref.initialize()
    worst = 0.0
    n_p = len(spec.probes)
    for k in range(int(round(duration / comm)) + 1):
        if k:
            set_inputs(k * comm)
            fmu.doStep((k - 1) * comm, comm)
            ref.do_step(comm)
        o = ref.outputs()
        got = np.array(fmu.getFloat64([VR[n] for n in OUTS]))
        want = np.array([o[n] for n in OUTS])
        worst = max(worst, np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-3)))
        disk = np.array(fmu.getFloat64([VR["disk_inflow"]], 64))
        worst = max(worst, np.max(np.abs(disk - o["disk_inflow"])) / np.max(np.abs(o["disk_inflow"])))
        probes = np.array(fmu.getFloat64(list(range(VR_PROBE0, VR_PROBE0 + 3 * n_p)))).reshape(n_p, 3)
        worst = max(worst, np.max(np.abs(probes - o["probes"])) / np.max(np.abs(o["probes"])))
        assert fmu.getInt64([VR["clamp_count"]])[0] == o["clamp_count"], k
    clamps = fmu.getInt64([VR["clamp_count"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    return worst, dict(zip(OUTS, got, strict=True)), clamps


# 1e-12: the oracle runs the C's own operations (the tables' interpolation, the rotations, the secant steady state);
# what differs is the summation order of the dot products, as in tests/test_fmu.py's (4, 2) bound


@pytest.mark.parametrize("height_r", [0.2, 0.5, 1.0, 3.0, 7.0])
def test_hover_at_heights_equals_the_oracle(fmus, height_r):
    """0.2 R is below the minimum clearance (raised to 0.25 R, counted every step); 7 R is inside the fade."""
    spec, path = fmus["ground"]
    worst, out, clamps = _run(spec, path, lambda t: dict(_hover(t), ground_height=height_r * R))
    assert worst <= 1e-12
    if height_r < 0.25:
        assert clamps == 1000 + 1  # one an internal step (10 a doStep) and the initialisation's
    else:
        assert clamps == 0


def test_ground_effect_raises_the_states_mean_and_lowers_the_total_inflow(fmus):
    """docs/theory.md §7.5: in steady hover λ̄_g = k λ_m (k < 0) and λ_m²(1 + k) = C_T/2, so λ_m rises above
    momentum theory's while λ_0 (the state's plus the image's projection) falls below it."""
    spec, path = fmus["ground"]
    thrust = dict(rotor_speed=33.93, air_density=1.225, thrust=40000.0)
    _, ige, _ = _run(spec, path, lambda t: dict(thrust, ground_height=0.75 * R), duration=0.02)
    _, oge, _ = _run(spec, path, lambda t: dict(thrust), duration=0.02)
    assert ige["mean_inflow"] > oge["mean_inflow"]
    assert ige["lambda_0"] < oge["lambda_0"]


def test_takeoff_ramp_through_the_fade_equals_the_oracle(fmus):
    """The hub from 0.3 R to 12 R in 4 s (a new map every step, through the fade and out of it) in the scripted
    manoeuvre's forward flight and sideslip (the wind frame turns every step)."""
    spec, path = fmus["ground"]

    def inputs(t):
        return dict(manoeuvre(t + 4.0), ground_height=(0.3 + 11.7 * min(t / 4.0, 1.0)) * R)

    worst, _, _ = _run(spec, path, inputs, duration=5.0)
    assert worst <= 1e-12


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_tilted_ground_equals_the_oracle(fmus, sense):
    """A ground 25° from the shaft toward the nose-right quadrant at 1 R, in the manoeuvre's sideslip: the tilt
    azimuth in the wind frame moves every step."""
    spec, path = fmus["ground"]
    t = math.radians(25.0)
    n = (math.sin(t) * math.cos(0.6), math.sin(t) * math.sin(0.6), math.cos(t))

    def inputs(time):
        return dict(manoeuvre(time + 5.0), ground_height=1.0 * R, ground_normal_x=n[0], ground_normal_y=n[1],
                    ground_normal_z=n[2])  # fmt: skip

    worst, _, _ = _run(spec, path, inputs, duration=3.0, sense=sense)
    assert worst <= 1e-12


@pytest.mark.parametrize("law", [1.0, 2.0])
def test_vortex_ring_option_in_a_descent_equals_the_oracle(fmus, law):
    """vrs_model 1 and 2 in a descent from hover into the vortex-ring state (v_z down to −1.2 v_h at μ ≈ 0.02),
    with the ground on for law 2 (both extensions in one step)."""
    spec, path = fmus["ground"]
    v_h = math.sqrt(40000.0 / (2 * 1.225 * math.pi * R * R))

    def inputs(t):
        d = dict(_hover(t), freestream_z=-1.2 * v_h * min(t / 1.5, 1.0), freestream_x=-2.0)
        if law == 2.0:
            d["ground_height"] = 4.0 * R
        return d

    worst, out, _ = _run(spec, path, inputs, duration=3.0, params={"vrs_model": law})
    # law 1 stays on momentum theory's branch here (the curve's shortcut): 1e-12 as above.  Law 2's increment takes
    # V_m from a central difference of step 1e-6 (inflow_core.vrs._DIFF_STEP), which amplifies rounding 1e6 times:
    # the oracle itself moves by 3.1e-9 over this run when curve_thrust's root is moved by one ulp (measured), and
    # the C's hypot and Python's differ by an ulp; so 1e-8
    assert worst <= (1e-12 if law == 1.0 else 1e-8)
    _, plain, _ = _run(spec, path, inputs, duration=3.0)
    assert out["mean_inflow"] != plain["mean_inflow"]  # the option is in effect


def test_no_ground_is_the_ground_less_fmu_to_the_bit(fmus):
    """ground_height at its start (1e4 m) and at 10 R (the fade's end): every output of the 20 s manoeuvre equals
    the FMU built without the ground inputs, bit for bit."""
    series = {}
    for name, extra in (("plain", {}), ("ground", {}), ("edge", {"ground_height": 10.0 * R})):
        spec, path = fmus["plain" if name == "plain" else "ground"]
        fmu = instantiate3(path)
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([VR[k] for k in manoeuvre(0.0)], list(manoeuvre(0.0).values()))
        if extra:
            fmu.setFloat64([VR[k] for k in extra], list(extra.values()))
        fmu.exitInitializationMode()
        rows = []
        for k in range(1000):
            d = manoeuvre(k * 0.02)
            fmu.setFloat64([VR[n] for n in d], list(d.values()))
            fmu.doStep(k * 0.02, 0.02)
            rows.append(fmu.getFloat64([VR[n] for n in OUTS]) + fmu.getFloat64([VR["disk_inflow"]], 64)
                        + fmu.getFloat64(list(range(VR_PROBE0, VR_PROBE0 + 9))))  # fmt: skip
        series[name] = rows
        fmu.freeInstance()
    assert series["ground"] == series["plain"]
    assert series["edge"] == series["plain"]


@pytest.mark.parametrize(
    ("values", "when"),
    [
        ({"ground_normal_z": 0.999}, "init"),  # not unit length (1e-3 off)
        ({"ground_normal_x": 1e-5}, "init"),  # 5e-11 off: accepted below
        ({"ground_normal_x": 0.9, "ground_normal_z": math.sqrt(1 - 0.81)}, "init"),  # 64° from the shaft
        ({"ground_height": 0.0}, "init"),
        ({"ground_height": -3.0}, "init"),
        ({"vrs_model": 3.0}, "init"),
        ({"vrs_model": 1.5}, "init"),
        ({"ground_normal_z": 1.0 + 2e-6}, "step"),
        ({"ground_height": -1.0}, "step"),
    ],
)
def test_bad_ground_or_law_is_refused(fmus, values, when):
    _, path = fmus["ground"]
    fmu = instantiate3(path)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([VR["thrust"]], [40000.0])
    accepted = "ground_normal_x" in values and values["ground_normal_x"] == 1e-5
    if when == "init":
        fmu.setFloat64([VR[k] for k in values], list(values.values()))
        if accepted:
            fmu.exitInitializationMode()  # 1 + 5e-11 is unit length to 1e-6
            fmu.doStep(0.0, 0.02)
        else:
            with pytest.raises(FMICallException):
                fmu.exitInitializationMode()
    else:
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.02)
        fmu.setFloat64([VR[k] for k in values], list(values.values()))
        with pytest.raises(FMICallException):
            fmu.doStep(0.02, 0.02)
    fmu.freeInstance()


def test_nan_ground_input_is_refused(fmus):
    _, path = fmus["ground"]
    fmu = instantiate3(path)
    fmu.enterInitializationMode(startTime=0.0)
    for name in ("ground_height", "ground_normal_x", "ground_normal_z"):
        with pytest.raises(FMICallException):
            fmu.setFloat64([VR[name]], [float("nan")])
    fmu.freeInstance()


def test_tables_equal_the_cores_maps_to_their_interpolation_error():
    """TabulatedGround (the C's maps) against GroundInterference.maps, (4, 2), on steady states of hover and of
    μ = 0.1 and 0.3 with hub moments, over 25 random clearances 0.25-7 R, tilts 0-60° and tilt azimuths and the
    low-clearance small-tilt cases (ground_tables.interpolation_error): the tabulated Δg rows within 1e-3 of their
    largest value and λ̄_g within 1e-3 (measured 5.9e-4 and 2.8e-4, at c = 0.26 R, 2° tilt): the interpolation of
    ground_tables, 24 clearance × 9 tilt nodes; the rotation to the tilt azimuth adds no error."""
    rows, mean = interpolation_error(4, 2)
    assert rows <= 1e-3
    assert mean <= 1e-3


def test_tilted_maps_decouple_the_sets_at_zero_azimuth():
    """ground_tables tabulates only the cos-from-cos and sin-from-sin blocks at φ = 0: the others are rounding."""
    model = FiniteStateModel(4, 2)
    n_c = model.cos.size
    t = math.radians(40.0)
    rc, rs, mean = model.ground_interference().maps(GroundGeometry(0.6 + math.sin(t), (math.sin(t), 0.0, math.cos(t))))
    big = max(np.abs(rc).max(), np.abs(rs).max())
    assert np.abs(rc[:, n_c:]).max() <= 1e-12 * big  # measured 1e-15 relative: rounding of the quadrature
    assert np.abs(rs[:, :n_c]).max() <= 1e-12 * big
    assert np.abs(mean[n_c:]).max() <= 1e-12 * np.abs(mean).max()


# ---- the rotor FMU (hub axes: the ground inputs are the inflow FMU's; the blades see the image as its odd shapes) ----


def _rotor_spec():
    import test_fmu_rotor as tr

    return tr, FmuSpec(odd=4, even=2, step_s=0.002, rotor=tr._rotor("teetering", 1.0, 8), ground=True)


def test_rotor_fmu_with_the_ground_equals_its_oracle(fmu_build, monkeypatch):
    """test_fmu_rotor's manoeuvre with the hub at 0.8 R rising to 1.6 R over a ground tilted 10° (the wind frame
    turns with the sideslip): every output within 1e-10 of its peak, test_fmu_rotor's bound for the same operations."""
    tr, spec = _rotor_spec()
    base = tr.manoeuvre
    t10 = math.radians(10.0)

    def with_ground(t, rotor):
        return dict(base(t, rotor), ground_height=(0.8 + 1.6 * t) * rotor.radius_m, ground_normal_x=math.sin(t10),
                    ground_normal_y=0.0, ground_normal_z=math.cos(t10))  # fmt: skip

    monkeypatch.setattr(tr, "manoeuvre", with_ground)
    got, want, clamps = tr._run_pair(spec, fmu_build(spec), 0.5, 1 / 60, monkeypatch)
    assert tr._worst(got, want) <= 1e-10
    assert clamps[0] == clamps[1]


def test_rotor_fmu_thrust_rises_in_ground_effect(fmu_build):
    """At the same collective in hover, the trimmed thrust coefficient is larger at 0.75 R above the ground than
    without it (the image's upwash at the blades lowers their inflow: docs/theory.md §7.5)."""
    tr, spec = _rotor_spec()
    path = fmu_build(spec)
    ct = {}
    for name, height in (("ige", 0.75 * spec.rotor.radius_m), ("oge", 1e4)):
        fmu = instantiate3(path)
        tr._start(fmu, spec, dict(theta_0=0.2, ground_height=height), trim=20)
        ct[name] = fmu.getFloat64([tr.VR_ROTOR["thrust_coefficient"]])[0]
        fmu.freeInstance()
    assert ct["ige"] > 1.02 * ct["oge"]


# ---- the build's other guarantees with the ground compiled in ----

SANITIZE = ("-fsanitize=address,undefined", "-fno-sanitize-recover=undefined", "-fno-omit-frame-pointer", "-g")


def test_ground_build_validates_and_its_sanitized_build_runs_clean(fmus, fmu_build, tmp_path):
    """fmpy's validation, and an ASan + UBSan build driven by the sanitized C host (bench/host3.c) through its
    manoeuvre with the ground held at 1 R and rising from 0.5 R (new maps every step): no report."""
    import subprocess

    from fmpy import extract
    from fmpy.validation import validate_fmu

    from bench.host import compile_host

    spec, path = fmus["ground"]
    assert validate_fmu(str(path)) == []
    sanitized = fmu_build(spec, extra_cflags=SANITIZE)
    exe = compile_host(tmp_path / "host3_asan", True)
    binary = f"{extract(sanitized)}/binaries/x86_64-linux/rotor_inflow.so"
    env = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1", "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1",
           "PATH": "/usr/bin:/bin"}  # fmt: skip
    for extra in (("--ground", str(R)), ("--ground-ramp", str(0.5 * R))):
        proc = subprocess.run([str(exe), binary, spec.token(), "300", "0.02", *extra], capture_output=True, text=True,
                              env=env)  # fmt: skip
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr


def test_state_round_trip_with_the_ground(fmus):
    """A serialised state taken over a rising ground continues bit for bit (the image's λ̄_g history and Δg are
    state; the interpolated maps a cache keyed by their geometry)."""
    _, path = fmus["ground"]
    fmu = instantiate3(path)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setFloat64([VR["thrust"], VR["ground_height"], VR["vrs_model"]], [40000.0, 0.6 * R, 2.0])
    fmu.exitInitializationMode()

    def march(k0, k1):
        for k in range(k0, k1):
            fmu.setFloat64([VR["ground_height"], VR["freestream_z"]], [(0.6 + 0.05 * k) * R, -0.2 * k])
            fmu.doStep(k * 0.02, 0.02)
        return fmu.getFloat64([VR[n] for n in OUTS]) + fmu.getFloat64([VR["disk_inflow"]], 64)

    march(0, 10)
    blob = fmu.serializeFMUState(fmu.getFMUState())
    after = march(10, 30)
    fmu.setFMUState(fmu.deserializeFMUState(blob))
    assert march(10, 30) == after
    fmu.freeInstance()


def test_fmi2_ground_build_equals_fmi3_bit_for_bit(fmus, fmu_build):
    """The FMI 2 build of the ground spec: the same outputs as FMI 3 over a tilted, rising ground."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    spec, path3 = fmus["ground"]
    path2 = fmu_build(spec, fmi=2)
    md = read_model_description(path2)
    f2 = FMU2Slave(guid=md.guid, unzipDirectory=extract(path2), modelIdentifier=md.coSimulation.modelIdentifier,
                   instanceName="b")  # fmt: skip
    f2.instantiate()
    f2.setupExperiment(startTime=0.0)
    f2.enterInitializationMode()
    f3 = instantiate3(path3)
    f3.enterInitializationMode(startTime=0.0)
    t = math.radians(20.0)
    fixed = {"thrust": 40000.0, "ground_normal_y": math.sin(t), "ground_normal_z": math.cos(t), "vrs_model": 1.0}
    f2.setReal([VR[k] for k in fixed], list(fixed.values()))
    f3.setFloat64([VR[k] for k in fixed], list(fixed.values()))
    f2.exitInitializationMode()
    f3.exitInitializationMode()
    for k in range(50):
        d = dict(manoeuvre(k * 0.02 + 5.0), ground_height=(0.5 + 0.1 * k) * R)
        f2.setReal([VR[n] for n in d], list(d.values()))
        f3.setFloat64([VR[n] for n in d], list(d.values()))
        f2.doStep(k * 0.02, 0.02)
        f3.doStep(k * 0.02, 0.02)
        assert f2.getReal([VR[n] for n in OUTS]) == f3.getFloat64([VR[n] for n in OUTS])
    f2.terminate()
    f2.freeInstance()
    f3.freeInstance()
