"""Flight scenarios for the JSBSim AH-1S run coupled to the inflow model: a TOML schema, its loader and its lookup.

A scenario fixes the initial flight state the bridge trims to, the pilot's control inputs as offsets from that trim,
the real-time frame budget and what happens when a frame overruns it.  This module only reads and checks scenario
files (stdlib ``tomllib``, no JSBSim); the bridge turns a :class:`Scenario` into a run.

The shipped scenarios are the package data of ``rotor_inflow_scenarios`` (the repository's ``scenarios/`` folder,
installed as that package), found through ``importlib.resources`` in a checkout and in an installed wheel alike.

File layout (``scenarios/*.toml``)::

    name = "hover"                 # required, non-empty string
    description = "..."            # optional string, default ""
    duration_s = 30.0              # required, 0 < duration_s <= 3600
    rate_hz = 120                  # optional integer in {60, 120, 240}, default 120 (JSBSim and inflow frame rate)
    budget_us = 500                # optional, > 0, default 500: wall-clock budget of one inflow step, microseconds
    on_miss = "count"              # optional, "fail" (stop at the first overrun) or "count" (default)
    afcs = true                    # optional bool, default true: the AH-1S SAS/AFCS on
    fixed_rpm = true               # optional bool, default false: rotor speed held at nominal (no governor/engine)
    power_off_at_s = 5.0           # optional, in [0, duration_s]: engine power cut (autorotation entry);
                                   #   needs fixed_rpm = false, since a held rotor speed cannot decay
    [initial]                      # required table
    altitude_ft = 500.0            # the CG's altitude above sea level, in [0, 20000]; or, in its place,
    wheel_height_ft = 5.0          #   the lowest gear contact's height above the terrain at the trimmed
                                   #   attitude, in (0, 20000] (the bridge finds the CG's altitude: sim.py)
    speed_kt = 0.0                 # required, true airspeed in [0, 140]
    heading_deg = 0.0              # optional, in [0, 360), default 0
    climb_fpm = 0.0                # optional, any finite number, default 0 (e.g. -300 for a slow vertical descent)
    [[input]]                      # optional, any number of tracks, at most one per control
    control = "collective"         # "collective", "lateral", "longitudinal" or "pedal"
    t_s = [0.0, 1.0, 1.5]          # finite, strictly increasing, at least one point
    value = [0.0, 0.05, 0.05]      # same length as t_s, each in [-1, 1]
    [pilot.<hold>]                 # optional closed-loop holds: speed, pitch, roll, heading, height, lateral_speed
    t_s = [0.0, 40.0]              # optional target track (absent: hold the value at t = 0), with
    target_kt = [0.0, 100.0]       #   target_kt (speed), target_deg (pitch, roll, heading) or target_ft (height)
    kp = 0.05                      # gains >= 0 and limits: see PILOT_GAINS and docs/scenarios.md
    [pilot.gains.<rotor>.<hold>]   # optional: kp, kd, ki (the speed hold's kp, ki) in place of the hold's when
    kp = 0.04                      #   flying with that main rotor (ROTOR_NAMES): each aircraft's own design

Input values are offsets from the trimmed control position in normalised stick units (full travel is 1), so a
scenario without inputs holds the trim.  Positive is collective up, lateral cyclic right, longitudinal cyclic forward
(nose down, accelerating) and pedal that yaws the nose left (``fcs/rudder-cmd-norm`` up: more tail-rotor thrust
against the main rotor's torque, measured); the bridge maps these to JSBSim's command properties.  Between points a
track is interpolated linearly; before its first point and after its last it holds the end value.  A control without
a track stays at trim (offset 0).

The ``[pilot]`` table (``pilot.Pilot`` flies it) holds the aircraft on targets through the same four controls:
speed through the pitch attitude (``[pilot.speed]`` sets the target of ``[pilot.pitch]``, which it needs), pitch
attitude through the longitudinal cyclic, roll attitude through the lateral cyclic, heading through the pedal and
height through the collective.  A pilot hold's command adds to its control's input track, if any (the track is then
a feed-forward).  ``[pilot.gains.<rotor>.<hold>]`` replaces some of a hold's gains for one main rotor
(``PilotConfig.for_rotor``): the gains derive from the aircraft's response, which the main rotor sets.

Every schema error raises :class:`ScenarioError`, whose message names the file, the dotted key (``input[2].control``,
``input[0].t_s[3]``; input tables count from 0), the bad value and what is allowed.  Unknown keys are errors.
"""

