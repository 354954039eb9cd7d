"""One frame of the coupling: JSBSim's state → the FMU's inputs (SI) → doStep → the aircraft's downwash inputs.

Order within a frame (``Coupling.frame``): read the aircraft's state at t (after the previous ``fdm.run()``), step
the FMU over [t, t + dt] with those inputs held, write the FMU's wake at the horizontal tail into the bridge
properties, then JSBSim runs [t, t + dt] with it.  The FMU's inputs therefore lag the aircraft by at most one frame
(zero-order hold): the one frame of explicit delay.

What drives what:
* FMU inputs: rotor speed, density, the air's velocity at the hub (hub axes), FGRotor's thrust, and its hub moments
  from flapping with hinge offset, M = ½ e N_b Ω² M_β (b1s, a1s) ([SH79] eq. 43 as FGRotor::body_moments): in
  steady flapping the disk's aerodynamic moments equal the moments the hub passes on.
* The downwash angles θ_dw, φ_dw and the dynamic-pressure speed of the horizontal tail (the ah1s's downwash
  channel) and of the wing (a second channel of the derived aircraft, ``aircraft.py``) from the FMU's induced
  velocity at each (``units.downwash_angles``), in place of FGRotor's uniform v_i; and the fin's yawing moment from
  the sideslip and dynamic pressure of its local flow (a third channel of the derived aircraft).
* ``mode="identity"`` writes FGRotor's own downwash instead (the stock aircraft, one frame late): the check that the
  coupling itself changes nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from rotor_inflow_fmu.generate import FmuSpec, Probe
from rotor_inflow_fmu.variables import INPUTS as FMU_INPUTS
from rotor_inflow_fmu.variables import OUTPUTS as FMU_OUTPUTS

from inflow_core.errors import InflowRuntimeError

from .aircraft import RotorGeometry
from .units import (
    FT_M,
    LBF_N,
    LBFFT_NM,
    RPM_RAD_S,
    SLUG_FT3_KG_M3,
    HubFrame,
    air_velocity_at_point_body,
    body_to_hub_point,
    downwash_angles,
    freestream_hub,
    hub_frame,
    hub_to_body,
    structural_to_body_m,  # fmt: skip
)

PROBES = ("wing", "htail", "fin")


class BridgeError(InflowRuntimeError):
    """The coupled run cannot go on; the message names the call that failed."""


def frame_of(geom: RotorGeometry) -> HubFrame:
    return hub_frame(geom.hub_in, geom.cg_in, geom.shaft_pitch_deg)


def probe_body_m(geom: RotorGeometry) -> dict[str, np.ndarray]:
    """The surfaces' positions relative to the CG, body axes [m]."""
    where = {"wing": geom.wing_in, "htail": geom.htail_in, "fin": geom.fin_in}
    return {k: structural_to_body_m(where[k], geom.cg_in) for k in PROBES}


def fmu_spec(geom: RotorGeometry, odd: int = 12, even: int | None = 8, step_s: float = 0.001, grid_radii: int = 8,
             grid_azimuths: int = 8) -> FmuSpec:  # fmt: skip
    """The FMU for this aircraft: its radius and rpm, the three surfaces as probes (hub frame [m]) and the disk
    grid (the blade-element rotor reads its elements' inflow from it)."""
    frame = frame_of(geom)
    probes = tuple(Probe(name, *(float(c) for c in body_to_hub_point(frame, r))) for name, r in
                   probe_body_m(geom).items())  # fmt: skip
    return FmuSpec(odd=odd, even=even, step_s=step_s, radius_m=geom.radius_ft * FT_M,
                   default_rotor_speed=geom.nominal_rpm * RPM_RAD_S, probes=probes, grid_radii=grid_radii,
                   grid_azimuths=grid_azimuths)  # fmt: skip


