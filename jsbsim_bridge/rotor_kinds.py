"""The main rotors the bridge can fly, behind one interface (:class:`MainRotor`), and the FMUs they step.

A run (``sim.prepare``, ``loop.FrameLoop``) sees a main rotor only through this interface:

* set up (``__init__``): its FMU built or taken from the cache, its coupling to the aircraft made;
* ``trim(initial)``: the aircraft trimmed at the scenario's initial state with this rotor; ``configure_afcs(fdm)``:
  the AFCS gains it needs (after the common AFCS set-up); ``start()``: its states released from the trim;
* per frame: ``before_run(t, dt)`` writes its loads (and the downwash on the tail, wing and fin) for JSBSim's step
  over [t, t + dt]; ``after_run(t, dt)`` reads what that step changed (nothing for the two rotors here: both step
  their inflow before ``fdm.run()``); ``outputs()`` the FMU's outputs of the frame for the CSV;
  ``main_rotor_power_ftlbf_s()`` the power it takes, for the rotor-speed model;
* ``fmu_path`` for the summary, and ``close()``.

The three kinds: :class:`FGRotorMain` (JSBSim's FGRotor carries the loads, the FMU's wake the downwash;
``coupling.Coupling``), :class:`BladeElementMain` (the bridge's blade elements in the FMU's inflow;
``coupling_be.BladeElementCoupling``) and :class:`RotorFmuMain` (the rotor FMU, blades and inflow in one compiled
step; ``rotor_fmu_kind.RotorFmuCoupling``).  :data:`ROTOR_KINDS` maps the ``--rotor`` names to them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

import numpy as np

from .aircraft import RotorGeometry
from .coupling import BridgeError, Coupling, FmuRotor, fmu_spec
from .coupling_be import AFCS_PITCH_RATE_SCALE, BladeElementCoupling
from .rotor_fmu import RotorFmu, rotor_description, rotor_fmu_spec
from .rotor_fmu_kind import AFCS_GAIN_SCALES, ROTOR_STEP_S, RotorFmuCoupling, trim_derivatives
from .scenario import Initial
from .trim import TrimResult, trim
from .trim import residual as trim_residual
from .units import body_to_hub_vector

#: the FMU's disk grid for the blade-element rotor (radii × azimuths): its elements' inflow is interpolated from it,
#: so the azimuths resolve the harmonics the rotor's loads excite (the default 8 would alias them)
BE_GRID = (10, 24)
#: the FMU's disk grid when nothing reads it but the plots (FGRotor's rotor)
FGROTOR_GRID = (8, 8)


def fmu_step_s(rate_hz: int) -> float:
    """The FMU's fixed internal step: one per frame (Ω dt = 0.14–0.57 rad for 240–60 Hz, inside the core's
    L-stable range of 0.01–1.5 rad), so a frame costs one core step."""
    return 1.0 / rate_hz


def cached_fmu(spec, cache: Path, show_progress: bool | None = None) -> Path:
    """Build the FMU for this spec once (its token names it: the same spec gives the same file); ``show_progress``:
    the build's progress on stderr (None: when stderr is a terminal)."""
    from rotor_inflow_fmu.build import build_fmu

    path = cache / f"rotor_inflow_{spec.token().strip('{}')}.fmu"
    if not path.exists():
        cache.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        build_fmu(spec, tmp, show_progress=show_progress)
        tmp.replace(path)
    return path


def inflow_fmu(geom: RotorGeometry, opts, rate_hz: int, grid: tuple[int, int]) -> FmuRotor:
    """The inflow FMU of this run's truncation and frame rate, with this disk grid, from ``opts.fmu_cache``."""
    spec = fmu_spec(geom, odd=opts.odd, even=opts.even, step_s=fmu_step_s(rate_hz), grid_radii=grid[0],
                    grid_azimuths=grid[1])  # fmt: skip
    return FmuRotor(cached_fmu(spec, opts.fmu_cache, show_progress=opts.progress))