from __future__ import annotations

import math
import os
import tomllib
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib.resources import files
from pathlib import Path
from typing import Any

from inflow_core.errors import InflowConfigError

__all__ = [
    "CONTROLS",
    "ON_MISS",
    "RATES_HZ",
    "SCENARIO_DIR",
    "SCENARIO_PACKAGE",
    "Initial",
    "InputTrack",
    "PILOT_HOLDS",
    "PilotConfig",
    "PilotHold",
    "SpeedHold",
    "LateralSpeedHold",
    "TargetTrack",
    "Scenario",
    "ScenarioError",
    "available_scenarios",
    "find_scenario",
    "load_scenario",
    "scenario_dir",
]

CONTROLS: tuple[str, ...] = ("collective", "lateral", "longitudinal", "pedal")
"""The controls an input track may drive, in the order :meth:`Scenario.controls_at` returns them."""
ON_MISS: tuple[str, ...] = ("fail", "count")
RATES_HZ: tuple[int, ...] = (60, 120, 240)
SCENARIO_PACKAGE = "rotor_inflow_scenarios"
"""The package whose data are the shipped scenarios (pyproject.toml maps it to the repository's scenarios/)."""

_TOP_KEYS = ("name", "description", "duration_s", "rate_hz", "budget_us", "on_miss", "afcs", "fixed_rpm",
             "power_off_at_s", "initial", "input", "pilot")  # fmt: skip
_INITIAL_KEYS = ("altitude_ft", "speed_kt", "heading_deg", "climb_fpm", "wheel_height_ft")
_INPUT_KEYS = ("control", "t_s", "value")
_MISSING: Any = object()


class ScenarioError(InflowConfigError):
    """A scenario file is missing, unreadable or breaks the schema; the message names the file, key, value and the
    allowed values.  A ``ValueError`` (and an ``InflowError``, so the CLI reports it and exits 2)."""


@dataclass(frozen=True)
class Initial:
    """The flight state the bridge trims the aircraft to at t = 0.  With ``wheel_height_ft`` (the skids' height
    above the terrain) ``altitude_ft`` is 0 in the file's Initial and the bridge sets it from the gear's contact
    points at the trimmed attitude (``sim.trim_at_wheel_height``)."""

    altitude_ft: float
    speed_kt: float
    heading_deg: float = 0.0
    climb_fpm: float = 0.0
    wheel_height_ft: float | None = None


@dataclass(frozen=True)
class InputTrack:
    """One control's offset from trim as a piecewise-linear history of (t_s, value) points."""

    control: str
    t_s: tuple[float, ...]
    value: tuple[float, ...]

    def __post_init__(self) -> None:
        # The loader reports these with file and key; this guards tracks built in code.
        if not self.t_s or len(self.t_s) != len(self.value):
            raise ScenarioError(f"input track {self.control!r}: t_s and value must be non-empty and of equal "
                                f"length, got {len(self.t_s)} and {len(self.value)}")  # fmt: skip
        if any(b <= a for a, b in zip(self.t_s, self.t_s[1:], strict=False)):
            raise ScenarioError(f"input track {self.control!r}: t_s = {self.t_s!r} must be strictly increasing")

    def value_at(self, t: float) -> float:
        """The offset at time ``t`` (s): linear between points, the end values held outside them."""
        return _piecewise_linear(self.t_s, self.value, t)[0]


def _piecewise_linear(ts: tuple[float, ...], vs: tuple[float, ...], t: float) -> tuple[float, float]:
    """(value, slope) at ``t`` of the points (ts, vs): linear between points, the end values held outside them
    (slope 0 there); at a point, the slope of the segment that starts at it."""
    if t <= ts[0]:
        return vs[0], 0.0
    if t >= ts[-1]:
        return vs[-1], 0.0
    i = bisect_right(ts, t)  # ts[i - 1] <= t < ts[i]
    t0, t1 = ts[i - 1], ts[i]
    slope = (vs[i] - vs[i - 1]) / (t1 - t0)
    return vs[i - 1] + slope * (t - t0), slope


