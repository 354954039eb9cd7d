"""``rotor-inflow sim SCENARIO``: the AH-1S flown in JSBSim with the inflow FMU stepped every frame.

This module sets a run up and ends it; the parts it joins are each in their own module:

* :func:`prepare`: the aircraft, the main rotor (``rotor_kinds``: FGRotor, the blade elements or the rotor FMU),
  its trim, the rotor-speed model and the AFCS;
* :func:`run`: the output folder, the UDP streams, the frame loop (``loop.FrameLoop``: pacing, the pilot's input of
  ``controls``, the power cut, the rotor, ``fdm.run()``, the budget), the outputs (``frame_outputs``: frames.csv,
  the excursions, FlightGear packets), then ``summary.json`` and the plots.

The run ends at the scenario's duration, at a budget miss with ``--on-miss fail``, or when the FMU or JSBSim fails; in
every case what was recorded is saved with ``summary.json`` (its ``exit_reason`` says which) and the plots.
"""

from __future__ import annotations

import csv  # noqa: F401 - the module frame_outputs writes frames.csv with, reachable as sim.csv (tests patch it)
import gc
import json
import math
import tempfile
import time
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path

import jsbsim

from inflow_core.errors import InflowConfigError, InflowRuntimeError
from inflow_core.progress import progress

from .aircraft import BRIDGE_ROTORS, DERIVED, derive, rotor_geometry
from .budget import BudgetMiss, BudgetMonitor
from .controls import PILOT_COMMANDS, ControlInputs
from .coupling import BridgeError
from .frame_outputs import CSV_FLUSH_S, STATE_COLUMNS, FrameRecorder, fdm_packet
from .ground import GroundFeed, cg_altitude_for_wheel_height, wheel_height_ft
from .loop import FrameLoop, PowerCut, RotorSpeedStep, required_power_ftlbf_s
from .pacing import Pacer, realtime_scheduling
from .pilot import Pilot
from .rotor_fmu_kind import ROTOR_STEP_S
from .rotor_kinds import BE_GRID, MainRotor, cached_fmu, fmu_step_s, make_rotor
from .rotor_speed import RotorSpeed
from .scenario import Scenario
from .units import RPM_RAD_S

__all__ = ["BE_GRID", "CSV_FLUSH_S", "PILOT_COMMANDS", "STATE_COLUMNS", "RunOptions", "cached_fmu", "fmu_step_s",
           "make_fdm", "prepare", "quiet_jsbsim", "required_power_ftlbf_s", "run", "summary_text"]  # fmt: skip


@dataclass
class RunOptions:
    out: Path
    budget_us: float | None = None
    on_miss: str | None = None
    realtime: bool = False
    flightgear: str | None = None
    pilot_udp_port: int | None = None
    odd: int = 12
    even: int | None = 8
    mode: str = "fmu"
    rotor: str = "fgrotor"  # "blade-element", "fmu": the main rotor (rotor_kinds.ROTOR_KINDS; the CLI defaults to fmu)
    rotor_step_s: float = ROTOR_STEP_S  # the rotor FMU's internal step [s] (rotor_fmu_kind)
    fgrotor_hinge_offset_ft: float | None = None  # FGRotor's hinge offset replaced (aircraft.derive; trim_table)
    trim_start: tuple | None = None  # the trim's start (4 trim commands, θ, φ [rad]; None: trim.trim's default)
    #: False: no ground under the main rotor (FGRotor's ground effect off, the rotor FMU fed no ground plane): the
    #: ground-effect flights' reference out of ground effect at the same height (ground_flights.py)
    ground: bool = True
    vrs: str | None = None  # the rotor FMU's mass-flow law (None: momentum theory; inflow_core.vrs.VRS_MODELS)
    duration_s: float | None = None
    progress: bool | None = None  # the trim's and the flight's progress on stderr; None: when it is a terminal
    fmu_cache: Path = field(default_factory=lambda: Path("build") / "fmu")
    clock_ns: object = time.perf_counter_ns


def quiet_jsbsim() -> None:
    """JSBSim's console messages off for every FGFDMExec made after this call: its constructor prints a banner to
    the process's stdout from C++ (where ``--json`` output goes, and where no Python redirection reaches) when
    the debug level, a static of FGJSBBase, is above 0.  Its errors still go to stderr."""
    jsbsim.FGJSBBase().debug_lvl = 0


def make_fdm(root: Path, rate_hz: int):
    quiet_jsbsim()
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(root / "aircraft"))
    fdm.set_dt(1.0 / rate_hz)  # before load_model (JSBSim sizes its filters from it)
    if not fdm.load_model(DERIVED):
        raise BridgeError(f"JSBSim could not load {DERIVED} from {root}")
    return fdm


