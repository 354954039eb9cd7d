"""``rotor-inflow fmu bench``: speed of the FMU (a benchmark, not a test), written to results/bench_fmu.json.

In one run: the FMU build time; fmi3DoStep from the C host (no Python) and through fmpy's low-level API; the cost
to instantiate and initialise; and one JSBSim AH-1S frame (``fdm.run()`` at 120 Hz), the budget the inflow step
must fit beside.  Case: (12, 8), cosine and sine (136 states), 8 probes above the disk, a 64-point disk grid, one
internal step per doStep.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .build import build_fmu, compile_host
from .generate import VR, FmuSpec, Probe

PROBES = tuple(Probe(f"p{i}", 3.0 * math.cos(0.8 * i), 3.0 * math.sin(0.8 * i), -1.0 - 0.3 * i) for i in range(8))


def _stats(samples_s) -> dict[str, float]:
    a = np.asarray(samples_s) * 1e6
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99))}


def jsbsim_frame_us(frames: int = 2000) -> dict[str, float] | None:
    try:
        import jsbsim
    except ImportError:
        return None
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.set_dt(1.0 / 120.0)  # before load_model
    fdm.load_model("ah1s")
    fdm["ic/h-sl-ft"] = 500.0
    fdm.run_ic()
    for _ in range(100):
        fdm.run()
    samples = []
    for _ in range(frames):
        t0 = time.perf_counter()
        fdm.run()
        samples.append(time.perf_counter() - t0)
    return _stats(samples)


def run_bench(quick: bool = False) -> dict:
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    steps = 2000 if quick else 20000
    spec = FmuSpec(odd=12, even=8, step_s=1.0 / 120.0, probes=PROBES)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = build_fmu(spec, Path(tmp) / "bench.fmu")
        build_s = time.perf_counter() - t0
        unzipped = extract(path)
        host = compile_host(Path(tmp) / "host3")
        binary = f"{unzipped}/binaries/x86_64-linux/rotor_inflow.so"
        out = subprocess.run([str(host), binary, spec.token(), str(steps), str(spec.step_s), "--time"],
                             capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
        c_median, c_p99 = float(out[1]) / 1e3, float(out[3]) / 1e3
        md = read_model_description(path)
        inits = []
        for _ in range(5 if quick else 20):
            t0 = time.perf_counter()
            fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="rotor_inflow")
            fmu.instantiate()
            fmu.enterInitializationMode(startTime=0.0)
            fmu.setFloat64([VR["thrust"], VR["freestream_x"]], [40000.0, -30.0])
            fmu.exitInitializationMode()
            inits.append(time.perf_counter() - t0)
            fmu.freeInstance()
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="rotor_inflow")
        fmu.instantiate()
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([VR["thrust"], VR["freestream_x"]], [40000.0, -30.0])
        fmu.exitInitializationMode()
        samples = []
        for k in range(steps // 4):
            fmu.setFloat64([VR["thrust"]], [40000.0 + 500.0 * math.sin(0.01 * k)])
            t0 = time.perf_counter()
            fmu.doStep(k * spec.step_s, spec.step_s)
            samples.append(time.perf_counter() - t0)
        fmu.freeInstance()
    fmpy_stats = _stats(samples)
    init = _stats(inits)
    figures = {
        "case": "(12, 8) cos+sin (136 states), 8 probes + 64-point disk grid, one internal step (1/120 s) per doStep",
        "fmu_build_s": build_s,
        "inflow_step_c_us_median": c_median,
        "inflow_step_c_us_p99": c_p99,
        "fmpy_step_us_median": fmpy_stats["median"],
        "fmpy_step_us_p99": fmpy_stats["p99"],
        "instantiate_initialize_ms_median": init["median"] / 1e3,
        "quick": quick,
    }
    frame = jsbsim_frame_us(500 if quick else 5000)
    if frame is not None:
        figures["jsbsim_frame_us_median"] = frame["median"]
        figures["jsbsim_frame_us_p99"] = frame["p99"]
        figures["c_step_over_jsbsim_frame"] = c_median / frame["median"]
    return figures


def run(args) -> int:
    figures = run_bench(args.quick)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_fmu.json").write_text(json.dumps(figures, indent=2))
    for k, v in figures.items():
        print(f"{k}: {v:.3f}" if isinstance(v, float) else f"{k}: {v}")
    print(f"wrote {args.out / 'bench_fmu.json'}", file=sys.stderr)
    return 0
