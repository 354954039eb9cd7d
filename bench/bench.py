"""``make bench`` / ``python -m bench``: one harness for speed, scaling and headroom (a benchmark, not a test).

In one run on this machine, written to results/bench.json (and a PNG of the scaling):
* per step, (12, 8) cosine and sine (136 states), 8 probes above the disk and a 64-point disk grid: fmi3DoStep
  from a C host (no Python), through fmpy's low-level API, the numpy core, and one JSBSim AH-1S frame
  (``fdm.run()`` at 120 Hz, which includes FGRotor's own uniform-inflow rotor: the budget the inflow step sits in);
* the exact solution's cost per point against the finite-state field's, with the finite-state accuracy;
* scaling of the numpy step with the truncation, (4, 2) … (16, 12), and of the field with the number of output
  points, with fitted exponents; memory per FMU instance (its whole state, history included);
* floating-point operations per step counted from the matrix shapes, and the achieved rate as a fraction of this
  machine's measured peak (a large numpy matrix product);
* precompute time and FMU build time; instantiate + initialise time.
* peers where installed (``peers.py``): dynbem's Pitt–Peters and free-vortex rotor steps;
* the rotor FMU (``rotor_bench.py``): the AH-1S blades and the inflow in one doStep of a 120 Hz frame from the C host
  at three internal steps, each with its hover trim's error, beside the JSBSim frame and the Python blade elements.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rotor_inflow_fmu.build import build_fmu
from rotor_inflow_fmu.generate import VR, FmuSpec, Probe

from .bench_table import markdown
from .host import compile_host
from .rotor_bench import rotor_figures

PROBES = tuple(Probe(f"p{i}", 3.0 * math.cos(0.8 * i), 3.0 * math.sin(0.8 * i), -1.0 - 0.3 * i) for i in range(8))


def _stats(samples_s) -> dict[str, float]:
    a = np.asarray(samples_s) * 1e6
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99))}


def jsbsim_frame_us(frames: int = 2000) -> dict[str, float] | None:
    try:
        import jsbsim
    except ImportError:
        return None
    jsbsim.FGJSBBase().debug_lvl = 0  # the FGFDMExec constructor's banner would go to stdout, where --json goes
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
        instance = serialized_bytes(path)  # this build's, not a second one of the same spec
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
        "fmu_instance_bytes": instance,
        "quick": quick,
    }
    frame = jsbsim_frame_us(500 if quick else 5000)
    if frame is not None:
        figures["jsbsim_frame_us_median"] = frame["median"]
        figures["jsbsim_frame_us_p99"] = frame["p99"]
        figures["c_step_over_jsbsim_frame"] = c_median / frame["median"]
    return figures


def ground_bench(steps: int, plain_c_us: float, cache: Path) -> dict:
    """The (12, 8) inflow FMU built with the ground (FmuSpec.ground; cached in ``cache`` by token: its tables take
    minutes of numpy), from the C host of ``run_bench``: the hub 1 R above level ground (the maps interpolated once,
    then cached), rising at 2 m/s from 0.5 R (new maps every step: a takeoff), and ground_height 1e4 m (no ground:
    the step without it, to the bit).  The three runs interleaved three times, each variant's fastest median kept
    (the machine is shared); the ratios are to the step without the ground in the same binary and run."""
    from fmpy import extract

    from jsbsim_bridge.rotor_kinds import cached_fmu

    spec = FmuSpec(odd=12, even=8, step_s=1.0 / 120.0, probes=PROBES, ground=True)
    t0 = time.perf_counter()
    path = cached_fmu(spec, cache, show_progress=False)
    build_s = time.perf_counter() - t0
    r = spec.radius_m
    variants = {"held": ("--ground", str(r)), "ramp": ("--ground-ramp", str(0.5 * r)), "off": ("--ground", "1e4")}
    best = dict.fromkeys(variants, math.inf)
    with tempfile.TemporaryDirectory() as tmp:
        binary = f"{extract(path, Path(tmp) / 'fmu')}/binaries/x86_64-linux/rotor_inflow.so"
        host = compile_host(Path(tmp) / "host3")
        for _ in range(3):
            for name, extra in variants.items():
                out = subprocess.run([str(host), binary, spec.token(), str(steps), str(spec.step_s), "--time",
                                      *extra], capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
                best[name] = min(best[name], float(out[1]) / 1e3)
    return {"ground_fmu_build_or_cache_s": build_s, "ground_step_c_us_median": best["held"],
            "ground_ramp_step_c_us_median": best["ramp"], "ground_off_step_c_us_median": best["off"],
            "ground_step_over_no_ground": best["held"] / best["off"],
            "ground_ramp_step_over_no_ground": best["ramp"] / best["off"],
            "ground_off_over_inflow_step": best["off"] / plain_c_us}  # fmt: skip


def flops_per_step(model, n_grid: int, n_field_probes: int) -> float:
    """Floating-point operations of one C step between refreshes (``runtime/model.c``; the median step), counted
    from the shapes and the tables' nonzeros.  Per set of n states and stage: the products with P (2n²) and with
    [K; a] twice (2·2n(n+1)), a few vector operations (≈ 12n); per set one product with D (2 nnz); the mean-inflow
    row every CONSISTENCY_REFRESH steps (L(X), an LU of the n_odd block and two solves, amortised); outputs: the NH
    map at every output point and three more maps per field probe (2 n_all each).  A refresh step (one in
    STAGE_REFRESH at most) adds per set L(X) and L'(X), the LU (2n³/3) and the tables' transposed solves
    (2n²(2n + 1))."""
    from inflow_core.stepper import CONSISTENCY_REFRESH

    total = 0.0
    for s in model.sets:
        n, nnz_d = s.size, np.count_nonzero(s.D)
        total += 2 * (2 * n * n + 4 * n * (n + 1) + 12 * n) + 2 * nnz_d
    k, nc = model.cos.n_odd, model.cos.size
    total += (2 * nc * nc + 2 * k**3 / 3 + 2 * 2 * k * k + 2 * k * nc) / CONSISTENCY_REFRESH
    n_all = model.cos.size + model.sin.size
    return total + 2 * n_all * (n_grid + 4 * n_field_probes)


def peak_gflops(size: int = 1500, repeats: int = 3) -> float:
    """This machine's double-precision rate on a large numpy matrix product [GFLOP/s]."""
    a = np.random.default_rng(0).standard_normal((size, size))
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        a @ a
        best = min(best, time.perf_counter() - t0)
    return 2 * size**3 / best / 1e9