def _checked_set(fdm, prop: str, value: float) -> None:
    """JSBSim ignores writes to read-only properties and makes a new node for a misspelt name: read back."""
    fdm[prop] = value
    if not math.isclose(fdm[prop], value, rel_tol=1e-12, abs_tol=1e-12):
        raise BridgeError(f"writing {prop} = {value!r} did not take (read back {fdm[prop]!r})")


def _engine_on(fdm) -> None:
    _checked_set(fdm, "propulsion/engine/set-running", 1.0)
    _checked_set(fdm, "fcs/throttle-cmd-norm", 1.0)


def _afcs_on(fdm, result, heading_deg: float) -> None:
    """The AH-1S AFCS's attitude hold about the trimmed attitude and heading, all three channels on."""
    # theta and phi through trim_control's manual inputs: it writes ap/afcs/{theta,phi}-trim-rad every frame
    _checked_set(fdm, "ap/afcs/manual/theta-trim-rad", result.theta_rad)
    _checked_set(fdm, "ap/afcs/manual/phi-trim-rad", result.phi_rad)
    _checked_set(fdm, "ap/afcs/psi-trim-rad", math.radians(heading_deg))
    # the roll and pitch channels also feed back the stick from its trimmed position (systems/afcs.xml)
    _checked_set(fdm, "ap/afcs/longitudinal-trim", fdm["fcs/longitudinal-gain"])
    _checked_set(fdm, "ap/afcs/lateral-trim", fdm["fcs/lateral-gain"])
    for ch in ("roll", "pitch", "yaw"):
        _checked_set(fdm, f"ap/afcs/{ch}-channel-active-norm", 1.0)


#: a trim at a scenario's wheel height is repeated at the CG's altitude of its attitude until that altitude moves by
#: at most this [ft] (3 mm: the hover's power changes by about 1e-4 of itself over it in ground effect)
WHEEL_HEIGHT_TOLERANCE_FT = 0.01
#: the trims at most: the altitude's dependence on the attitude is weak (the skids' ±5 ft arm about the CG), so each
#: repetition shrinks the change by the attitude's change with height, and two have sufficed
WHEEL_HEIGHT_TRIMS = 4


def trim_initial(fdm, main: MainRotor, ic):
    """The rotor's trim at the scenario's initial state.  With ``wheel_height_ft`` the CG's altitude is that which
    puts the lowest gear contact that high above the terrain at the trimmed attitude (``ground.py``): trimmed at the
    altitude of the last attitude (level first) until it moves by at most :data:`WHEEL_HEIGHT_TOLERANCE_FT`."""
    if ic.wheel_height_ft is None:
        return main.trim(ic)
    theta = phi = 0.0
    x0 = None
    for _ in range(WHEEL_HEIGHT_TRIMS):
        altitude = cg_altitude_for_wheel_height(fdm, ic.wheel_height_ft, theta, phi)
        result = main.trim(replace(ic, altitude_ft=altitude), x0=x0)
        theta, phi = result.theta_rad, result.phi_rad
        x0 = [*result.controls, theta, phi]
        if abs(cg_altitude_for_wheel_height(fdm, ic.wheel_height_ft, theta, phi) - altitude) <= \
                WHEEL_HEIGHT_TOLERANCE_FT:  # fmt: skip
            return replace(result, altitude_ft=altitude, wheel_height_ft=wheel_height_ft(fdm))
    raise BridgeError(f"no trim with the wheels {ic.wheel_height_ft:g} ft above the terrain: the CG's altitude "
                      f"still moved by over {WHEEL_HEIGHT_TOLERANCE_FT} ft after {WHEEL_HEIGHT_TRIMS} trims")


