"""The benchmark table of docs/performance.md (and results/bench.md), from the figures of one ``python -m bench``
run."""

from __future__ import annotations


def _num(v) -> str:
    return "—" if v is None else f"{v:.3g}"


def _row(what: str, median, p99, unit: str, note: str) -> str:
    return f"| {what} | {_num(median)} | {_num(p99)} | {unit} | {note} |"


def _ground(f: dict) -> list[str]:
    """The ground's rows (bench.ground_bench; absent with --quick)."""
    if "ground_step_c_us_median" not in f:
        return []
    return [_row("C doStep, ground 1 R below (`--ground`)", f["ground_step_c_us_median"], None, "µs",
                 f"the same with the ground's image, maps cached: {f['ground_step_over_no_ground']:.2f}× the step "
                 f"without it in the same build and run ({f['ground_off_step_c_us_median']:.3g} µs)"),
            _row("C doStep, ground rising 2 m/s", f["ground_ramp_step_c_us_median"], None, "µs",
                 f"new maps every step (a takeoff): {f['ground_ramp_step_over_no_ground']:.2f}× the step without "
                 "it")]  # fmt: skip


def _peers(f: dict) -> list[str]:
    dyn = (f.get("peers") or {}).get("dynbem")
    if not dyn:
        return ["| dynbem | — | — | µs | not installed (`pip install rotor-inflow[peers]`) |"]
    v = dyn["version"]
    return [
        _row(f"dynbem {v} Pitt–Peters step", dyn["dynbem_pitt_peters_step_us_median"],
             dyn["dynbem_pitt_peters_step_us_p99"], "µs", "blade elements + 3 inflow states + hub loads; no field"),
        _row(f"dynbem {v} free-vortex (VPM) step", dyn["dynbem_vpm_step_us_median"], dyn["dynbem_vpm_step_us_p99"],
             "µs", "vortex particles; no field velocities exposed"),
    ]  # fmt: skip


def _scaling(sc: dict) -> list[str]:
    lines = ["", "| truncation | states | numpy step [µs] |", "|---|---|---|"]
    for r in sc["truncations"]:
        lines.append(f"| ({r['odd']}, {r['even']}) | {r['states']} | {r['numpy_step_us_median']:.3g} |")
    points = ", ".join(f"{r['points']}: {r['field_us']:.3g} µs" for r in sc["points"])
    lines += ["", f"Step cost ∝ states^{sc['step_cost_exponent_in_states']:.2f}; field cost ∝ "
                  f"points^{sc['field_cost_exponent_in_points']:.2f} ({points})."]  # fmt: skip
    return lines


def _rotor(f: dict) -> list[str]:
    """The rotor FMU's rows (bench/rotor_bench.py): each internal step, the Python blade elements, the ratio."""
    if "rotor_steps" not in f:
        return []
    frame = f.get("jsbsim_frame_us_median")
    lines = []
    for r in f["rotor_steps"]:
        h = r["internal_step_s"]
        step = "1 ms" if abs(h - 1e-3) < 1e-12 else f"1/{round(1 / h)} s"
        chosen = " (the bridge's)" if h == f["rotor_step_internal_s"] else ""
        ratio = f"{r['over_jsbsim_frame']:.3g} JSBSim frames; " if r.get("over_jsbsim_frame") else ""
        n = r["internal_steps_per_frame"]
        lines.append(_row(f"rotor FMU doStep of a 120 Hz frame, internal step {step}{chosen}", r["c_us_median"],
                          r["c_us_p99"], "µs",
                          f"{ratio}{n} internal step{'s' if n > 1 else ''}; hover trim against h → 0: "
                          f"collective {r['collective_error_pct_travel']:+.2g} % of travel, power "
                          f"{r['power_error_pct']:+.2g} %"))  # fmt: skip
    py_ratio = f"{f['python_blade_rotor_over_jsbsim_frame']:.3g} JSBSim frames, " if frame else ""
    lines.append(_row("Python blade elements of a 120 Hz frame", f["python_blade_rotor_step_us_median"],
                      f["python_blade_rotor_step_us_p99"], "µs",
                      f"`rotor_be.BladeRotor.step` (`--rotor blade-element`): {py_ratio}"
                      f"{f['python_blade_rotor_over_rotor_step']:.3g}× the rotor FMU's frame"))  # fmt: skip
    return lines


def _rotor_note(f: dict) -> list[str]:
    if "rotor_steps" not in f:
        return []
    lim = f["rotor_hover_limit"]
    return ["", f"Rotor FMU: {f['rotor_case']}.  `rotor_step_c_us_median` is the internal step "
                f"{f['rotor_step_internal_s']:.4g} s ({f['rotor_step_choice']}: hover-trim collective within ±5 % "
                f"of its {lim['collective_travel_rad']:.2f} rad travel and power within ±10 % of the limit h → 0, "
                f"θ_0 = {lim['theta_0_rad']:.4f} rad and {lim['shaft_power_w'] / 1e3:.0f} kW at "
                f"{lim['hub_thrust_n'] / 1e3:.1f} kN, Richardson from the two finest steps)."]  # fmt: skip


