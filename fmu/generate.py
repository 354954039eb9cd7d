"""Generated artefacts of the FMU, all from one hashed description: config.h (sizes, value references,
constants), model_data.c (the precomputed tables as ``static const`` arrays with round-trip literals),
modelDescription.xml (FMI 3.0), and stubs for the FMI functions this FMU does not support."""

from __future__ import annotations

import functools
import hashlib
import json
import math
import re
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from inflow_core.errors import InflowConfigError
from inflow_core.model import MEAN_INFLOW_GAIN, MIN_MASS_FLOW, FiniteStateModel
from inflow_core.outputs import BLEND_EPS, BLEND_GAIN, BLEND_OUTBOARD, FieldMap
from inflow_core.rotor.description import RotorDescription
from inflow_core.stepper import (
    CONSISTENCY_MAX_DX,
    CONSISTENCY_REFRESH,
    GAMMA_SDIRK,
    STAGE_MAX_CHANGE,
    STAGE_REFRESH,
    check_refresh_steps,
    check_stage_max_change,
)

from .ground_tables import ground_c_tables, ground_constants
from .rotor_tables import check_rotor, rotor_constants, rotor_refresh_steps, rotor_tables
from .variables import (  # noqa: F401 (VR, VR_PROBE0 and tau_names are re-exported: the tests and tools read them here)
    MAX_BLADE_STATIONS,
    MAX_BLADES,
    VR,
    VR_PROBE0,
    Variable,
    check_references,
    tau_names,
    variables,
)
from .wake_tables import (
    WAKE_AZIMUTHS,
    WAKE_DTAN,
    WAKE_ROWS,
    WAKE_SKEW_MAX_DEG,
    WAKE_SKEW_NODES,
    stacked_wake_tables,
    wake_levels,
    wake_probe_points,
)

#: AH-1S main rotor: 44 ft diameter (the installed ah1s), 22 ft = 6.7056 m exactly
DEFAULT_RADIUS_M = 6.7056
#: doStep refuses a communication step of more internal steps than this (1e6 ≈ 17 min at 1 ms: a typo such as
#: 1e9 s would otherwise run for days)
MAX_STEPS_PER_CALL = 1_000_000
#: the rotor FMU's refactorisation bound of the stage matrices (stepper.FixedStepCore's stage_max_change): the
#: blades' Nb/rev loads move V_m by more than STAGE_MAX_CHANGE almost every step (an LU in 573 of 600 steps at
#: 1/120 s).  Measured with the oracle at (12, 8), the AH-1S, 1/120 s, against an LU every step over 2 s of
#: tests/test_fmu_rotor.py's manoeuvre (states α by their peak, hub loads by theirs; LUs of 240) and the LUs in
#: bench/host3.c's 600-frame --rotor manoeuvre: 0.5 %: 3.3e-5, 4.5e-6, 213, 422; 2 %: 7.5e-4, 9.6e-5, 145, 234;
#: 5 %: 2.8e-3, 8.9e-4, 77, 138; 10 %: 2.1e-2, 6.2e-3, 47, 98.  5 % keeps the refinement's error a tenth of the
#: core's own at Ω·dt = 0.28 (~2e-2 of the peak, inflow_core.stepper) and a third of the LUs of 0.5 %; 10 % is as
#: large as that error
ROTOR_STAGE_MAX_CHANGE = 0.05


@dataclass(frozen=True)
class Probe:
    """An output point, hub frame (x to the nose, y right, z down the shaft) [m]."""

    name: str
    x: float
    y: float
    z: float