def scaling(quick: bool) -> dict:
    from inflow_core.cli.bench import PROBES as CORE_PROBES
    from inflow_core.cli.bench import bench_core_step, disk_grid
    from inflow_core.model import FiniteStateModel
    from inflow_core.outputs import FieldMap

    truncs = [(4, 2), (6, 4), (8, 6), (12, 8), (16, 12)]
    steps = 300 if quick else 1500
    rows = []
    for odd, even in truncs:
        m = FiniteStateModel(odd, even)
        rows.append({"odd": odd, "even": even, "states": m.cos.size + m.sin.size,
                     "numpy_step_us_median": bench_core_step(odd, even, steps=steps)["median"]})  # fmt: skip
    states = np.array([r["states"] for r in rows], float)
    cost = np.array([r["numpy_step_us_median"] for r in rows])
    exponent = float(np.polyfit(np.log(states[-3:]), np.log(cost[-3:]), 1)[0])
    model = FiniteStateModel(12, 8)
    points_rows = []
    rng = np.random.default_rng(2)
    for n in (8, 64, 512) if quick else (8, 64, 512, 2048):
        pts = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n), -rng.uniform(0, 1.5, n)])
        fmap = FieldMap(model, pts, in_plane=False, downstream=False)
        a_c, a_s = np.ones(model.cos.size), np.ones(model.sin.size)
        t0 = time.perf_counter()
        reps = 200
        for _ in range(reps):
            fmap.velocity(a_c, a_s, 0.3)
        points_rows.append({"points": n, "field_us": 1e6 * (time.perf_counter() - t0) / reps})
    p = np.array([r["points"] for r in points_rows], float)
    c = np.array([r["field_us"] for r in points_rows])
    p_exp = float(np.polyfit(np.log(p[-2:]), np.log(c[-2:]), 1)[0])
    del CORE_PROBES, disk_grid
    return {"truncations": rows, "step_cost_exponent_in_states": exponent, "points": points_rows,
            "field_cost_exponent_in_points": p_exp}  # fmt: skip


def exact_versus_finite_state() -> dict:
    """Cost per point and agreement of the finite-state field with the exact solution (χ = 30°, steady, elliptic)."""
    from inflow_core.exact import exact_velocity
    from inflow_core.loading import Loading
    from inflow_core.model import FiniteStateModel
    from inflow_core.outputs import FieldMap

    x = np.linspace(-2, 2, 41)
    pts = np.vstack([np.column_stack([x, 0 * x, np.full_like(x, z)]) for z in (0.0, -0.5, -1.0)])
    chi = math.radians(30)
    t0 = time.perf_counter()
    ex = exact_velocity(pts, Loading.elliptic(), chi).velocity
    exact_us = 1e6 * (time.perf_counter() - t0) / len(pts)
    model = FiniteStateModel(12, 8)
    fmap = FieldMap(model, pts)
    a_c, a_s = model.steady_linear(*model.tau_from_loading(Loading.elliptic()), chi)
    t0 = time.perf_counter()
    for _ in range(100):
        fs = fmap.velocity(a_c, a_s, chi)
    fs_us = 1e6 * (time.perf_counter() - t0) / 100 / len(pts)
    rms = float(np.sqrt(np.mean((fs[:, 2] - ex[:, 2]) ** 2)) / np.max(np.abs(ex[:, 2])))
    return {"exact_point_us": exact_us, "finite_state_point_us": fs_us, "exact_over_finite_state": exact_us / fs_us,
            "finite_state_w_rms_pct": 100 * rms}  # fmt: skip


