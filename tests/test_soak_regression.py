"""A regression found by the soak (rotor_inflow_fmu.soak): a step of the flight state between two scheduled
refreshes of the mean-inflow row made λ_m = 2.2 with (12, 8); the row is now refreshed when X jumps
(inflow_core.stepper.CONSISTENCY_MAX_DX)."""

import math

import numpy as np
from fmpy import read_model_description
from fmu_host import instantiate3
from rotor_inflow_fmu import generate
from rotor_inflow_fmu.build import build_fmu
from rotor_inflow_fmu.generate import VR, FmuSpec
from rotor_inflow_fmu.soak import INPUTS, history

CALLS = 33600  # the soak's history, seed 1, up to just past the jump at call 33472 (t = 279 s)


def _worst_ratio(path):
    md = read_model_description(path)
    h = float(md.coSimulation.fixedInternalStepSize)
    radius = 6.7056
    inp = history(1, CALLS, h, radius)
    fmu = instantiate3(path, "r")
    fmu.enterInitializationMode(startTime=0.0)
    vrs = [VR[n] for n in INPUTS]
    fmu.setFloat64(vrs, list(inp[0]))
    fmu.exitInitializationMode()
    max_t, max_z = np.maximum.accumulate(np.abs(inp[:, 5])), np.maximum.accumulate(np.abs(inp[:, 4]))
    worst = 0.0
    for k in range(CALLS):
        fmu.setFloat64(vrs, list(inp[k]))
        fmu.doStep(k * h, h)
        lam = fmu.getFloat64([VR["mean_inflow"]])[0]
        omega_r = inp[k, 0] * radius
        ct = max_t[k] / (inp[k, 1] * math.pi * radius**2 * omega_r**2)
        worst = max(worst, abs(lam) / (2.0 * (math.sqrt(ct / 2.0) + max_z[k] / omega_r) + 0.05))
    fmu.terminate()
    fmu.freeInstance()
    return worst


def test_flight_state_step_keeps_the_mean_inflow_within_momentum_bounds(tmp_path, monkeypatch):
    spec = FmuSpec(odd=12, even=8, step_s=1 / 120, radius_m=6.7056)
    assert _worst_ratio(build_fmu(spec, tmp_path / "fixed.fmu")) <= 1.0  # measured 0.52
    monkeypatch.setattr(generate, "CONSISTENCY_MAX_DX", 1e9)  # the refresh on a jump of X switched off
    assert _worst_ratio(build_fmu(spec, tmp_path / "stale.fmu")) > 1.0  # measured 2.97: the test can fail