@dataclass(frozen=True)
class TargetTrack:
    """A pilot hold's target as a piecewise-linear history (the hold's unit: kt, deg or ft)."""

    t_s: tuple[float, ...]
    value: tuple[float, ...]

    def at(self, t: float) -> tuple[float, float]:
        """(target, its rate per second) at time ``t`` [s]."""
        return _piecewise_linear(self.t_s, self.value, t)


#: the pilot's holds: name → (the control it drives, its target's key)
PILOT_HOLDS: dict[str, tuple[str | None, str]] = {
    "speed": (None, "target_kt"),  # drives the pitch hold's target
    "pitch": ("longitudinal", "target_deg"),
    "roll": ("lateral", "target_deg"),
    "heading": ("pedal", "target_deg"),
    "height": ("collective", "target_ft"),
    "lateral_speed": (None, "target_kt"),  # drives the roll hold's target
}
#: the gains of the stick holds, each in [0, 1] (stick, full travel 1, per unit of error): kp per deg (ft), kd per
#: deg/s (ft/s) of the rate error, ki per deg·s (ft·s) of the integrated error; limit: |command| <= limit, in (0, 1]
PILOT_GAINS = ("kp", "kd", "ki", "limit")
#: the speed hold's: kp [deg of pitch attitude per kt], ki [deg per kt·s], each in [0, 10]; the attitude command's
#: bounds pitch_min_deg < pitch_max_deg, each in [-45, 45], and its rate limit pitch_rate_limit_deg_s in (0, 60];
#: optional ``signed`` (a boolean, default false: SpeedHold.signed)
SPEED_GAINS = ("kp", "ki", "pitch_min_deg", "pitch_max_deg", "pitch_rate_limit_deg_s")
#: the lateral speed hold's (the roll hold's outer loop): kp [deg of roll attitude per kt], ki [deg per kt·s], each
#: in [0, 10]; roll_limit_deg, the roll command's bound about the trimmed roll attitude, in (0, 45]; its rate limit
#: roll_rate_limit_deg_s in (0, 60]
LATERAL_SPEED_GAINS = ("kp", "ki", "roll_limit_deg", "roll_rate_limit_deg_s")
#: the main rotors a [pilot.gains.<rotor>] table may name (the bridge's --rotor kinds, aircraft.ROTORS)
ROTOR_NAMES = ("fgrotor", "blade-element", "fmu")
#: the gains a [pilot.gains.<rotor>.<hold>] table may replace: a stick hold's, the speed hold's
ROTOR_GAINS = {"stick": ("kp", "kd", "ki"), "speed": ("kp", "ki")}
#: the holds of an outer loop (an attitude's target, no control of their own), whose rotor gains are ROTOR_GAINS's speed
OUTER_HOLDS = ("speed", "lateral_speed")


@dataclass(frozen=True)
class PilotHold:
    """One stick hold: its target (None: the value at t = 0), gains and command limit (``PILOT_GAINS``)."""

    target: TargetTrack | None
    kp: float
    kd: float
    ki: float
    limit: float


@dataclass(frozen=True)
class SpeedHold:
    """The speed hold, the pitch hold's outer loop: CAS target [kt] → pitch-attitude command [deg]."""

    target: TargetTrack | None
    kp: float
    ki: float
    pitch_min_deg: float
    pitch_max_deg: float
    pitch_rate_limit_deg_s: float
    #: the speed flown as the CAS's forward part, CAS u/V_t (negative flying backwards), in place of the CAS (a
    #: magnitude): a deceleration to a hover, where the CAS alone would read a backward drift as speed to lose
    signed: bool = False


@dataclass(frozen=True)
class LateralSpeedHold:
    """The lateral speed hold, the roll hold's outer loop: the air's sideways velocity at the CG [kt, right
    positive] → roll-attitude command [deg], within ±roll_limit_deg of the trimmed roll attitude (a hover's
    position held against drift)."""

    target: TargetTrack | None
    kp: float
    ki: float
    roll_limit_deg: float
    roll_rate_limit_deg_s: float