def rotor(quick: bool, jsbsim_frame_us: float | None, fmu_cache: Path) -> dict:
    """The rotor FMU's figures (rotor_bench.py), its builds from ``fmu_cache``."""
    with tempfile.TemporaryDirectory() as tmp:
        return rotor_figures(quick, jsbsim_frame_us, compile_host(Path(tmp) / "host3"), Path(tmp), fmu_cache)


def full(quick: bool = False, fmu_cache: Path = Path("build") / "fmu") -> dict:
    from inflow_core.cli.bench import run_bench as core_bench
    from inflow_core.model import FiniteStateModel

    figures = {"machine": None}
    load_start = os.getloadavg()[0]  # the machine is shared: the run's figures move with it
    core = core_bench(quick)
    figures["machine"] = core.pop("machine")
    figures.update(core)
    figures.update(run_bench(quick))
    if not quick:  # the rotor FMUs and the ground's (12, 8) tables take minutes to build (cached after the first run)
        figures.update(rotor(quick, figures.get("jsbsim_frame_us_median"), fmu_cache))
        figures.update(ground_bench(20000, figures["inflow_step_c_us_median"], fmu_cache))
    figures["exact_vs_finite_state"] = exact_versus_finite_state()
    figures["scaling"] = scaling(quick)
    m = FiniteStateModel(12, 8)
    flops = flops_per_step(m, 64, len(PROBES))
    peak = peak_gflops(800 if quick else 1500)
    figures["flops_per_step"] = flops
    figures["machine_peak_gflops"] = peak
    figures["c_step_fraction_of_peak"] = flops / (figures["inflow_step_c_us_median"] * 1e-6) / (peak * 1e9)
    figures["numpy_step_fraction_of_peak"] = flops / (figures["numpy_step_us_median"] * 1e-6) / (peak * 1e9)
    # with one wake probe below the disk: the 1.5 s history of states and loads is part of every instance
    wake = FmuSpec(odd=12, even=8, step_s=1 / 120, probes=(*PROBES, Probe("tail", -7.0, 0.3, 1.0)))
    figures["fmu_instance_bytes_with_wake_history"] = instance_bytes(wake)
    from .peers import dynbem_steps

    figures["peers"] = {"dynbem": dynbem_steps(quick)}  # None where not installed (pip install rotor-inflow[peers])
    figures["load_average"] = {"start": load_start, "end": os.getloadavg()[0]}
    return figures


def instance_bytes(spec) -> int:
    """The whole state of one FMU instance (what serialisation copies): model states, buffers, inputs, outputs."""
    with tempfile.TemporaryDirectory() as tmp:
        return serialized_bytes(build_fmu(spec, Path(tmp) / "m.fmu"))


def serialized_bytes(path: Path) -> int:
    """The serialised state of one initialised instance of the FMU at ``path``."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(path)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="rotor_inflow")
    fmu.instantiate()
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    size = len(fmu.serializeFMUState(fmu.getFMUState()))
    fmu.freeInstance()
    return size


def plot(figures: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sc = figures["scaling"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    states = [r["states"] for r in sc["truncations"]]
    axes[0].loglog(states, [r["numpy_step_us_median"] for r in sc["truncations"]], "o-")
    for r in sc["truncations"]:
        axes[0].annotate(f"({r['odd']},{r['even']})", (r["states"], r["numpy_step_us_median"]), fontsize=8)
    axes[0].set_xlabel("states (cos + sin)")
    axes[0].set_ylabel("numpy step [µs]")
    axes[0].set_title(f"step cost ~ states^{sc['step_cost_exponent_in_states']:.2f}")
    axes[1].loglog([r["points"] for r in sc["points"]], [r["field_us"] for r in sc["points"]], "o-")
    axes[1].set_xlabel("output points")
    axes[1].set_ylabel("field evaluation [µs]")
    axes[1].set_title(f"field cost ~ points^{sc['field_cost_exponent_in_points']:.2f}")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = out / "bench_scaling.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def run(args) -> str:
    """One run into args.out (bench.json, bench.md, bench_scaling.png); returns the table (docs/performance.md's)."""
    figures = full(args.quick, args.fmu_cache)
    args.out.mkdir(parents=True, exist_ok=True)
    table = markdown(figures)
    (args.out / "bench.json").write_text(json.dumps(figures, indent=2))
    (args.out / "bench.md").write_text(table)
    png = plot(figures, args.out)
    if args.json:
        print(json.dumps(figures))
    else:
        for k, v in figures.items():
            if isinstance(v, float):
                print(f"{k}: {v:.3f}")
    print(f"wrote {args.out / 'bench.json'}, {args.out / 'bench.md'} and {png}", file=sys.stderr)
    return table