class MainRotor(ABC):
    """A main rotor as the frame loop sees it (module docstring).  ``coupling`` is the object that steps it."""

    #: the ``--rotor`` name, and the variant of the derived aircraft it flies (``aircraft.derive(rotor=...)``)
    name: ClassVar[str]
    #: whether ``after_run`` has work (the frame loop calls and times it only then)
    steps_after_run: ClassVar[bool] = False
    coupling: Coupling

    def __init__(self, fdm, geom: RotorGeometry, opts, rate_hz: int) -> None:
        self.fdm, self.geom, self.opts, self.rate_hz = fdm, geom, opts, rate_hz

    @property
    def fmu(self) -> FmuRotor | None:
        return self.coupling.fmu

    @property
    def fmu_path(self) -> str | None:
        """The FMU flown (None with ``--coupling identity``)."""
        return self.coupling.fmu.path if self.coupling.fmu is not None else None

    @abstractmethod
    def trim(self, initial: Initial, x0=None) -> TrimResult:
        """Trim the aircraft at ``initial`` with this rotor from ``x0`` (the trim's six unknowns; None: its
        default start); the aircraft is left settled at the trim point."""

    def configure_afcs(self, checked_set: Callable[[str, float], None]) -> None:  # noqa: B027 - a hook
        """After the common AFCS set-up (``sim.prepare``): the gain changes this rotor needs (none by default)."""

    def start(self) -> None:
        """After the trim: the rotor's and the FMU's states released into the flight."""
        self.coupling.start()

    @abstractmethod
    def before_run(self, t: float, dt: float) -> None:
        """Before ``fdm.run()`` over [t, t + dt]: the loads and the downwash into the aircraft's properties."""

    def after_run(self, t: float, dt: float) -> None:  # noqa: B027 - a hook: no rotor here works after the step
        """After ``fdm.run()``: read the aircraft's new state, step what follows it (nothing by default; a kind that
        overrides it sets ``steps_after_run``)."""

    #: whether ``before_run`` can be undone by restoring the FMU's state (the pacer's warm-up, pacing.py): it
    #: changes nothing else that the next real frame does not write again
    warms_up: ClassVar[bool] = False

    def warm_up(self, t: float, dt: float) -> None:
        """Run ``before_run(t, dt)`` and undo it: the FMU's state and the coupling's last outputs restored, the
        properties it wrote written again by the real frame that follows.  The frame then finds its code and data
        in the caches (pacing.py); tests/test_pacing.py checks a warmed flight equals an unwarmed one."""
        fmu = self.coupling.fmu
        state, last = fmu.get_state(), self.coupling.last
        try:
            self.before_run(t, dt)
        finally:
            fmu.set_state(state)
            self.coupling.last = last

    def outputs(self) -> dict:
        """The FMU's outputs of the last step (``FmuRotor.outputs``; empty without an FMU)."""
        return self.coupling.last

    def main_rotor_power_ftlbf_s(self) -> float:
        """Q Ω of the main rotor [ft·lbf/s], for the rotor-speed model."""
        return self.coupling.main_rotor_power_ftlbf_s()

    def main_rotor_thrust_lbf(self) -> float:
        """The main rotor's thrust [lbf]: the hub force applied (``bridge/rotor-force-*``) up the shaft, −z in hub
        axes (FGRotor's kind: its own thrust)."""
        force = [n.get_double_value() for n in self.coupling.force_nodes]
        return -body_to_hub_vector(self.coupling.frame_hub, force)[2]

    def report(self) -> dict | None:
        """What the summary records of this rotor besides the common keys (None: nothing)."""
        return None

    def close(self) -> None:
        if self.coupling.fmu is not None:
            self.coupling.fmu.close()


def _start(opts, x0):
    """The trim's start: ``x0`` (a repeated trim, ``sim.trim_initial``), else the run's ``trim_start`` (the
    trim table's sweep), else None (the trim's default)."""
    return x0 if x0 is not None else getattr(opts, "trim_start", None)


def _trim(fdm, coupling, initial: Initial, show_progress, x0=None, desc: str = "trim") -> TrimResult:
    return trim(fdm, coupling, initial.altitude_ft, initial.speed_kt, initial.heading_deg, initial.climb_fpm, x0=x0,
                show_progress=show_progress, desc=desc)  # fmt: skip


class FGRotorMain(MainRotor):
    """JSBSim's FGRotor carries the main rotor's loads; the FMU (``--coupling fmu``) gives the downwash on the tail,
    wing and fin, or FGRotor's own downwash is written back (``--coupling identity``, no FMU)."""

    name = "fgrotor"

    def __init__(self, fdm, geom: RotorGeometry, opts, rate_hz: int) -> None:
        super().__init__(fdm, geom, opts, rate_hz)
        fmu = inflow_fmu(geom, opts, rate_hz, FGROTOR_GRID) if opts.mode == "fmu" else None
        self.coupling = Coupling(fdm, fmu, geom, mode=opts.mode)

    def trim(self, initial: Initial, x0=None) -> TrimResult:
        self.coupling.begin_trim()
        return _trim(self.fdm, self.coupling, initial, self.opts.progress, x0=_start(self.opts, x0))

    def before_run(self, t: float, dt: float) -> None:
        self.coupling.frame(t, dt)

    def main_rotor_thrust_lbf(self) -> float:
        """FGRotor's thrust (``propulsion/engine/thrust-lbs``) [lbf]."""
        return self.coupling.nodes.thrust.get_double_value()

    @property
    def warms_up(self) -> bool:  # the FMU's step and the downwash it writes: all undone or written again
        return self.coupling.fmu is not None


