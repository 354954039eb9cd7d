"""The rotor FMU (blades and inflow in one compiled step: docs/rotor_fmu.md, docs/rotor_physics.md) as the bridge
sees it: its specification from the AH-1S's rotor file, and its FMI 3 calls with their arrays made once.

:func:`rotor_fmu_spec` builds the FMU of ``scenarios/rotors/ah1s.toml`` (what it lacks filled from the installed
JSBSim at run time, ``inflow_core.rotor.load``) with the inflow FMU's three wake probes (wing, horizontal tail, fin:
``coupling.fmu_spec``), so that the downwash coupling reads this FMU's probes and no second inflow FMU runs, and with
the ground plane on (``FmuSpec.ground``: the inputs ``ground_height`` and ``ground_normal_x/y/z``, docs/rotor_fmu.md),
which the bridge feeds from JSBSim's height above the terrain each frame (``ground.GroundFeed``).

:class:`RotorFmu` steps it through fmpy's FMI 3 functions with the value references, the input and output arrays
made once (fmpy's ``setFloat64``/``getFloat64`` build them per call): a frame is one set of the 18 inputs (22 with
the ground), one ``doStep``, one get of the 29 outputs.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3ValueReference
from rotor_inflow_fmu.generate import FmuSpec
from rotor_inflow_fmu.variables import OUTPUTS, ROTOR_INPUTS, ROTOR_OUTPUTS

from inflow_core.rotor.description import RotorDescription
from inflow_core.rotor.load import find_rotor, load_rotor
from inflow_core.vrs import VRS_MODELS

from .aircraft import RotorGeometry
from .coupling import PROBES, BridgeError, close_slave, fmu_spec

#: the shipped rotor file of the AH-1S's main rotor (teetering; docs/rotor.md)
ROTOR_FILE = "ah1s"
#: the FMU's scalar inputs in the order :meth:`RotorFmu.step` takes them
FMU_INPUTS = ("rotor_speed", "air_density", "freestream_x", "freestream_y", "freestream_z", *ROTOR_INPUTS)
#: the ground plane's inputs, after :data:`FMU_INPUTS` when the FMU has them (``FmuSpec.ground``)
GROUND_INPUTS = ("ground_height", "ground_normal_x", "ground_normal_y", "ground_normal_z")
#: its scalar outputs read each frame (the inflow FMU's and the rotor's), then each probe's u, v, w
FMU_OUTPUTS = (*OUTPUTS, *ROTOR_OUTPUTS)
#: the disk grid of the rotor FMU: nothing reads it each frame (the blades take the inflow from the states)
ROTOR_GRID = (8, 8)


def rotor_description(name: str = ROTOR_FILE) -> RotorDescription:
    """The main rotor of the rotor file ``name`` (a shipped name or a path), JSBSim's numbers from the installed
    package."""
    return load_rotor(find_rotor(name))


def rotor_fmu_spec(geom: RotorGeometry, rotor: RotorDescription, odd: int, even: int | None, step_s: float,
                   ground: bool = True) -> FmuSpec:  # fmt: skip
    """The rotor FMU of this rotor with the inflow FMU's three probes (hub frame [m]) and truncation; ``ground``: with
    the ground plane's inputs (the bridge's default: far from the ground the FMU's outputs are those of the
    ground-less FMU to the bit, tests/test_fmu_ground.py)."""
    probes = fmu_spec(geom, odd=odd, even=even, step_s=step_s).probes
    return FmuSpec(odd=odd, even=even, step_s=step_s, probes=probes, grid_radii=ROTOR_GRID[0],
                   grid_azimuths=ROTOR_GRID[1], rotor=rotor, ground=ground)  # fmt: skip


class RotorFmu:
    """The rotor FMU through fmpy's FMI 3 functions (module docstring); inputs as a sequence in :attr:`input_names`
    order (:data:`FMU_INPUTS`, then :data:`GROUND_INPUTS` if the FMU has the ground), outputs as a dict by name with
    each probe's (u, v, w) [m/s, hub axes] under its name."""

    def __init__(self, path, instance_name: str = "rotor", vrs: str | None = None) -> None:
        self.path = str(path)
        md = read_model_description(self.path)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        names = (*FMU_INPUTS, *FMU_OUTPUTS, "trim_revolutions", "trim_tolerance",
                 *(f"{p}_{c}" for p in PROBES for c in "uvw"))  # fmt: skip
        missing = [n for n in names if n not in vr]
        if missing:
            raise BridgeError(f"the FMU {path} is not a rotor FMU with the probes {PROBES}: it lacks {missing}")
        self.vr = vr
        #: whether the FMU has the ground plane's inputs (built with ``FmuSpec.ground``)
        self.ground = all(n in vr for n in GROUND_INPUTS)
        self.input_names = (*FMU_INPUTS, *GROUND_INPUTS) if self.ground else FMU_INPUTS
        self.step_s = float(md.coSimulation.fixedInternalStepSize)
        self.initializing = False
        self.last: dict = {}
        n_in = len(self.input_names)
        out = [vr[n] for n in FMU_OUTPUTS] + [vr[f"{p}_{c}"] for p in PROBES for c in "uvw"]
        self._in_vr = (fmi3ValueReference * n_in)(*(vr[n] for n in self.input_names))
        self._in = (fmi3Float64 * n_in)()
        self._out_vr = (fmi3ValueReference * len(out))(*out)
        self._out = (fmi3Float64 * len(out))()
        self._flags = [fmi3Boolean() for _ in range(3)]
        self._last_time = fmi3Float64()
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(self.path),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)  # fmt: skip
        self._call("fmi3InstantiateCoSimulation", self.fmu.instantiate)
        self._preview_key: tuple | None = None
        #: the mass-flow law: None momentum theory, or one of inflow_core.vrs.VRS_MODELS (the FMU's fixed parameter
        #: vrs_model, 1 + its index: docs/theory.md §7.6), set before initialisation as a fixed parameter must be
        self.vrs = vrs
        if vrs is not None:
            if vrs not in VRS_MODELS:
                raise BridgeError(f"vrs {vrs!r}: allowed None or one of {', '.join(VRS_MODELS)}")
            self._call("fmi3SetFloat64", self.fmu.setFloat64, [vr["vrs_model"]], [1.0 + VRS_MODELS.index(vrs)])

    def _call(self, name: str, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # fmpy raises on fmi3Error / fmi3Fatal
            raise BridgeError(f"{name} failed: {exc}") from exc

    def _set(self, values: Sequence[float]) -> None:
        self._in[:] = values
        n = len(self._in)
        self._call("fmi3SetFloat64", self.fmu.fmi3SetFloat64, self.fmu.component, self._in_vr, n, self._in, n)

    def outputs(self) -> dict:
        n = len(self._out)
        self._call("fmi3GetFloat64", self.fmu.fmi3GetFloat64, self.fmu.component, self._out_vr, n, self._out, n)
        y = self._out[:]
        k = len(FMU_OUTPUTS)
        out = dict(zip(FMU_OUTPUTS, y[:k], strict=True))
        for i, p in enumerate(PROBES):
            out[p] = (y[k + 3 * i], y[k + 3 * i + 1], y[k + 3 * i + 2])
        self.last = out
        return out

    def enter_initialization(self, revolutions: float | None = None, tolerance: float | None = None) -> None:
        """Initialisation mode; ``revolutions``, ``tolerance``: the periodic trim's march (None: the FMU's
        defaults, docs/rotor_fmu.md); already in it, the parameters are set again (a trim repeated at another
        altitude, ``sim.trim_initial``)."""
        if not self.initializing:
            self._call("fmi3EnterInitializationMode", lambda: self.fmu.enterInitializationMode(startTime=0.0))
        for name, v in (("trim_revolutions", revolutions), ("trim_tolerance", tolerance)):
            if v is not None:
                self._call("fmi3SetFloat64", self.fmu.setFloat64, [self.vr[name]], [float(v)])
        self.initializing = True
        self._preview_key = None

    def preview(self, values: Sequence[float]) -> dict:
        """In initialisation mode: the periodic steady state of these inputs (the FMU marches it once per change of
        the inputs; the same inputs again read the last one back)."""
        key = tuple(values)
        if key != self._preview_key:
            self._set(values)
            self._preview_key = key
            return self.outputs()
        return self.last

    def exit_initialization(self, values: Sequence[float]) -> dict:
        """Leave initialisation at the periodic steady state of these inputs; the steps start at t = 0."""
        self._set(values)
        self._call("fmi3ExitInitializationMode", self.fmu.exitInitializationMode)
        self.initializing = False
        return self.outputs()

    def restart(self, values: Sequence[float], revolutions: float | None = None) -> dict:
        """From any mode: reset, then start at t = 0 from the periodic steady state of these inputs."""
        if not self.initializing:
            self._call("fmi3Reset", self.fmu.reset)
            self.enter_initialization(revolutions)
        return self.exit_initialization(values)

    def step(self, t: float, dt: float, values: Sequence[float]) -> dict:
        """The inputs held over [t, t + dt], one doStep; the outputs (the hub loads are the step's means)."""
        self._set(values)
        f = self._flags
        try:
            self.fmu.fmi3DoStep(self.fmu.component, t, dt, fmi3Boolean(True), ctypes.byref(f[0]), ctypes.byref(f[1]),
                                ctypes.byref(f[2]), ctypes.byref(self._last_time))  # fmt: skip
        except Exception as exc:
            raise BridgeError(f"fmi3DoStep(t = {t:.6f} s, dt = {dt:g} s) failed: {exc}") from exc
        return self.outputs()

    def close(self) -> None:
        close_slave(self.fmu)