@dataclass(frozen=True)
class PilotConfig:
    """The ``[pilot]`` table: the holds flown (None: off)."""

    speed: SpeedHold | None = None
    pitch: PilotHold | None = None
    roll: PilotHold | None = None
    heading: PilotHold | None = None
    height: PilotHold | None = None
    lateral_speed: LateralSpeedHold | None = None
    #: rotor → hold → gain → value: the [pilot.gains.<rotor>.<hold>] tables (empty: the holds' gains for every rotor)
    gains: Mapping[str, Mapping[str, Mapping[str, float]]] = field(default_factory=dict, hash=False)

    def controls(self) -> dict[str, str]:
        """The controls the pilot drives → the hold that drives each."""
        return {PILOT_HOLDS[h][0]: h for h in PILOT_HOLDS if h not in OUTER_HOLDS and getattr(self, h) is not None}

    def for_rotor(self, rotor: str) -> PilotConfig:
        """The holds flown with this main rotor: its [pilot.gains.<rotor>] gains in place of the holds' own."""
        changes = {hold: replace(getattr(self, hold), **g) for hold, g in self.gains.get(rotor, {}).items()}
        return replace(self, **changes)


@dataclass(frozen=True)
class Scenario:
    """A checked scenario file; see the module docstring for the meaning and range of each field."""

    name: str
    description: str
    duration_s: float
    rate_hz: int
    budget_us: float
    on_miss: str
    afcs: bool
    fixed_rpm: bool
    initial: Initial
    inputs: tuple[InputTrack, ...]
    power_off_at_s: float | None
    pilot: PilotConfig | None = None

    def controls_at(self, t: float) -> dict[str, float]:
        """Each control's offset from trim at time ``t`` (s), keyed by every name in :data:`CONTROLS` (0.0 if the
        scenario has no track for it)."""
        offsets = dict.fromkeys(CONTROLS, 0.0)
        for track in self.inputs:
            offsets[track.control] = track.value_at(t)
        return offsets


# --------------------------------------------------------------------------------------------------------------------
# Loading and checking


@dataclass(frozen=True)
class _Interval:
    lo: float
    hi: float
    lo_closed: bool = True
    hi_closed: bool = True

    def __contains__(self, x: float) -> bool:
        above = x >= self.lo if self.lo_closed else x > self.lo
        below = x <= self.hi if self.hi_closed else x < self.hi
        return above and below

    def __str__(self) -> str:
        return f"{'[' if self.lo_closed else '('}{self.lo:g}, {self.hi:g}{']' if self.hi_closed else ')'}"