#: the targets the table's run is checked against: (what, figure, limit, unit); issue 18 for the rotor FMU's
TARGETS = (
    ("C step", "inflow_step_c_us_median", 10.0, "µs"),
    ("C step", "c_step_over_jsbsim_frame", 1.0, "JSBSim frame"),
    ("step through fmpy", "fmpy_step_us_median", 30.0, "µs"),
    ("numpy core step", "numpy_step_us_median", 100.0, "µs"),
    ("instantiate + initialise", "instantiate_initialize_ms_median", 5.0, "ms"),
    ("rotor FMU frame", "rotor_step_over_jsbsim_frame", 3.0, "JSBSim frames"),
)


def _ratios_and_targets(f: dict) -> list[str]:
    """The medians over the same run's JSBSim frame, and each target met or not in this run."""
    frame = f.get("jsbsim_frame_us_median")
    if not frame:
        return []
    names = (("C step", "inflow_step_c_us_median"), ("through fmpy", "fmpy_step_us_median"),
             ("numpy core", "numpy_step_us_median"), ("rotor FMU frame", "rotor_step_c_us_median"),
             ("Python blade elements", "python_blade_rotor_step_us_median"))  # fmt: skip
    ratios = ", ".join(f"{n} {f[k] / frame:.3g}" for n, k in names if f.get(k) is not None)
    met = [f"{n} ≤ {lim:g} {u}: {'met' if f[k] <= lim else 'not met'} ({f[k]:.3g})" for n, k, lim, u in TARGETS
           if f.get(k) is not None]  # fmt: skip
    return ["", f"In JSBSim frames ({frame:.3g} µs in this run): {ratios}.  Targets: {'; '.join(met)}."]


def markdown(f: dict) -> str:
    """One run, one machine: compare the ratios within it (the machines are shared and noisy)."""
    m, ex = f.get("machine") or {}, f["exact_vs_finite_state"]
    cheaper = (f"{ex['exact_over_finite_state']:.0f}× cheaper; w RMS error {ex['finite_state_w_rms_pct']:.2f} % "
               "of the peak")
    peak = (f"C step at {100 * f['c_step_fraction_of_peak']:.1f} % of this machine's matmul peak "
            f"({f['machine_peak_gflops']:.0f} GFLOP/s)")  # fmt: skip
    la = f.get("load_average")
    load = f", load average {la['start']:.1f} to {la['end']:.1f}" if la else ""
    lines = [
        f"One run of `make bench` (python {m.get('python')}, numpy {m.get('numpy')}, {m.get('cpus')} CPUs{load}; "
        f"{f['case']}).",
        "",
        "| what | median | p99 | unit | what it computes |",
        "|---|---|---|---|---|",
        _row("C doStep from a C host (no Python)", f["inflow_step_c_us_median"], f["inflow_step_c_us_p99"], "µs",
             "136 states, 64 disk points, 8 probes above the disk"),
        *_ground(f),
        _row("doStep through fmpy", f["fmpy_step_us_median"], f["fmpy_step_us_p99"], "µs",
             "the same, plus fmpy's ctypes call"),
        _row("numpy core step", f["numpy_step_us_median"], f["numpy_step_us_p99"], "µs",
             "the same step and outputs in inflow_core"),
        _row("JSBSim AH-1S frame", f.get("jsbsim_frame_us_median"), f.get("jsbsim_frame_us_p99"), "µs",
             "`fdm.run()`: the whole aircraft, FGRotor's uniform lagged inflow included"),
        _row("exact solution per point", ex["exact_point_us"], None, "µs", "convolution integrals, one point"),
        _row("finite-state field per point", ex["finite_state_point_us"], None, "µs", cheaper),
        _row("instantiate + initialise", f["instantiate_initialize_ms_median"], None, "ms", "FMI 3 through fmpy"),
        _row("precompute (12, 8)", f["precompute_ms"], None, "ms", "every matrix of the truncation"),
        _row("FMU build", f["fmu_build_s"], None, "s", "generate + compile"),
        _row("memory per FMU instance", f["fmu_instance_bytes"] / 1024, None, "KiB", "the serialised state"),
        _row("... with a wake probe", f["fmu_instance_bytes_with_wake_history"] / 1024, None, "KiB",
             "the same plus the 1.5 s history of states and loads"),
        _row("floating-point operations per step (between refreshes)", f["flops_per_step"] / 1e3, None, "kflop", peak),
        *_rotor(f),
        *_peers(f),
        *_ratios_and_targets(f),
        *_rotor_note(f),
        *_scaling(f["scaling"]),
    ]  # fmt: skip
    return "\n".join(lines) + "\n"