class BladeElementMain(MainRotor):
    """The bridge's blade elements (``rotor_be``) in the FMU's inflow carry the main rotor's loads, through
    ``<external_reactions>`` at the hub; FGRotor's main rotor is shrunk and only turns the tail rotor."""

    name = "blade-element"

    def __init__(self, fdm, geom: RotorGeometry, opts, rate_hz: int) -> None:
        super().__init__(fdm, geom, opts, rate_hz)
        if opts.mode != "fmu":
            raise BridgeError("the blade-element rotor needs the FMU's inflow (--coupling fmu)")
        fmu = inflow_fmu(geom, opts, rate_hz, BE_GRID)
        self.coupling = BladeElementCoupling(fdm, fmu, geom, opts.odd, opts.even, BE_GRID, 1.0 / rate_hz)

    def trim(self, initial: Initial, x0=None) -> TrimResult:
        """Trim, decouple the cyclic at the trim point (``BladeElementCoupling.refine_mixing``), trim again."""
        c = self.coupling
        c.begin_trim()
        result = _trim(self.fdm, c, initial, self.opts.progress, x0=x0)
        x = np.array([*result.controls, result.theta_rad, result.phi_rad])
        ic = {"altitude_ft": initial.altitude_ft, "speed_kt": initial.speed_kt, "heading_deg": initial.heading_deg,
              "climb_fpm": initial.climb_fpm}  # fmt: skip
        c.refine_mixing(lambda: trim_residual(self.fdm, c, x, ic))
        return _trim(self.fdm, c, initial, self.opts.progress, x0=x, desc="trim, cyclic decoupled")

    def configure_afcs(self, checked_set: Callable[[str, float], None]) -> None:
        """The AFCS's pitch-rate gain for this rotor (``coupling_be.AFCS_PITCH_RATE_SCALE``)."""
        gain = "ap/afcs/adj/pitch-rate-ctrl-gain"
        checked_set(gain, self.fdm[gain] * AFCS_PITCH_RATE_SCALE)

    def before_run(self, t: float, dt: float) -> None:
        self.coupling.frame(t, dt)


class RotorFmuMain(MainRotor):
    """The rotor FMU (``rotor_fmu``: the AH-1S's teetering rotor of ``scenarios/rotors/ah1s.toml`` and the
    finite-state inflow, with the three wake probes) carries the main rotor's loads through ``<external_reactions>``
    at the hub and gives the downwash; FGRotor's main rotor is shrunk and only turns the tail rotor.  Its internal
    step is ``opts.rotor_step_s`` (``rotor_fmu_kind.ROTOR_STEP_S``)."""

    name = "fmu"

    def __init__(self, fdm, geom: RotorGeometry, opts, rate_hz: int) -> None:
        super().__init__(fdm, geom, opts, rate_hz)
        if opts.mode != "fmu":
            raise BridgeError("the rotor FMU gives the downwash itself: it needs --coupling fmu")
        rotor = rotor_description()
        spec = rotor_fmu_spec(geom, rotor, opts.odd, opts.even, getattr(opts, "rotor_step_s", ROTOR_STEP_S))
        self.coupling = RotorFmuCoupling(fdm, RotorFmu(cached_fmu(spec, opts.fmu_cache, opts.progress),
                                                             vrs=getattr(opts, "vrs", None)), geom, rotor,
                                         ground=getattr(opts, "ground", True))  # fmt: skip
        #: ``rotor_fmu_kind.trim_derivatives`` at the trim point: the flapping's phase behind the cyclic, J
        self.cyclic: dict | None = None

    def trim(self, initial: Initial, x0=None) -> TrimResult:
        """Trim on the FMU's periodic steady states, then measure its cyclic response and J there."""
        self.coupling.begin_trim()
        result = _trim(self.fdm, self.coupling, initial, self.opts.progress, x0=_start(self.opts, x0))
        self.cyclic = trim_derivatives(self.coupling)
        return result

    def configure_afcs(self, checked_set: Callable[[str, float], None]) -> None:
        """The AFCS's gains for this rotor (``rotor_fmu_kind.AFCS_GAIN_SCALES``)."""
        for gain, scale in AFCS_GAIN_SCALES.items():
            checked_set(gain, self.fdm[gain] * scale)

    def before_run(self, t: float, dt: float) -> None:
        self.coupling.frame(t, dt)

    def report(self) -> dict:
        """summary.json's ``rotor_fmu``: the internal step, the trim point's ``trim_derivatives`` and, with the
        ground, the frames whose ground normal was clamped to the FMU's tilt limit (``ground.clamp_tilt``)."""
        ground = self.coupling.ground
        extra = {"ground_tilt_clamped_frames": ground.tilt_clamps} if ground is not None else {}
        return {"internal_step_s": self.coupling.fmu.step_s, **(self.cyclic or {}), **extra}


#: the ``--rotor`` names and their kinds
ROTOR_KINDS: dict[str, type[MainRotor]] = {k.name: k for k in (FGRotorMain, BladeElementMain, RotorFmuMain)}


def make_rotor(name: str, fdm, geom: RotorGeometry, opts, rate_hz: int) -> MainRotor:
    """The main rotor called ``name`` (one of :data:`ROTOR_KINDS`), set up on this aircraft."""
    try:
        kind = ROTOR_KINDS[name]
    except KeyError:
        raise BridgeError(f"rotor = {name!r}: allowed {', '.join(repr(k) for k in ROTOR_KINDS)}") from None
    return kind(fdm, geom, opts, rate_hz)