class _Checker:
    """Reads values out of the parsed TOML of one file, raising ScenarioError that names the file."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, value: Any, problem: str, allowed: str) -> ScenarioError:
        return ScenarioError(f"{self.path}: {key} = {value!r}: {problem}; allowed: {allowed}")

    def keys(self, table: Mapping[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
        for key, value in table.items():
            if key not in allowed:
                raise self.fail(prefix + key, value, "unknown key", "keys " + ", ".join(allowed))

    def table(self, table: Mapping[str, Any], key: str, prefix: str = "") -> Mapping[str, Any]:
        value = table.get(key, _MISSING)
        if value is _MISSING:
            return {}
        if not isinstance(value, dict):
            raise self.fail(prefix + key, value, f"not a table but {_kind(value)}", f"a table [{prefix}{key}]")
        return value

    def _raw(self, table: Mapping[str, Any], key: str, prefix: str, default: Any, allowed: str) -> Any:
        value = table.get(key, _MISSING)
        if value is _MISSING:
            if default is _MISSING:
                raise ScenarioError(f"{self.path}: missing required key {prefix}{key}; allowed: {allowed}")
            return default
        return value

    def string(self, table: Mapping[str, Any], key: str, prefix: str = "", default: Any = _MISSING,
               choices: tuple[str, ...] | None = None) -> str:  # fmt: skip
        allowed = " or ".join(repr(c) for c in choices) if choices else "a non-empty string"
        value = self._raw(table, key, prefix, default, allowed)
        if not isinstance(value, str):
            raise self.fail(prefix + key, value, f"not a string but {_kind(value)}", allowed)
        if choices is not None and value not in choices:
            raise self.fail(prefix + key, value, "not one of the choices", allowed)
        if choices is None and default is _MISSING and not value.strip():
            raise self.fail(prefix + key, value, "empty", allowed)
        return value

    def boolean(self, table: Mapping[str, Any], key: str, default: bool, prefix: str = "") -> bool:
        value = self._raw(table, key, prefix, default, "true or false")
        if not isinstance(value, bool):
            raise self.fail(prefix + key, value, f"not a boolean but {_kind(value)}", "true or false")
        return value

    def integer_choice(self, table: Mapping[str, Any], key: str, choices: tuple[int, ...], default: int) -> int:
        allowed = "an integer in {" + ", ".join(str(c) for c in choices) + "}"
        value = self._raw(table, key, "", default, allowed)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, value, f"not an integer but {_kind(value)}", allowed)
        if value not in choices:
            raise self.fail(key, value, "not one of the choices", allowed)
        return value

    def number(self, table: Mapping[str, Any], key: str, interval: _Interval | None, prefix: str = "",
               default: Any = _MISSING, what: str | None = None) -> float:  # fmt: skip
        allowed = what or (f"a number in {interval}" if interval else "a finite number")
        value = self._raw(table, key, prefix, default, allowed)
        return self._number(value, prefix + key, interval, allowed)

    def _number(self, value: Any, key: str, interval: _Interval | None, allowed: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, value, f"not a number but {_kind(value)}", allowed)
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(key, value, "not finite", allowed)
        if interval is not None and x not in interval:
            raise self.fail(key, value, "out of range", allowed)
        return x

    def numbers(self, table: Mapping[str, Any], key: str, interval: _Interval | None, prefix: str) -> tuple[float, ...]:
        element = f"a number in {interval}" if interval else "a finite number"
        allowed = f"a non-empty array, each element {element}"
        value = self._raw(table, key, prefix, _MISSING, allowed)
        if not isinstance(value, list):
            raise self.fail(prefix + key, value, f"not an array but {_kind(value)}", allowed)
        if not value:
            raise self.fail(prefix + key, value, "empty", allowed)
        return tuple(self._number(v, f"{prefix}{key}[{i}]", interval, element) for i, v in enumerate(value))


def _kind(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a float", str: "a string", list: "an array",
            dict: "a table"}.get(type(value), type(value).__name__)  # fmt: skip


_ALTITUDE_FT = _Interval(0.0, 20000.0)
_WHEEL_HEIGHT_FT = _Interval(0.0, 20000.0, lo_closed=False)
_SPEED_KT = _Interval(0.0, 140.0)
_HEADING_DEG = _Interval(0.0, 360.0, hi_closed=False)
_DURATION_S = _Interval(0.0, 3600.0, lo_closed=False)
_POSITIVE = _Interval(0.0, math.inf, lo_closed=False, hi_closed=False)
_OFFSET = _Interval(-1.0, 1.0)


#: a scenario file is untrusted input: at most this many bytes are read (the shipped ones are under 2 kB; 1 MiB
#: holds some 30 000 breakpoints of input tracks)
MAX_SCENARIO_BYTES = 1 << 20


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and check one scenario file; every schema error raises ScenarioError naming file, key, value and the
    allowed values."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_SCENARIO_BYTES:
            raise ScenarioError(f"{path}: the scenario file is {size} bytes; at most {MAX_SCENARIO_BYTES} are read")
        with path.open("rb") as fh:
            doc = tomllib.load(fh)
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc.strerror or exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML (not UTF-8 text: {exc.reason} at byte {exc.start})") from exc

    c = _Checker(path)
    c.keys(doc, _TOP_KEYS, "")
    name = c.string(doc, "name")
    description = c.string(doc, "description", default="")
    duration_s = c.number(doc, "duration_s", _DURATION_S)
    rate_hz = c.integer_choice(doc, "rate_hz", RATES_HZ, default=120)
    budget_us = c.number(doc, "budget_us", _POSITIVE, default=500.0, what="a number > 0")
    on_miss = c.string(doc, "on_miss", default="count", choices=ON_MISS)
    afcs = c.boolean(doc, "afcs", default=True)
    fixed_rpm = c.boolean(doc, "fixed_rpm", default=False)

    power_off_at_s: float | None = None
    if "power_off_at_s" in doc:
        power_off_at_s = c.number(doc, "power_off_at_s", _Interval(0.0, duration_s))
        if fixed_rpm:
            raise c.fail("power_off_at_s", doc["power_off_at_s"], "an engine cut with fixed_rpm = true",
                         "power_off_at_s only with fixed_rpm = false (rotor speed free to decay)")  # fmt: skip

    init = c.table(doc, "initial")  # absent: {}, so the first required key below is reported missing
    c.keys(init, _INITIAL_KEYS, "initial.")
    wheel_height_ft = None
    if "wheel_height_ft" in init:
        if "altitude_ft" in init:
            raise c.fail("initial.wheel_height_ft", init["wheel_height_ft"], "given with initial.altitude_ft",
                         "one of initial.altitude_ft (the CG's altitude) and initial.wheel_height_ft")  # fmt: skip
        wheel_height_ft = c.number(init, "wheel_height_ft", _WHEEL_HEIGHT_FT, "initial.")
    altitude_ft = 0.0
    if wheel_height_ft is None:
        allowed = f"a number in {_ALTITUDE_FT} (or initial.wheel_height_ft in its place)"
        altitude_ft = c.number(init, "altitude_ft", _ALTITUDE_FT, "initial.", what=allowed)
    initial = Initial(
        altitude_ft=altitude_ft,
        wheel_height_ft=wheel_height_ft,
        speed_kt=c.number(init, "speed_kt", _SPEED_KT, "initial."),
        heading_deg=c.number(init, "heading_deg", _HEADING_DEG, "initial.", default=0.0),
        climb_fpm=c.number(init, "climb_fpm", None, "initial.", default=0.0),
    )

    raw_inputs = doc.get("input", [])
    if not isinstance(raw_inputs, list) or not all(isinstance(t, dict) for t in raw_inputs):
        raise c.fail("input", raw_inputs, f"not an array of tables but {_kind(raw_inputs)}",
                     "[[input]] tables with keys " + ", ".join(_INPUT_KEYS))  # fmt: skip
    inputs: list[InputTrack] = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(raw_inputs):
        prefix = f"input[{i}]."
        c.keys(raw, _INPUT_KEYS, prefix)
        control = c.string(raw, "control", prefix, choices=CONTROLS)
        if control in seen:
            raise c.fail(prefix + "control", control, f"already driven by input[{seen[control]}]",
                         "at most one track per control, one of " + ", ".join(repr(n) for n in CONTROLS))  # fmt: skip
        seen[control] = i
        t_s, value = _track(c, raw, prefix, "value", _OFFSET)
        inputs.append(InputTrack(control=control, t_s=t_s, value=value))

    return Scenario(name=name, description=description, duration_s=duration_s, rate_hz=rate_hz, budget_us=budget_us,
                    on_miss=on_miss, afcs=afcs, fixed_rpm=fixed_rpm, initial=initial, inputs=tuple(inputs),
                    power_off_at_s=power_off_at_s, pilot=_pilot(c, doc))  # fmt: skip


def _track(c: _Checker, raw: Mapping[str, Any], prefix: str, value_key: str,
           interval: _Interval) -> tuple[tuple[float, ...], tuple[float, ...]]:  # fmt: skip
    """A track's ``t_s`` (strictly increasing) and its values under ``value_key`` (as many, each in interval)."""
    t_s = c.numbers(raw, "t_s", None, prefix)
    for k in range(1, len(t_s)):
        if t_s[k] <= t_s[k - 1]:
            raise c.fail(f"{prefix}t_s[{k}]", t_s[k], f"not after {prefix}t_s[{k - 1}] = {t_s[k - 1]!r}",
                         "strictly increasing times")  # fmt: skip
    value = c.numbers(raw, value_key, interval, prefix)
    if len(value) != len(t_s):
        raise c.fail(prefix + value_key, list(value), f"{len(value)} points but {prefix}t_s has {len(t_s)}",
                     f"an array of the same length as {prefix}t_s ({len(t_s)})")  # fmt: skip
    return t_s, value