class FmuRotor:
    """The FMU through fmpy's FMI 3 API, with its value references resolved once."""

    def __init__(self, path, instance_name: str = "rotor") -> None:
        self.path = str(path)
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        missing = [n for n in (*FMU_INPUTS, *FMU_OUTPUTS) if n not in self.vr]
        if missing:
            raise BridgeError(f"the FMU {path} lacks the variables {missing}")
        self.probe_vrs = {p: [self.vr[f"{p}_{c}"] for c in "uvw"] for p in PROBES if f"{p}_u" in self.vr}
        if set(self.probe_vrs) != set(PROBES):
            raise BridgeError(f"the FMU {path} lacks the probes {sorted(set(PROBES) - set(self.probe_vrs))}")
        self.step_s = float(self.md.coSimulation.fixedInternalStepSize)
        disk = next(v for v in self.md.modelVariables if v.name == "disk_inflow")
        self.n_disk = int(disk.dimensions[0].start) if disk.dimensions else 1
        self.read_disk = False  # the blade-element coupling reads the disk grid every frame
        self.initializing = False  # in initialisation mode (enter_initialization until exit_initialization)
        self.rotation_sense = 1.0  # the parameter's value at the last enter_initialization
        self._in = [self.vr[n] for n in FMU_INPUTS]
        self._out = [self.vr[n] for n in FMU_OUTPUTS] + [v for p in PROBES for v in self.probe_vrs[p]]
        ident = self.md.coSimulation.modelIdentifier
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=extract(str(path)), modelIdentifier=ident,
                             instanceName=instance_name)  # fmt: skip
        self._call("fmi3InstantiateCoSimulation", self.fmu.instantiate)

    def _call(self, name: str, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # fmpy raises on fmi3Error / fmi3Fatal
            raise BridgeError(f"{name} failed: {exc}") from exc

    def enter_initialization(self, rotation_sense: float = 1.0) -> None:
        """Initialisation mode with this rotation sense (already in it: the parameter set again; a trim repeated
        at another altitude, ``sim.trim_initial``)."""
        if not self.initializing:
            self._call("fmi3EnterInitializationMode", lambda: self.fmu.enterInitializationMode(startTime=0.0))
        self._call("fmi3SetFloat64", self.fmu.setFloat64, [self.vr["rotation_sense"]], [rotation_sense])
        self.initializing = True
        self.rotation_sense = rotation_sense

    def restart(self, inputs: dict[str, float]) -> dict:
        """From any mode: reset, then start at t = 0 from the steady state of these inputs (step mode after)."""
        if not self.initializing:
            self._call("fmi3Reset", self.fmu.reset)
            self.enter_initialization(self.rotation_sense)
        return self.exit_initialization(inputs)

    def preview(self, inputs: dict[str, float]) -> dict:
        """In initialisation mode: the FMU's steady state of these inputs (its initial unknowns)."""
        self._set_inputs(inputs)
        return self.outputs()

    def exit_initialization(self, inputs: dict[str, float]) -> dict:
        self._set_inputs(inputs)
        self._call("fmi3ExitInitializationMode", self.fmu.exitInitializationMode)
        self.initializing = False
        return self.outputs()

    def _set_inputs(self, inputs: dict) -> None:
        self._call("fmi3SetFloat64", self.fmu.setFloat64, self._in, [inputs[n] for n in FMU_INPUTS])
        if "tau" in inputs:  # the loads of every odd state (the blade-element rotor), an FMI 3 array
            self._call("fmi3SetFloat64", self.fmu.setFloat64, [self.vr["tau"]], list(inputs["tau"]))

    def step(self, t: float, dt: float, inputs: dict[str, float]) -> dict:
        self._set_inputs(inputs)
        try:
            self.fmu.doStep(t, dt)
        except Exception as exc:
            raise BridgeError(f"fmi3DoStep(t = {t:.6f} s, dt = {dt:g} s) failed: {exc}") from exc
        return self.outputs()

    def outputs(self) -> dict[str, float | tuple[float, float, float]]:
        """The scalar outputs by name and each probe's (u, v, w) [m/s, hub axes]."""
        y = self._call("fmi3GetFloat64", self.fmu.getFloat64, self._out)
        out: dict = dict(zip(FMU_OUTPUTS, y[: len(FMU_OUTPUTS)], strict=True))
        k = len(FMU_OUTPUTS)
        for i, p in enumerate(PROBES):
            out[p] = tuple(y[k + 3 * i : k + 3 * i + 3])
        if self.read_disk:  # the induced velocity on the disk grid [m/s, down the shaft] (FMI 3 array)
            out["disk_inflow"] = self._call("fmi3GetFloat64", self.fmu.getFloat64, [self.vr["disk_inflow"]],
                                            self.n_disk)  # fmt: skip
        return out

    def get_state(self):
        """The FMU's whole state (fmi3GetFMUState): ``set_state`` returns it there bit for bit."""
        return self._call("fmi3GetFMUState", self.fmu.getFMUState)

    def set_state(self, state, free: bool = True) -> None:
        self._call("fmi3SetFMUState", self.fmu.setFMUState, state)
        if free:
            self._call("fmi3FreeFMUState", self.fmu.freeFMUState, state)

    def close(self) -> None:
        close_slave(self.fmu)


def close_slave(fmu) -> None:
    """Terminate and free an fmpy slave (the inflow FMU's and the rotor FMU's)."""
    try:
        fmu.terminate()
    except Exception:  # noqa: BLE001 - terminate after an error may itself fail; freeing must still happen
        pass
    fmu.freeInstance()


@dataclass
class Nodes:
    """Cached JSBSim property nodes (a node access costs ~80 ns, a string lookup ~100 ns and a parse)."""

    fdm: object

    def __post_init__(self) -> None:
        pm = self.fdm.get_property_manager()

        def node(name: str):
            n = pm.get_node(name, False)
            if n is None:
                raise BridgeError(f"JSBSim has no property {name!r}")
            return n

        self.uvw = [node(f"velocities/{c}-aero-fps") for c in "uvw"]
        self.pqr = [node(f"velocities/{c}-aero-rad_sec") for c in "pqr"]
        self.rho = node("atmosphere/rho-slugs_ft3")
        self.rpm = node("propulsion/engine/rotor-rpm")
        self.thrust = node("propulsion/engine/thrust-lbs")
        self.a1s = node("propulsion/engine/a1-rad")
        self.b1s = node("propulsion/engine/b1-rad")
        self.vt = node("velocities/vt-fps")
        self.fg = {k: node(f"propulsion/engine/{k}") for k in ("theta-downwash-rad", "phi-downwash-rad", "vi-fps",
                                                                 "induced-inflow-ratio")}  # fmt: skip
        self.out = {k: node(f"bridge/{k}") for k in ("theta-downwash-rad", "phi-downwash-rad", "vi-fps")}
        self.wing = {k: node(f"bridge/{k}") for k in ("theta-downwash-wing-rad", "phi-downwash-wing-rad",
                                                       "vi-wing-fps")}  # fmt: skip
        self.fin = (node("bridge/beta-fin-rad"), node("bridge/qbar-fin-psf"))
        self.beta, self.qbar = node("aero/beta-rad"), node("aero/qbar-psf")


class Coupling:
    def __init__(self, fdm, fmu: FmuRotor | None, geom: RotorGeometry, mode: str = "fmu") -> None:
        if mode not in ("fmu", "identity"):
            raise BridgeError(f"coupling mode {mode!r}: allowed 'fmu' or 'identity'")
        if mode == "fmu" and fmu is None:
            raise BridgeError("coupling mode 'fmu' needs an FMU")
        self.fdm, self.fmu, self.geom, self.mode = fdm, fmu, geom, mode
        self.nodes = Nodes(fdm)
        self.frame_hub = frame_of(geom)
        self.r_body = probe_body_m(geom)
        self.last: dict = {}  # the FMU's outputs (FmuRotor.outputs)
        #: the trim's settling (trim.residual): frames per evaluation (None: trim.SETTLE_FRAMES) and the frames
        #: its residual is averaged over; FGRotor's loads are steady, so one frame does
        self.settle_frames: int | None = None
        self.residual_frames = 1

    def begin_settle(self) -> None:
        """Before each trim evaluation (trim.residual): nothing to reset for FGRotor."""

    def main_rotor_power_ftlbf_s(self) -> float:
        """Q Ω of the main rotor [ft·lbf/s]: FGRotor's torque at its speed."""
        n = self.nodes
        return self.fdm["propulsion/engine/torque-lbsft"] * n.rpm.get_double_value() * RPM_RAD_S

    def fmu_inputs(self) -> dict[str, float]:
        """The FMU's inputs from the aircraft's current state, SI (the one conversion, units.py)."""
        n = self.nodes
        uvw = [x.get_double_value() for x in n.uvw]
        pqr = [x.get_double_value() for x in n.pqr]
        omega = n.rpm.get_double_value() * RPM_RAD_S
        f = freestream_hub(self.frame_hub, uvw, pqr)
        g = self.geom
        # hub moments of the offset hinge ([SH79] eq. 43, FGRotor::body_moments) [lbf·ft → N·m]
        mf = 0.5 * g.hinge_offset_ft * g.blades * omega * omega * g.blade_mass_moment_slugft
        return {
            "rotor_speed": omega, "air_density": n.rho.get_double_value() * SLUG_FT3_KG_M3,
            "freestream_x": float(f[0]), "freestream_y": float(f[1]), "freestream_z": float(f[2]),
            "thrust": n.thrust.get_double_value() * LBF_N,
            "roll_moment": mf * n.b1s.get_double_value() * LBFFT_NM,
            "pitch_moment": mf * n.a1s.get_double_value() * LBFFT_NM,
        }  # fmt: skip

    def begin_trim(self, rotation_sense: float = 1.0) -> None:
        """Before trimming: the FMU in initialisation mode, so that each trim frame sees its steady state."""
        if self.fmu is not None:
            self.fmu.enter_initialization(rotation_sense)

    def trim_frame(self) -> None:
        """One settling frame of the trim: the FMU's steady state of the current inputs drives the aircraft."""
        if self.fmu is not None:
            self.last = self.fmu.preview(self.fmu_inputs())
        self._write()

    def start(self) -> None:
        """After the trim: the FMU starts from the steady state of the trimmed aircraft."""
        if self.fmu is not None:
            self.last = self.fmu.exit_initialization(self.fmu_inputs())
        self._write()

    def frame(self, t: float, dt: float) -> dict:
        """Step the FMU over the frame and write the aircraft's downwash inputs (before ``fdm.run()``)."""
        if self.fmu is not None:
            self.last = self.fmu.step(t, dt, self.fmu_inputs())
        self._write()
        return self.last

    def _write(self) -> None:
        n = self.nodes
        if self.mode == "identity" or self.fmu is None:  # FGRotor's one downwash, for the tail and the wing
            for (k, node), w in zip(n.out.items(), n.wing.values(), strict=True):
                v = n.fg[k].get_double_value()
                node.set_double_value(v)
                w.set_double_value(v)
            n.fin[0].set_double_value(n.beta.get_double_value())  # and the free stream at the fin
            n.fin[1].set_double_value(n.qbar.get_double_value())
            return
        uvw = [x.get_double_value() for x in n.uvw]
        pqr = [x.get_double_value() for x in n.pqr]
        vt = n.vt.get_double_value()
        for probe, nodes in (("htail", n.out), ("wing", n.wing)):
            air = air_velocity_at_point_body(uvw, pqr, self.r_body[probe])
            theta, phi, speed = downwash_angles(air, hub_to_body(self.frame_hub, self.last[probe]))
            # aero/downwash-qbar-psf = ½ρ(v_i + V_t)²: v_i such that v_i + V_t is the local speed at the surface
            for node, v in zip(nodes.values(), (theta, phi, speed / FT_M - vt), strict=True):
                if not math.isfinite(v):
                    raise BridgeError(f"the {probe} downwash is not finite at this frame")
                node.set_double_value(v)
        # the fin: sideslip of the local flow a (the air relative to the fin, induced velocity included) as JSBSim's
        # β = atan2(v, sqrt(u² + w²)) of the aircraft's velocity −a, and its dynamic pressure ½ρ|a|²
        a = [x + y for x, y in zip(air_velocity_at_point_body(uvw, pqr, self.r_body["fin"]),
                                   hub_to_body(self.frame_hub, self.last["fin"]), strict=True)]  # fmt: skip
        beta = math.atan2(-a[1], math.hypot(a[0], a[2]))
        qbar = 0.5 * n.rho.get_double_value() * (a[0] ** 2 + a[1] ** 2 + a[2] ** 2) / (FT_M * FT_M)
        if not (math.isfinite(beta) and math.isfinite(qbar)):
            raise BridgeError("the fin's local flow is not finite at this frame")
        n.fin[0].set_double_value(beta)
        n.fin[1].set_double_value(qbar)