@dataclass(frozen=True)
class FmuSpec:
    """Everything that determines the FMU's generated files; its hash is the instantiation token."""

    odd: int = 12
    even: int | None = 8
    step_s: float = 0.001
    radius_m: float = DEFAULT_RADIUS_M
    grid_radii: int = 8
    grid_azimuths: int = 8
    default_rotor_speed: float = 33.93  # [rad/s] AH-1S, 324 rpm
    probes: tuple[Probe, ...] = field(default_factory=tuple)
    #: wake probes (z > 0): history of states and loads sampled every wake_sample_s, holding delays up to
    #: wake_history_s (longer delays are held there and counted); see wake_tables
    wake_sample_s: float | None = None  # None: the smallest multiple of step_s from 5 ms
    wake_history_s: float = 1.5
    #: the blade_normal_force input: blades x stations (0 blades: no such input; None: 2 blades, or 0 with a rotor);
    #: the AH-1S: two blades
    blades: int | None = None
    blade_stations: int = 16
    #: the rotor FMU: blade elements and hub of this rotor coupled to the inflow in every internal step (fmu/runtime/
    #: rotor.c); its radius, nominal speed and blades are the rotor's (no blade-load input, no radius parameter)
    rotor: RotorDescription | None = None
    #: the core's refactorisation bound (stepper.FixedStepCore); None: STAGE_MAX_CHANGE, or ROTOR_STAGE_MAX_CHANGE
    #: with a rotor
    stage_max_change: float | None = None
    #: the steps between the core's periodic refreshes of the stage LU and of the mean-inflow row (stepper.
    #: FixedStepCore's stage_refresh and consistency_refresh); None: the core's STAGE_REFRESH and CONSISTENCY_REFRESH,
    #: or with a rotor rotor_tables.rotor_refresh_steps at the step and the rotor's nominal speed
    refresh_steps: int | None = None
    #: the ground plane's inputs (ground_height, ground_normal_x/y/z) and the image's tables (fmu/ground_tables.py;
    #: about 3.5 min of numpy for (12, 8) at build time, 35 s for (4, 2); 24 × 9 nodes of 1408 numbers for (12, 8))
    ground: bool = False

    def __post_init__(self) -> None:
        if self.stage_max_change is None:
            default = STAGE_MAX_CHANGE if self.rotor is None else ROTOR_STAGE_MAX_CHANGE
            object.__setattr__(self, "stage_max_change", default)
        object.__setattr__(self, "stage_max_change", check_stage_max_change(self.stage_max_change))
        if self.rotor is not None:
            self._take_rotor()
        elif self.blades is None:
            object.__setattr__(self, "blades", 2)
        if self.refresh_steps is not None:
            check_refresh_steps("refresh_steps", self.refresh_steps)
        elif self.rotor is not None:
            object.__setattr__(self, "refresh_steps", rotor_refresh_steps(self.step_s, self.default_rotor_speed))
        if self.odd < 1:
            raise InflowConfigError(f"the FMU needs M_o >= 1 (moments), got odd={self.odd}")
        if not (isinstance(self.blades, int) and 0 <= self.blades <= MAX_BLADES):
            raise InflowConfigError(f"blades = {self.blades!r} must be an integer in [0, {MAX_BLADES}]")
        stations_ok = isinstance(self.blade_stations, int) and 2 <= self.blade_stations <= MAX_BLADE_STATIONS
        if self.blades and not stations_ok:
            raise InflowConfigError(
                f"blade_stations = {self.blade_stations!r} must be an integer in [2, {MAX_BLADE_STATIONS}]"
            )
        for name in ("step_s", "radius_m", "default_rotor_speed"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InflowConfigError(f"{name} must be finite and > 0, got {v!r}")
        seen = set()
        for p in self.probes:
            if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]{0,40}", p.name) or p.name in seen:
                raise InflowConfigError(f"probe name {p.name!r} must be a unique identifier (letters, digits, _)")
            seen.add(p.name)
            if not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
                raise InflowConfigError(f"probe {p.name!r} has a non-finite position")
        if self.wake_sample_s is None:
            object.__setattr__(self, "wake_sample_s", self.step_s * math.ceil(0.005 / self.step_s - 1e-9))
        ratio = self.wake_sample_s / self.step_s if math.isfinite(self.wake_sample_s) else 0.0
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
            raise InflowConfigError(
                f"wake_sample_s = {self.wake_sample_s!r} s must be a whole multiple of step_s = {self.step_s!r} s"
            )
        if not (math.isfinite(self.wake_history_s) and self.wake_history_s >= self.wake_sample_s):
            raise InflowConfigError(f"wake_history_s must be finite and >= wake_sample_s, got {self.wake_history_s!r}")

    def _take_rotor(self) -> None:
        """A rotor fixes the blades (no blade-load input), the radius and the nominal rotor speed."""
        r = self.rotor
        if not isinstance(r, RotorDescription):
            raise InflowConfigError(f"rotor must be a RotorDescription, got {type(r).__name__}")
        if self.blades not in (None, 0):
            raise InflowConfigError(f"blades = {self.blades!r}: a rotor FMU's blades are the rotor's ({r.blades}), "
                                    "it has no blade-load input")  # fmt: skip
        if self.radius_m not in (DEFAULT_RADIUS_M, r.radius_m):
            raise InflowConfigError(f"radius_m = {self.radius_m!r} differs from the rotor's {r.radius_m!r} m")
        object.__setattr__(self, "blades", 0)
        object.__setattr__(self, "radius_m", r.radius_m)
        object.__setattr__(self, "default_rotor_speed", r.nominal_rpm * math.pi / 30.0)
        check_rotor(r)

    def _key(self) -> str:
        """The spec's every number as canonical JSON (the rotor's tables too): equality, hash and token."""
        key = self.__dict__.get("_key_text")
        if key is None:
            key = json.dumps(_jsonable(self), sort_keys=True)
            object.__setattr__(self, "_key_text", key)
        return key

    def __eq__(self, other) -> bool:
        return isinstance(other, FmuSpec) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def manifest(self) -> dict:
        d = json.loads(self._key())
        if self.rotor is None:
            del d["rotor"]  # the inflow FMU's manifest as before
            if self.stage_max_change == STAGE_MAX_CHANGE:
                del d["stage_max_change"]
            if self.refresh_steps is None:
                del d["refresh_steps"]
        if not self.ground:
            del d["ground"]  # a ground-less FMU's manifest as before
        d["format"] = "rotor-inflow-fmu/1"
        d["runtime_sha256"] = runtime_hash()  # a change to the C runtime changes the token too
        return d

    def token(self) -> str:
        text = json.dumps(self.manifest(), sort_keys=True)
        return "{" + hashlib.sha256(text.encode()).hexdigest()[:32] + "}"