#: the targets' ranges: speed [kt], pitch and roll attitude, heading [deg], height [ft]
_TARGETS = {"speed": _Interval(0.0, 200.0), "pitch": _Interval(-45.0, 45.0), "roll": _Interval(-60.0, 60.0),
            "heading": _HEADING_DEG, "height": _ALTITUDE_FT, "lateral_speed": _Interval(-60.0, 60.0)}  # fmt: skip
_STICK_GAIN = _Interval(0.0, 1.0)
_STICK_LIMIT = _Interval(0.0, 1.0, lo_closed=False)
_SPEED_GAIN = _Interval(0.0, 10.0)
_PITCH_BOUND_DEG = _Interval(-45.0, 45.0)
_PITCH_RATE = _Interval(0.0, 60.0, lo_closed=False)
_ROLL_LIMIT_DEG = _Interval(0.0, 45.0, lo_closed=False)


def _target(c: _Checker, raw: Mapping[str, Any], hold: str, prefix: str) -> TargetTrack | None:
    key = PILOT_HOLDS[hold][1]
    if "t_s" not in raw and key not in raw:
        return None  # hold the value at t = 0
    return TargetTrack(*_track(c, raw, prefix, key, _TARGETS[hold]))


def _pilot(c: _Checker, doc: Mapping[str, Any]) -> PilotConfig | None:
    """The ``[pilot]`` table (module docstring, docs/scenarios.md), or None when the file has none."""
    if "pilot" not in doc:
        return None
    table = c.table(doc, "pilot")
    c.keys(table, (*PILOT_HOLDS, "gains"), "pilot.")
    if not set(table) - {"gains"}:
        raise c.fail("pilot", dict(table), "no hold", "at least one of the tables " +
                     ", ".join(f"[pilot.{h}]" for h in PILOT_HOLDS))  # fmt: skip
    holds: dict[str, Any] = {}
    for hold in PILOT_HOLDS:
        if hold not in table:
            continue
        prefix = f"pilot.{hold}."
        raw = c.table(table, hold, "pilot.")
        target_key = PILOT_HOLDS[hold][1]
        if hold == "speed":
            c.keys(raw, ("t_s", target_key, *SPEED_GAINS, "signed"), prefix)
            lo = c.number(raw, "pitch_min_deg", _PITCH_BOUND_DEG, prefix)
            hi = c.number(raw, "pitch_max_deg", _PITCH_BOUND_DEG, prefix)
            if hi <= lo:
                raise c.fail(prefix + "pitch_max_deg", raw["pitch_max_deg"], f"not above {prefix}pitch_min_deg = "
                             f"{raw['pitch_min_deg']!r}", "pitch_min_deg < pitch_max_deg")  # fmt: skip
            holds[hold] = SpeedHold(target=_target(c, raw, hold, prefix), kp=c.number(raw, "kp", _SPEED_GAIN, prefix),
                                    ki=c.number(raw, "ki", _SPEED_GAIN, prefix), pitch_min_deg=lo, pitch_max_deg=hi,
                                    pitch_rate_limit_deg_s=c.number(raw, "pitch_rate_limit_deg_s", _PITCH_RATE,
                                                                    prefix),
                                    signed=c.boolean(raw, "signed", False, prefix))  # fmt: skip
        elif hold == "lateral_speed":
            c.keys(raw, ("t_s", target_key, *LATERAL_SPEED_GAINS), prefix)
            holds[hold] = LateralSpeedHold(_target(c, raw, hold, prefix), kp=c.number(raw, "kp", _SPEED_GAIN, prefix),
                                           ki=c.number(raw, "ki", _SPEED_GAIN, prefix),
                                           roll_limit_deg=c.number(raw, "roll_limit_deg", _ROLL_LIMIT_DEG, prefix),
                                           roll_rate_limit_deg_s=c.number(raw, "roll_rate_limit_deg_s", _PITCH_RATE,
                                                                          prefix))  # fmt: skip
        else:
            c.keys(raw, ("t_s", target_key, *PILOT_GAINS), prefix)
            kp, kd, ki = (c.number(raw, k, _STICK_GAIN, prefix) for k in ("kp", "kd", "ki"))
            holds[hold] = PilotHold(_target(c, raw, hold, prefix), kp, kd, ki,
                                    limit=c.number(raw, "limit", _STICK_LIMIT, prefix))  # fmt: skip
    if "speed" in holds:
        if "pitch" not in holds:
            raise c.fail("pilot.speed", dict(table["speed"]), "a speed hold without a pitch hold",
                         "[pilot.speed] with [pilot.pitch] (its inner loop)")  # fmt: skip
        if holds["pitch"].target is not None:
            key = "t_s" if "t_s" in table["pitch"] else "target_deg"
            raise c.fail(f"pilot.pitch.{key}", table["pitch"][key], "a pitch target with [pilot.speed] on",
                         "no t_s or target_deg in [pilot.pitch] when [pilot.speed] sets its target")  # fmt: skip
    if "lateral_speed" in holds:
        if "roll" not in holds:
            raise c.fail("pilot.lateral_speed", dict(table["lateral_speed"]), "a lateral speed hold without a roll "
                         "hold", "[pilot.lateral_speed] with [pilot.roll] (its inner loop)")  # fmt: skip
        if holds["roll"].target is not None:
            key = "t_s" if "t_s" in table["roll"] else "target_deg"
            raise c.fail(f"pilot.roll.{key}", table["roll"][key], "a roll target with [pilot.lateral_speed] on",
                         "no t_s or target_deg in [pilot.roll] when [pilot.lateral_speed] sets its target")  # fmt: skip
    return PilotConfig(**holds, gains=_rotor_gains(c, table, holds))