def prepare(scenario: Scenario, opts: RunOptions, workdir: Path):
    """Aircraft, main rotor, trim: the aircraft trimmed at the scenario's initial condition, the rotor (and its FMU)
    at its steady state; returns (fdm, the main rotor, the trim result, the rotor-speed model or None).

    The derived aircraft always dictates the rotor speed (``ExternalRPM``): fixed at nominal with ``fixed_rpm``,
    otherwise from the bridge's rotor-speed model and governor (``rotor_speed.RotorSpeed``), started at the trimmed
    power.  The trim itself is at the nominal speed.
    """
    geom = rotor_geometry()
    ic = scenario.initial
    if opts.rotor in BRIDGE_ROTORS and opts.mode != "fmu":  # before the aircraft is derived: a usage error
        raise BridgeError(f"the {opts.rotor} rotor needs the FMU's inflow (--coupling fmu)")
    fdm = make_fdm(derive(workdir, fixed_rpm=True, rotor=opts.rotor, hinge_offset_ft=opts.fgrotor_hinge_offset_ft,
                          ground_effect=opts.ground), scenario.rate_hz)  # fmt: skip
    _checked_set(fdm, "ic/h-sl-ft", ic.altitude_ft)
    fdm.run_ic()
    _checked_set(fdm, "propulsion/engine/x-rpm-dict", geom.nominal_rpm * geom.gear_ratio)
    _engine_on(fdm)
    main: MainRotor = make_rotor(opts.rotor, fdm, geom, opts, scenario.rate_hz)
    result = trim_initial(fdm, main, ic)
    speed = None
    if not scenario.fixed_rpm:
        speed = RotorSpeed(geom.polar_moment_slugft2, geom.nominal_rpm * RPM_RAD_S, geom.engine_power_hp)
        speed.trim(required_power_ftlbf_s(fdm, main))
    if scenario.afcs:
        _afcs_on(fdm, result, ic.heading_deg)
        main.configure_afcs(lambda prop, value: _checked_set(fdm, prop, value))
    main.start()
    return fdm, main, result, speed


def _open_streams(opts: RunOptions):
    """The UDP streams (--flightgear, --pilot-udp): (sender or None, receiver or None); a bad address or a port out
    of range or taken is an InflowConfigError."""
    from .flightgear import FlightGearSender, PilotInputReceiver, parse_host_port

    sender = receiver = None
    try:
        if opts.flightgear:
            sender = FlightGearSender(*parse_host_port(opts.flightgear))
        if opts.pilot_udp_port is not None:
            receiver = PilotInputReceiver(opts.pilot_udp_port)
    except (ValueError, OSError) as exc:
        if sender is not None:
            sender.close()
        raise InflowConfigError(f"the UDP streams (--flightgear, --pilot-udp): {exc}") from None
    return sender, receiver


def run(scenario: Scenario, opts: RunOptions) -> dict:
    """Fly the scenario; write frames.csv, summary.json and the plots into opts.out; return the summary.

    A failure before the first frame (the aircraft, the FMU, the trim, the output folder, the UDP sockets) raises
    an InflowError and writes nothing into opts.out; a failure in flight ends the run with the frames so far kept
    and the summary's ``exit_reason`` naming it."""
    try:
        opts.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InflowRuntimeError(f"cannot make the output folder {opts.out}: {exc.strerror or exc}") from None
    budget = BudgetMonitor(opts.budget_us if opts.budget_us is not None else scenario.budget_us,
                           opts.on_miss or scenario.on_miss, clock_ns=opts.clock_ns)  # fmt: skip
    duration = opts.duration_s if opts.duration_s is not None else scenario.duration_s
    dt = 1.0 / scenario.rate_hz
    summary: dict = {"scenario": scenario.name, "rate_hz": scenario.rate_hz, "coupling": opts.mode, "rotor": opts.rotor,
                     "truncation": [opts.odd, opts.even], "vrs": opts.vrs}  # fmt: skip
    pacer = recorder = pilot = None
    rt_info: dict = {}
    exit_reason = "completed"
    frames_path = opts.out / "frames.csv"
    with tempfile.TemporaryDirectory(prefix="rotor_inflow_ac_") as work, ExitStack() as stack:
        main = sender = receiver = fh = None
        flying = False  # past the set-up: a failure ends the flight instead of reaching the caller
        try:
            # before the first frame a failure is the caller's error (an InflowError), and no file is written
            sender, receiver = _open_streams(opts)
            try:
                fdm, main, trim_result, speed = prepare(scenario, opts, Path(work))
            except OSError as exc:  # the FMU's cache folder, JSBSim's files
                raise InflowRuntimeError(f"setting up the run: {exc}") from None
            flying = True
            summary["trim"] = trim_result.as_dict()
            summary["fmu"] = main.fmu_path
            if main.report() is not None:
                summary["rotor_fmu"] = main.report()
            if scenario.pilot is not None:
                pilot = Pilot.on_aircraft(scenario.pilot.for_rotor(opts.rotor), fdm, trim_result)
            inputs = ControlInputs(fdm, scenario, udp=receiver, pilot=pilot)
            fh = stack.enter_context(frames_path.open("w", newline=""))
            recorder = FrameRecorder(fh, fdm, PILOT_COMMANDS, ground=GroundFeed(fdm, main.coupling.frame_hub),
                                     power=main.main_rotor_power_ftlbf_s,
                                     thrust=main.main_rotor_thrust_lbf)  # fmt: skip
            n_frames = int(round(duration / dt))
            bar = stack.enter_context(progress(n_frames, f"flight {scenario.name}", opts.progress, unit="frame"))
            if opts.realtime:
                warm = (lambda k: main.warm_up(k * dt, dt)) if main.warms_up else None
                pacer = Pacer(dt, warm=warm)
                rt_info = stack.enter_context(realtime_scheduling())
            loop = FrameLoop(fdm=fdm, dt=dt, rotor=main, inputs=inputs, recorder=recorder, budget=budget,
                             power_cut=PowerCut(scenario.power_off_at_s, speed,
                                                lambda v: _checked_set(fdm, "fcs/throttle-cmd-norm", v)),
                             rotor_speed=RotorSpeedStep(fdm, speed, main, main.geom.gear_ratio) if speed else None,
                             pacer=pacer, sender=sender, packet=fdm_packet, bar=bar,
                             rate_hz=scenario.rate_hz)  # fmt: skip
            # no garbage collection inside the frames: a collection of the long-lived objects costs milliseconds
            # (measured: 4 ms every ~25 frames); the loop allocates little, so it runs after the run instead
            gc.collect()
            gc.freeze()
            gc.disable()
            loop.fly(n_frames)
        except BudgetMiss as exc:
            exit_reason = f"budget miss: {exc}"
        except BridgeError as exc:
            if not flying:
                raise
            exit_reason = f"error: {exc}"
        except OSError as exc:  # the output disk full or gone: what was flushed is kept
            exit_reason = f"error: writing {frames_path} failed: {exc}"
        except KeyboardInterrupt:
            exit_reason = "interrupted"
        finally:
            gc.enable()
            gc.unfreeze()
            try:
                if fh is not None:
                    fh.flush()
            except OSError as exc:
                if exit_reason == "completed":
                    exit_reason = f"error: writing {frames_path} failed: {exc}"
            if main is not None:
                main.close()
            if sender is not None:
                sender.close()
            if receiver is not None:
                receiver.close()
    summary.update(budget.report())
    summary["exit_reason"] = exit_reason
    if recorder is not None:
        summary.update(recorder.excursions.report())
    if pilot is not None:
        summary["pilot"] = pilot.report()
    if pacer is not None:
        summary["realtime"] = {**pacer.report(), **rt_info}
    return _save(summary, opts.out, frames_path if fh is not None else None, budget)