def _jsonable(obj):
    """Dataclasses, arrays, tuples and dicts as JSON values (floats by repr: the shortest round-trip decimal).  A
    rotor's or airfoil's ``path`` (where its file was read) is left out: the same rotor gives the same FMU from any
    checkout."""
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in fields(obj) if f.name != "path"}
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def runtime_hash() -> str:
    """sha256 over the hand-written runtime sources (names and contents, sorted)."""
    from importlib.resources import files

    h = hashlib.sha256()
    for p in sorted((Path(str(files("rotor_inflow_fmu"))) / "runtime").iterdir()):
        if p.suffix in (".c", ".h"):
            h.update(p.name.encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def grid_radii(n: int) -> np.ndarray:
    """The disk grid's n equal-area radii over R (the centres of n rings of equal area)."""
    return np.sqrt((np.arange(n) + 0.5) / n)


def grid_azimuths(n: int) -> np.ndarray:
    """The disk grid's n equally spaced hub azimuths [rad] from the tail toward starboard."""
    return np.arange(n) * 2.0 * math.pi / n


def grid_points(spec: FmuSpec) -> np.ndarray:
    """Disk grid over R, hub frame: equal-area radii × azimuths from the tail toward starboard (rotor ψ for a CCW
    rotor); the FMU's ``disk_inflow`` array in this order (radius major)."""
    r = grid_radii(spec.grid_radii)
    psi = grid_azimuths(spec.grid_azimuths)
    rr, pp = np.meshgrid(r, psi, indexing="ij")
    return np.column_stack([(-rr * np.cos(pp)).ravel(), (rr * np.sin(pp)).ravel(), np.zeros(rr.size)])


def output_points(spec: FmuSpec) -> np.ndarray:
    """Grid then the probes on and above the disk, over R, hub frame (= rotor frame of docs/conventions.md with x to the
    nose); the probes below the disk are the wake's (``wake_tables``)."""
    probes = np.array([[p.x, p.y, p.z] for p in spec.probes if p.z <= 0]).reshape(-1, 3) / spec.radius_m
    return np.vstack([grid_points(spec), probes])


def tau_slots(model: FiniteStateModel) -> list[int]:
    """Where each element of the ``tau`` input goes in the state vector [cos; sin]: the odd states of the cosine set,
    then of the sine set (only odd states carry loads, docs/theory.md §2.3)."""
    return list(range(model.cos.n_odd)) + [model.cos.size + k for k in range(model.sin.n_odd)]


def probe_slots(spec: FmuSpec) -> tuple[list[int], list[int]]:
    """Indices into the spec's probe list of the field probes (z <= 0) and of the wake probes (z > 0)."""
    return ([i for i, p in enumerate(spec.probes) if p.z <= 0], [i for i, p in enumerate(spec.probes) if p.z > 0])


def _csr(prefix: str, mat: np.ndarray) -> dict[str, np.ndarray]:
    """A matrix's exact nonzeros in compressed sparse rows: PREFIX_ROW (n + 1 offsets), PREFIX_COL, PREFIX_VAL.
    The products skip exact zeros only, so they equal the dense ones but for the summation order."""
    rows, cols = np.nonzero(mat)
    ptr = np.searchsorted(rows, np.arange(mat.shape[0] + 1)).astype(np.int32)
    return {f"{prefix}_ROW": ptr, f"{prefix}_COL": cols.astype(np.int32), f"{prefix}_VAL": mat[rows, cols]}


def _pad_rows(mat: np.ndarray, multiple: int) -> np.ndarray:
    """The matrix with zero columns appended up to a multiple of ``multiple`` (the runtime's rows are whole vector
    blocks; a zero column changes no output)."""
    pad = -mat.shape[1] % multiple
    return np.hstack([mat, np.zeros((mat.shape[0], pad))]) if pad else mat


@functools.lru_cache(maxsize=4)
def tables(spec: FmuSpec) -> dict[str, np.ndarray]:
    """The generated tables (cached per spec: the wake tables take ~20 ms per tabulated point; do not mutate)."""
    model = FiniteStateModel(spec.odd, spec.even)
    pts = output_points(spec)
    fmap = FieldMap(model, pts, downstream=False)
    t: dict[str, np.ndarray] = {}
    for suffix, s in (("C", model.cos), ("S", model.sin)):
        t[f"T_GAMMA_{suffix}"] = s.gamma.ravel()
        t.update(_csr(f"T_D_{suffix}", s.D))  # sparse (6 % filled): the per-step products
        t[f"T_S_{suffix}"] = s.S
        t[f"T_P1_{suffix}"] = s.p1.ravel().astype(np.int8)
        t[f"T_P2_{suffix}"] = s.p2.ravel().astype(np.int8)
        t[f"T_SIGN_{suffix}"] = s.sign.ravel().astype(np.int8)
    t["T_M_C"] = np.array([m for m, _ in model.cos.states], dtype=np.int32)
    t["T_PAIR_C"] = np.array(
        [model.sin.states.index((m, n)) if (m, n) in model.sin.states else -1 for m, n in model.cos.states],
        dtype=np.int32,
    )
    # the field from M_NH α (FiniteStateModel.alpha_from_nh): for (12, 8) its rounding bound |T M_NH⁻¹||M_NH α|
    # is 3e3 times the output, against 8e6 through α first (cond(M_NH) ≈ 4e6)
    # by state (one row per state, the points across it, zero padded to 8 lanes: the runtime sums rows): NH w at
    # every output point; MD w, u and v at the field probes.  The disk grid lies on the disk (η = 0), where the MD
    # weight is 0 (docs/theory.md §4.5), so its MD and in-plane rows are not needed
    stacked = fmap._stacked @ model.alpha_from_nh()
    n_out, n_grid = pts.shape[0], spec.grid_radii * spec.grid_azimuths
    if np.any(fmap.eta[:n_grid] != 0.0):
        raise AssertionError("the disk grid must lie on the disk (eta = 0)")
    field = [stacked[b * n_out + n_grid : (b + 1) * n_out] for b in (1, 2, 3)]  # MD w, u, v of the field probes
    t["T_MAP_NH"] = _pad_rows(stacked[:n_out].T, 8).ravel()
    t["T_MAP_FIELD"] = _pad_rows(np.vstack(field).T, 8).ravel() if n_out > n_grid else np.zeros(8)
    t["T_OUT_X"] = pts[:, 0]
    t["T_OUT_Y"] = pts[:, 1]
    t["T_OUT_ETA"] = fmap.eta
    t["T_TAU_SLOT"] = np.array(tau_slots(model) or [0], dtype=np.int32)
    odd_states = model.cos.states[: model.cos.n_odd] + model.sin.states[: model.sin.n_odd]
    t["T_TAU_M"] = np.array([m for m, _ in odd_states] or [0], dtype=np.int32)  # the blade loads' projection
    t["T_TAU_N"] = np.array([n for _, n in odd_states] or [0], dtype=np.int32)
    vs = variables(spec)
    for var in vs:
        if var.variability == "constant":
            t[var.member] = np.array(var.start, dtype=float)
    t["T_START"] = np.array([x for var in vs if var.writable for x in var.start], dtype=float)
    field_slots, wake_slots = probe_slots(spec)
    t["T_PROBE_SLOT"] = np.array(field_slots or [0], dtype=np.int32)
    t["T_WAKE_SLOT"] = np.array(wake_slots or [0], dtype=np.int32)
    if wake_slots:
        t.update(stacked_wake_tables(spec.odd, spec.even, wake_probe_points(spec)))
    if spec.rotor is not None:
        t.update(rotor_tables(spec))
    if spec.ground:
        t.update(ground_c_tables(spec))
    return t


def _c_literal(v) -> str:
    if isinstance(v, (np.integer, int)):
        return str(int(v))
    return repr(float(v))  # shortest round-trip decimal: the C tables equal numpy's bit for bit


def _c_type(arr: np.ndarray) -> str:
    return {"int8": "signed char", "int32": "int"}.get(str(arr.dtype), "double")


def render_config_h(spec: FmuSpec) -> str:
    model = FiniteStateModel(spec.odd, spec.even)
    c, s = model.cos, model.sin
    n_grid = spec.grid_radii * spec.grid_azimuths
    field_slots, wake_slots = probe_slots(spec)
    defs = {
        "N_C": c.size, "N_CO": c.n_odd, "N_S": s.size, "N_TAU": c.n_odd + s.n_odd, "N_GRID": n_grid,
        "N_PROBE": len(spec.probes),
        "N_OUT": n_grid + len(field_slots), "N_WAKE": len(wake_slots), "WAKE_DIM": max(len(wake_slots), 1),
        "WAKE_N_CHI": WAKE_SKEW_NODES, "WAKE_N_BETA": WAKE_AZIMUTHS, "WAKE_ROWS": WAKE_ROWS,
        "WAKE_LEVELS": wake_levels(spec) if wake_slots else 1,
        "MAX_POW": max(c.max_power, s.max_power), "M_MAX": max(m for m, _ in c.states), "I01": c.index_01,
        "I12C": c.states.index((1, 2)) if (1, 2) in c.states else -1,
        "I12S": s.states.index((1, 2)) if (1, 2) in s.states else -1,
        "CONSISTENCY_REFRESH": spec.refresh_steps or CONSISTENCY_REFRESH,
        "STAGE_REFRESH": spec.refresh_steps or STAGE_REFRESH,
        "MAX_STEPS_PER_CALL": MAX_STEPS_PER_CALL, "NB": spec.blades, "NR": spec.blade_stations if spec.blades else 0,
        "ROTOR": int(spec.rotor is not None),
    }  # fmt: skip
    consts = {
        "GAMMA_SDIRK": GAMMA_SDIRK, "MIN_MASS_FLOW": MIN_MASS_FLOW, "MEAN_INFLOW_GAIN": MEAN_INFLOW_GAIN,
        "BLEND_GAIN": BLEND_GAIN, "BLEND_EPS": BLEND_EPS, "BLEND_OUTBOARD": BLEND_OUTBOARD,
        "TAU_CT": math.sqrt(3.0) / 4.0, "TAU_MOMENT": 0.5 * math.sqrt(7.5), "BUILD_RADIUS": spec.radius_m,
        "FIXED_STEP": spec.step_s, "DEFAULT_ROTOR_SPEED": spec.default_rotor_speed,
        "CONSISTENCY_MAX_DX": CONSISTENCY_MAX_DX, "STAGE_MAX_CHANGE": spec.stage_max_change,
        "WAKE_DTAN": WAKE_DTAN, "WAKE_CHI_MAX": math.radians(WAKE_SKEW_MAX_DEG),
        "WAKE_SAMPLE_S": spec.wake_sample_s, "WAKE_HISTORY_S": spec.wake_history_s,
    }  # fmt: skip
    lines = ["/* generated by rotor_inflow_fmu.generate: do not edit */", "#ifndef ROTOR_INFLOW_CONFIG_H",
             "#define ROTOR_INFLOW_CONFIG_H", ""]  # fmt: skip
    if spec.rotor is not None:
        ints, doubles = rotor_constants(spec)
        defs.update(ints)
        consts.update(doubles)
    defs["GROUND"] = int(spec.ground)
    if spec.ground:
        ints, doubles = ground_constants(spec)
        defs.update(ints)
        consts.update(doubles)
    lines += [f"#define {k} {v}" for k, v in defs.items()]
    lines += [f"#define {k} ({_c_literal(v)})" for k, v in consts.items()]
    lines.append(f'#define INSTANTIATION_TOKEN "{spec.token()}"')
    lines += variable_macros(spec)
    lines.append("")
    for name, arr in tables(spec).items():
        lines.append(f"extern const {_c_type(arr)} {name}[{max(arr.size, 1)}];")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def render_model_data_c(spec: FmuSpec) -> str:
    out = ['/* generated by rotor_inflow_fmu.generate: the precomputed tables (numbers only) */', '#include "config.h"',
           ""]  # fmt: skip
    for name, arr in tables(spec).items():
        vals = [_c_literal(v) for v in arr.ravel()] or ["0"]
        body = ",\n".join(", ".join(vals[i : i + 6]) for i in range(0, len(vals), 6))
        out.append(f"const {_c_type(arr)} {name}[{max(arr.size, 1)}] = {{\n{body}\n}};\n")
    return "\n".join(out)


_UNITS = {"rad/s": ("s", -1), "kg/m3": ("kg", 1, "m", -3), "m/s": ("m", 1, "s", -1), "N": ("kg", 1, "m", 1, "s", -2),
          "N.m": ("kg", 1, "m", 2, "s", -2), "m": ("m", 1), "rad": ("rad", 1), "s": ("s", 1),
          "N/m": ("kg", 1, "s", -2)}  # fmt: skip
#: the rotor FMU's units besides
_ROTOR_UNITS = {"rad/s2": ("s", -2), "m/s2": ("m", 1, "s", -2), "W": ("kg", 1, "m", 2, "s", -3)}


def _unit_xml(rotor: bool = False) -> str:
    rows = []
    for name, spec in (_UNITS | _ROTOR_UNITS if rotor else _UNITS).items():
        attrs = " ".join(f'{spec[i]}="{spec[i + 1]}"' for i in range(0, len(spec), 2))
        rows.append(f'    <Unit name="{name}"><BaseUnit {attrs}/></Unit>')
    return "  <UnitDefinitions>\n" + "\n".join(rows) + "\n  </UnitDefinitions>"


def variable_macros(spec: FmuSpec) -> list[str]:
    """config.h's part of the variable table: a VR_ define per variable, and X-macros over the variables the runtime
    reads and writes (model.c: model_variable, model_defaults, model_check_inputs), so no name or reference is
    written by hand in C."""
    vs = variables(spec)
    check_references(vs)
    # the probes' references are VR_PROBE0 + 3 i + component: no define per probe name
    lines = [f"#define VR_{var.name.upper()} {var.vr}" for var in vs if not var.member.startswith("probe_uvw")]
    lines.append(f"#define VR_PROBE0 {VR_PROBE0}")
    model_vars = [v for v in vs if v.type == "Float64" and v.member and v.variability != "constant"]
    start = 0
    rows, inputs = [], []
    for var in model_vars:
        offset = start if var.writable else -1
        rows.append(f"    X({var.vr}, {var.member}, {var.size}, {var.writable}, {offset})")
        if var.writable:
            lo = _c_literal(var.min) if var.min is not None else "-HUGE_VAL"
            hi = _c_literal(var.max) if var.max is not None else "HUGE_VAL"
            inputs.append(f'    X("{var.name}", {var.member}, {var.size}, {lo}, {hi})')
            start += var.size
    consts = [f"    X({v.vr}, {v.member}, {v.size})" for v in vs if v.variability == "constant"]
    lines.append("/* X(vr, ModelData member, count, writable, offset into T_START or -1) */")
    lines.append("#define MODEL_VARIABLES(X) \\\n" + " \\\n".join(rows))
    lines.append("/* X(name, ModelData member, count, min, max): the inputs and parameters (model_check_inputs) */")
    lines.append("#define SETTABLE_VARIABLES(X) \\\n" + " \\\n".join(inputs))
    lines.append("/* X(vr, generated table, count): the constant outputs */")
    lines.append("#define CONSTANT_VARIABLES(X) \\\n" + " \\\n".join(consts))
    return lines


def _range_attrs(var: Variable) -> str:
    """The min and max attributes of a variable with a range (the same in both FMI versions)."""
    lo = f' min="{_c_literal(var.min)}"' if var.min is not None else ""
    return lo + (f' max="{_c_literal(var.max)}"' if var.max is not None else "")


def _starts(var: Variable) -> str:
    return " ".join(_c_literal(x) for x in var.start)


def render_model_description(spec: FmuSpec, model_identifier: str = "rotor_inflow") -> str:
    """FMI 3.0 modelDescription.xml from the variable table (arrays with their dimensions)."""
    vs = variables(spec)
    rows = []
    for var in vs:
        attrs = (f'name="{var.name}" valueReference="{var.vr}" causality="{var.causality}" '
                 f'variability="{var.variability}"')
        if var.variability == "constant":
            attrs += ' initial="exact"'
        if var.unit:
            attrs += f' unit="{var.unit}"'
        if var.start is not None:
            attrs += f' start="{_starts(var)}"'
        attrs += _range_attrs(var)
        attrs += f' description="{escape(var.description, {chr(34): "&quot;"})}"'
        if var.shape:
            dims = "".join(f'\n      <Dimension start="{d}"/>' for d in var.shape)
            rows.append(f"    <{var.type} {attrs}>{dims}\n    </{var.type}>")
        else:
            rows.append(f"    <{var.type} {attrs}/>")
    outs = [var for var in vs if var.causality == "output"]
    structure = "\n".join(f'    <Output valueReference="{var.vr}"/>' for var in outs)
    structure += "\n" + "\n".join(f'    <InitialUnknown valueReference="{var.vr}"/>' for var in outs
                                   if var.variability != "constant")  # fmt: skip
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="rotor_inflow" instantiationToken="{spec.token()}"
  description="Finite-state nonlinear inflow (Huang-Peters) of a lifting rotor, truncation ({spec.odd}, {spec.even}); \
any communication step, in equal internal steps of at most {spec.step_s} s"
  generationTool="rotor-inflow" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true"
    fixedInternalStepSize="{_c_literal(spec.step_s)}" canGetAndSetFMUState="true" canSerializeFMUState="true"
    canBeInstantiatedOnlyOncePerProcess="false" hasEventMode="false" providesIntermediateUpdate="false"/>
{_unit_xml(spec.rotor is not None)}
  <DefaultExperiment startTime="0.0" stepSize="{_c_literal(spec.step_s)}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
{structure}
  </ModelStructure>
</fmiModelDescription>
"""


_IMPLEMENTED3 = {
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution", "fmi3FreeInstance", "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode", "fmi3EnterEventMode", "fmi3Terminate", "fmi3Reset", "fmi3GetFloat64",
    "fmi3SetFloat64", "fmi3GetInt64", "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState", "fmi3DeserializeFMUState", "fmi3EnterStepMode",
    "fmi3DoStep",
}  # fmt: skip


def render_unsupported_fmi3(function_types_h: str) -> str:
    """Definitions returning fmi3Error (with a log-free body) for every FMI 3 function not in fmi3.c, generated from
    the standard's own fmi3FunctionTypes.h so every exported symbol exists with its exact signature."""
    out = ["/* generated: the FMI 3 functions this FMU does not support */", '#include "fmi3Functions.h"', ""]
    pattern = re.compile(r"typedef\s+fmi3Status\s+(fmi3\w+)TYPE\s*\(([^;]*?)\);", re.S)
    for name, params in pattern.findall(function_types_h):
        if name in _IMPLEMENTED3:
            continue
        args = [a.strip() for a in params.replace("\n", " ").split(",") if a.strip()]
        names = []
        for a in args:
            m = re.search(r"(\w+)\s*(\[\s*\])?\s*$", a)
            names.append(m.group(1))
        body = " ".join(f"(void){n};" for n in names)
        out.append(f"fmi3Status {name}({', '.join(args)}) {{ {body} return fmi3Error; }}")
    return "\n".join(out) + "\n"


def write_sources(spec: FmuSpec, folder: Path, function_types_h: str | None) -> list[Path]:
    """config.h and model_data.c, and for FMI 3 (``function_types_h`` given) the unsupported-function stubs."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {"config.h": render_config_h(spec), "model_data.c": render_model_data_c(spec)}
    if function_types_h is not None:
        files["fmi3_unsupported.c"] = render_unsupported_fmi3(function_types_h)
    paths = []
    for name, text in files.items():
        p = folder / name
        p.write_text(text)
        paths.append(p)
    return paths


def render_model_description_fmi2(spec: FmuSpec, source_files: list[str], model_identifier: str = "rotor_inflow"):
    """FMI 2.0 modelDescription.xml from the variable table: arrays as one scalar per element (``name_i``)."""
    vs = variables(spec)
    check_references(vs, fmi=2)
    rows: list[str] = []
    outputs: list[int] = []
    initial: list[int] = []
    for var in vs:
        for k, (name, vr, idx) in enumerate(var.scalars()):
            desc = var.description if not idx else f"{var.description} [element {', '.join(map(str, idx))}]"
            attrs = f' unit="{var.unit}"' if var.unit and var.type == "Float64" else ""
            if var.start is not None:
                attrs += f' start="{_c_literal(var.start[k])}"'
            attrs += _range_attrs(var)
            ini = ' initial="exact"' if var.variability in ("constant", "fixed") else ""
            tag = "Integer" if var.type == "Int64" else "Real"
            rows.append(f'    <ScalarVariable name="{name}" valueReference="{vr}" causality="{var.causality}" '
                        f'variability="{var.variability}"{ini} description="{escape(desc, {chr(34): "&quot;"})}">'
                        f"<{tag}{attrs}/></ScalarVariable>")  # fmt: skip
            if var.causality == "output":
                outputs.append(len(rows))
                if var.variability != "constant":
                    initial.append(len(rows))
    sources = "\n".join(f'      <File name="{f}"/>' for f in source_files)
    out_xml = "\n".join(f'      <Unknown index="{k}"/>' for k in outputs)
    init_xml = "\n".join(f'      <Unknown index="{k}"/>' for k in initial)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="rotor_inflow" guid="{spec.token()}"
  description="Finite-state inflow (Huang-Peters), ({spec.odd}, {spec.even}); any communication step, in equal \
internal steps of at most {spec.step_s} s"
  generationTool="rotor-inflow" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canBeInstantiatedOnlyOncePerProcess="false">
    <SourceFiles>
{sources}
    </SourceFiles>
  </CoSimulation>
{_unit_xml(spec.rotor is not None)}
  <DefaultExperiment startTime="0.0" stepSize="{_c_literal(spec.step_s)}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{out_xml}
    </Outputs>
    <InitialUnknowns>
{init_xml}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""