def _rotor_gains(c: _Checker, table: Mapping[str, Any], holds: Mapping[str, Any]) -> dict:
    """The [pilot.gains.<rotor>.<hold>] tables: known rotors, holds the [pilot] table has, their gains' ranges."""
    raw = c.table(table, "gains", "pilot.")
    c.keys(raw, ROTOR_NAMES, "pilot.gains.")
    out: dict[str, dict[str, dict[str, float]]] = {}
    for rotor in raw:
        per = c.table(raw, rotor, "pilot.gains.")
        c.keys(per, tuple(holds), f"pilot.gains.{rotor}.")
        for hold in per:
            prefix = f"pilot.gains.{rotor}.{hold}."
            g = c.table(per, hold, f"pilot.gains.{rotor}.")
            outer = hold in OUTER_HOLDS
            allowed, interval = (ROTOR_GAINS["speed"], _SPEED_GAIN) if outer else (ROTOR_GAINS["stick"], _STICK_GAIN)
            c.keys(g, allowed, prefix)
            out.setdefault(rotor, {})[hold] = {k: c.number(g, k, interval, prefix) for k in g}
    return out


def scenario_dir() -> Path:
    """The folder of the shipped scenarios: the installed package :data:`SCENARIO_PACKAGE` (in an editable install,
    the checkout's ``scenarios/``)."""
    try:
        root = files(SCENARIO_PACKAGE)
    except ModuleNotFoundError:
        raise ScenarioError(f"the package {SCENARIO_PACKAGE} (the shipped scenarios) is not installed; allowed: an "
                            "installed rotor-inflow (pip install rotor-inflow, or pip install -e . in a checkout)"
                            ) from None  # fmt: skip
    # an install from a wheel or an editable one is a folder on disk (a zipped install would not be: not supported)
    if not isinstance(root, Path) or not root.is_dir():
        raise ScenarioError(f"the package {SCENARIO_PACKAGE} is at {root}, not a folder on disk; allowed: an "
                            "installed (unzipped) rotor-inflow")  # fmt: skip
    return root


SCENARIO_DIR: Path = scenario_dir()
"""The shipped scenarios' folder, where :func:`find_scenario` resolves bare names."""


def available_scenarios() -> list[str]:
    """The bare names :func:`find_scenario` resolves: the stems of the shipped ``*.toml``, sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def find_scenario(name_or_path: str | os.PathLike[str]) -> Path:
    """A scenario file from a path (``runs/my.toml``) or a bare name (``hover``, ``hover.toml``) of a shipped one."""
    p = Path(name_or_path)
    bare = len(p.parts) == 1
    if p.suffix == ".toml" or not bare:
        if p.is_file():
            return p
        if not bare:
            raise ScenarioError(f"{p}: no such scenario file")
        p = Path(p.stem)  # "hover.toml" not in the working directory: look among the shipped ones
    candidate = SCENARIO_DIR / f"{p.name}.toml"
    if p.name and candidate.is_file():
        return candidate
    names = available_scenarios()
    listing = ", ".join(names) if names else f"none ({SCENARIO_DIR} has no *.toml)"
    raise ScenarioError(f"scenario = {str(name_or_path)!r}: unknown scenario name (no such file, nor in "
                        f"{SCENARIO_DIR}); allowed: a path to a .toml file or one of {listing}")  # fmt: skip