def _save(summary: dict, out: Path, frames_path: Path | None, budget) -> dict:
    """summary.json and the plots (none without a frames.csv of this run: an older one is not plotted)."""
    try:
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        from .plots import write_plots

        summary["plots"] = [str(p) for p in write_plots(frames_path, budget, out)] if frames_path else []
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    except OSError as exc:  # nowhere to save: the summary still reaches the caller (and the CLI prints it)
        summary["save_error"] = f"saving the summary or the plots in {out} failed: {exc}"
    return summary


def summary_text(summary: dict, out: Path) -> str:
    s = summary["inflow_step_us"]
    fits = ", ".join(f"{hz} Hz" for hz in summary.get("fits_frame_rates_hz", [])) or "none"
    fmu = f"FMU: {summary['fmu']}\n" if summary.get("fmu") else ""
    rf = summary.get("rotor_fmu")
    if rf and "lag_1c_deg" in rf:
        fmu += (f"rotor FMU: internal step {1e3 * rf['internal_step_s']:.3g} ms; at the trim the flapping lags the "
                f"cyclic by {rf['lag_1c_deg']:.1f} deg (theta_1c) and {rf['lag_1s_deg']:.1f} deg (theta_1s)\n")
    ex, final = summary.get("excursions"), summary.get("final")
    flight = ""
    if ex is not None and final is not None:
        flight = (f"excursions: |phi| {ex['phi_deg']:.1f} deg, |theta| {ex['theta_deg']:.1f} deg, heading "
                  f"{ex['heading_change_deg']:.1f} deg, altitude {ex['altitude_change_ft']:.1f} ft; final CAS "
                  f"{final['cas_kt']:.1f} kt at {final['altitude_ft']:.0f} ft\n")  # fmt: skip
    return (f"{fmu}{summary['scenario']}: {summary['frames']} frames, exit: {summary['exit_reason']}\n"
            f"{flight}"
            f"inflow step [µs]: p50 {s['p50']:.1f}, p99 {s['p99']:.1f}, p99.9 {s['p999']:.1f}, max {s['max']:.1f}; "
            f"budget {s['budget_us']:g} µs, misses {s['misses']}\n"
            f"whole frame max {summary['frame_us']['max']:.1f} µs: fits {fits}\n"
            f"plots and frames.csv in {out}/")  # fmt: skip
