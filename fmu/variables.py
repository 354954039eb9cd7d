"""The FMU's variables, declared once: name, value reference, causality, variability, unit, start, range,
description, shape and the C runtime's ModelData member behind each.  Both model descriptions, ``config.h``'s value
references and variable tables, the Python tuples the oracle, the soak and the bridge use, and ``docs/fmu.md`` are
generated from :func:`variables`.

Value references are a contract with users' masters: a variable keeps its reference across builds.  An array is one
variable in FMI 3 (with its dimensions) and one scalar per element in FMI 2 (``name_i`` or ``name_i_j``, value
reference ``vr + flat index``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inflow_core.errors import InflowConfigError
from inflow_core.model import FiniteStateModel

#: the references of the scalar variables and of the arrays' first elements
VR = {
    "time": 0, "rotor_speed": 1, "air_density": 2, "freestream_x": 3, "freestream_y": 4, "freestream_z": 5,
    "thrust": 6, "roll_moment": 7, "pitch_moment": 8, "blade_azimuth": 9, "radius": 10, "rotation_sense": 11,
    "lambda_0": 20, "lambda_1c": 21, "lambda_1s": 22, "mean_inflow": 23, "wake_skew": 24, "mass_flow": 25,
    "clamp_count": 26, "vrs_model": 12, "ground_height": 13, "ground_normal_x": 14, "ground_normal_y": 15,
    "ground_normal_z": 16, "disk_inflow": 30, "tau": 10000, "blade_normal_force": 20000, "blade_radii": 30000,
    "disk_grid_r": 40000, "disk_grid_psi": 50000,
}  # fmt: skip
#: probe i's u, v, w are VR_PROBE0 + 3 i + (0, 1, 2)
VR_PROBE0 = 100
#: the rotor FMU's own variables (``--rotor``): inputs from 1000, outputs from 1100, the per-blade arrays from 60000,
#: clear of the inflow FMU's references (probes end below 1000: at most 256 of them)
VR_ROTOR = {
    "theta_0": 1000, "theta_1c": 1001, "theta_1s": 1002, "speed_of_sound": 1003,
    "hub_rate_x": 1004, "hub_rate_y": 1005, "hub_rate_z": 1006,
    "hub_angular_acceleration_x": 1007, "hub_angular_acceleration_y": 1008, "hub_angular_acceleration_z": 1009,
    "hub_specific_force_x": 1010, "hub_specific_force_y": 1011, "hub_specific_force_z": 1012,
    "trim_revolutions": 1013, "trim_tolerance": 1014,
    "hub_force_x": 1100, "hub_force_y": 1101, "hub_force_z": 1102,
    "hub_moment_x": 1103, "hub_moment_y": 1104, "hub_moment_z": 1105, "shaft_torque": 1106, "shaft_power": 1107,
    "beta_0": 1108, "beta_1c": 1109, "beta_1s": 1110, "blade1_azimuth": 1111, "thrust_coefficient": 1112,
    "trim_residual": 1113, "flap_angle": 60000, "lag_angle": 61000,
}  # fmt: skip
#: the rotor FMU's scalar Float64 inputs besides rotor_speed, air_density and freestream_x/y/z, in the order the
#: oracle and the tests pass them
ROTOR_INPUTS = ("theta_0", "theta_1c", "theta_1s", "speed_of_sound", "hub_rate_x", "hub_rate_y", "hub_rate_z",
                "hub_angular_acceleration_x", "hub_angular_acceleration_y", "hub_angular_acceleration_z",
                "hub_specific_force_x", "hub_specific_force_y", "hub_specific_force_z")  # fmt: skip
#: the rotor FMU's scalar Float64 outputs besides the inflow FMU's
ROTOR_OUTPUTS = ("hub_force_x", "hub_force_y", "hub_force_z", "hub_moment_x", "hub_moment_y", "hub_moment_z",
                 "shaft_torque", "shaft_power", "beta_0", "beta_1c", "beta_1s", "blade1_azimuth",
                 "thrust_coefficient", "trim_residual")  # fmt: skip
#: |blade pitch| above this is refused [rad]: 57°, beyond any swashplate (a degree given as radians, not a control)
PITCH_LIMIT_RAD = 1.0
#: the speed of sound's start [m/s]: ISA sea level, sqrt(1.4 · 287.05287 · 288.15)
SPEED_OF_SOUND_ISA = 340.294
#: the initialisation's march (rotor_reference, rotor.c): at most this many revolutions, ended when the largest
#: change over one is at most the tolerance [rad]; parameters of the rotor FMU with these starts
TRIM_REVOLUTIONS = 40
TRIM_TOLERANCE = 1e-9
#: trim_revolutions above this are refused: 1000 revolutions of the AH-1S are 3 min of rotor time per trim
MAX_TRIM_REVOLUTIONS = 1000
#: [m/s²] standard gravity (the CGPM's 1901 value, exact): the specific force of a hub at rest
STANDARD_GRAVITY = 9.80665
#: the scalar Float64 inputs, in the order the oracle, the soak and the bridge pass them
INPUTS = ("rotor_speed", "air_density", "freestream_x", "freestream_y", "freestream_z", "thrust", "roll_moment",
          "pitch_moment")  # fmt: skip
#: the scalar Float64 outputs
OUTPUTS = ("lambda_0", "lambda_1c", "lambda_1s", "mean_inflow", "wake_skew", "mass_flow")

#: |τ| above this is refused: loads over ρπR²(ΩR)², so 1e3 is 10^5 times a rotor's C_T (a unit error, not a load)
TAU_LIMIT = 1e3
#: build-time limits of the blade-load input (the issue's contract: a blade-element model of up to 8 blades and 64
#: stations per blade)
MAX_BLADES = 8
MAX_BLADE_STATIONS = 64


@dataclass(frozen=True)
class Variable:
    """One FMU variable.  ``member`` is the C expression of its ModelData member (first element for arrays), or the
    generated constant table for a constant output; ``shape`` is () for a scalar."""

    name: str
    vr: int
    causality: str  # "independent", "input", "parameter", "output"
    variability: str  # "continuous", "discrete", "fixed", "constant"
    description: str
    unit: str = ""
    start: tuple[float, ...] | None = None  # flat, C order; None for outputs
    min: float | None = None
    max: float | None = None
    shape: tuple[int, ...] = ()
    member: str = ""
    type: str = "Float64"  # "Float64" or "Int64"

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def writable(self) -> int:
        """0 output, 1 input, 2 parameter (the runtime's model_variable convention)."""
        return {"input": 1, "parameter": 2}.get(self.causality, 0)

    def scalars(self) -> list[tuple[str, int, tuple[int, ...]]]:
        """The FMI 2 scalars: (name, value reference, index) per element, C order."""
        if not self.shape:
            return [(self.name, self.vr, ())]
        return [(self.name + "".join(f"_{i}" for i in idx), self.vr + k, idx)
                for k, idx in enumerate(np.ndindex(*self.shape))]  # fmt: skip


def tau_names(model: FiniteStateModel) -> list[str]:
    """The ``tau`` input's element names: the odd states of the cosine set, then of the sine set."""
    return [f"{kind}{m},{n}" for kind, sset in (("c", model.cos), ("s", model.sin))
            for (m, n) in sset.states[: sset.n_odd]]  # fmt: skip


def default_blade_radii(n: int) -> np.ndarray:
    """The blade stations' default radii over R: the centres of n elements of equal width spanning the blade."""
    return (np.arange(n) + 0.5) / n


def station_widths(radii) -> np.ndarray:
    """The span r̄ each blade station carries: from the midpoints to its neighbours, the ends extended by half a
    spacing within [0, 1] (blade.c: blade_prepare)."""
    r = np.asarray(radii, dtype=float)
    edges = np.concatenate([[max(0.0, r[0] - 0.5 * (r[1] - r[0]))], 0.5 * (r[:-1] + r[1:]),
                            [min(1.0, r[-1] + 0.5 * (r[-1] - r[-2]))]])  # fmt: skip
    return np.diff(edges)


def variables(spec) -> tuple[Variable, ...]:
    """Every variable of an FMU built from ``spec`` (a ``generate.FmuSpec``), in model-description order."""
    model = FiniteStateModel(spec.odd, spec.even)
    n_tau = model.cos.n_odd + model.sin.n_odd
    v = _flight_inputs(spec)
    if spec.rotor is not None:
        return tuple(v + _rotor_inputs(spec) + _law_variables(spec) + _inflow_outputs(spec) + _rotor_outputs(spec))
    v += [
        Variable("thrust", VR["thrust"], "input", "continuous", "rotor thrust, positive up the shaft", "N", (0.0,),
                 member="thrust"),
        Variable("roll_moment", VR["roll_moment"], "input", "continuous",
                 "aerodynamic hub moment about hub x (right side down +)", "N.m", (0.0,), member="roll_moment"),
        Variable("pitch_moment", VR["pitch_moment"], "input", "continuous",
                 "aerodynamic hub moment about hub y (nose up +)", "N.m", (0.0,), member="pitch_moment"),
    ]  # fmt: skip
    if n_tau:
        v.append(Variable(
            "tau", VR["tau"], "input", "continuous",
            "optional pressure loads τ over ρπR²(ΩR)² (docs/theory.md §2.3), added to those of thrust, moments and "
            "blade forces; in the rotor's own azimuth from the tail, hub-fixed; elements: "
            + ", ".join(tau_names(model)),
            start=(0.0,) * n_tau, min=-TAU_LIMIT, max=TAU_LIMIT, shape=(n_tau,), member="tau_in[0]"))  # fmt: skip
    if spec.blades:
        nb, nr = spec.blades, spec.blade_stations
        v += [
            Variable("blade_normal_force", VR["blade_normal_force"], "input", "continuous",
                     f"optional running normal load of each blade element [N/m] ({nb} blades × {nr} stations, blade "
                     "major), positive up the shaft; projected onto τ with the blade azimuths (docs/theory.md §2.3) "
                     "and added to the other loads", "N/m", (0.0,) * (nb * nr), shape=(nb, nr),
                     member="blade_force[0]"),
            Variable("blade_azimuth", VR["blade_azimuth"], "input", "continuous",
                     "azimuth ψ of blade 1 from the tail in the rotation direction (blade k at ψ + 2π(k−1)/N_b)", "rad",
                     (0.0,), member="blade_azimuth"),
            Variable("blade_radii", VR["blade_radii"], "parameter", "fixed",
                     "radii r/R of the blade stations, strictly increasing in [0, 1]: each station carries its load "
                     "over the span from the midpoints to its neighbours (the ends extended by half a spacing, "
                     "within [0, 1])", "", tuple(default_blade_radii(nr)), 0.0, 1.0, shape=(nr,),
                     member="blade_radii[0]"),
        ]  # fmt: skip
    v += [
        Variable("radius", VR["radius"], "parameter", "fixed",
                 "rotor radius R (> 0; with probes, the build radius the probe maps were made for)", "m",
                 (spec.radius_m,), member="radius"),
        Variable("rotation_sense", VR["rotation_sense"], "parameter", "fixed",
                 "+1 counter-clockwise seen from above, -1 clockwise", "", (1.0,), member="rotation_sense"),
    ]  # fmt: skip
    return tuple(v + _law_variables(spec) + _inflow_outputs(spec))


#: the ground_height input's start [m]: far beyond 10 R (the ground's fade ends at a hub height of 10 R): no ground
GROUND_HEIGHT_START = 1.0e4


def _law_variables(spec) -> list[Variable]:
    """The mass-flow law's parameter (both FMUs) and, with ``spec.ground``, the ground plane's inputs."""
    v = [Variable("vrs_model", VR["vrs_model"], "parameter", "fixed",
                  "the mass-flow law (docs/theory.md §7.6): 0 momentum theory, 1 Johnson's baseline curve, 2 Johnson's "
                  "empirical curve with the vortex-ring increment (a whole number)", "", (0.0,), 0.0, 2.0,
                  member="vrs_model")]  # fmt: skip
    if not spec.ground:
        return v
    hub = HUB_AXES
    v.append(Variable("ground_height", VR["ground_height"], "input", "continuous",
                      "height of the hub above the ground plane along its normal (> 0; docs/theory.md §7.5): the "
                      "ground's image fades out between 6 R and 10 R, a larger value means no ground; the disk's "
                      "lowest point is kept 0.25 R above the ground (a lower hub is raised to it, counted)", "m",
                      (GROUND_HEIGHT_START,), member="ground_height"))  # fmt: skip
    for k, axis in enumerate("xyz"):
        v.append(Variable(f"ground_normal_{axis}", VR[f"ground_normal_{axis}"], "input", "continuous",
                          f"the ground plane's unit normal from the hub toward the ground, component along hub {axis} "
                          f"({hub}; unit length to 1e-6, within 60 deg of the shaft): (0, 0, 1) for level ground "
                          "under a level rotor", "", (1.0 if axis == "z" else 0.0,), -1.0, 1.0,
                          member=f"ground_normal[{k}]"))  # fmt: skip
    return v


#: the hub frame, as the descriptions name it
HUB_AXES = "hub frame: x to the nose, y right, z down the shaft"


def _flight_inputs(spec) -> list[Variable]:
    """The inputs both FMUs share: rotor speed, density and the air's velocity relative to the hub."""
    hub = HUB_AXES
    return [  # fmt: skip
        Variable("time", VR["time"], "independent", "continuous", "simulation time", unit="s"),
        Variable("rotor_speed", VR["rotor_speed"], "input", "continuous", "rotor angular speed Ω (> 0)", "rad/s",
                 (spec.default_rotor_speed,), member="rotor_speed"),
        Variable("air_density", VR["air_density"], "input", "continuous", "air density ρ (> 0)", "kg/m3", (1.225,),
                 member="air_density"),
        Variable("freestream_x", VR["freestream_x"], "input", "continuous",
                 f"air velocity relative to the hub along hub x ({hub}): < 0 in forward flight", "m/s", (0.0,),
                 member="freestream[0]"),
        Variable("freestream_y", VR["freestream_y"], "input", "continuous",
                 "air velocity relative to the hub along hub y (right)", "m/s", (0.0,), member="freestream[1]"),
        Variable("freestream_z", VR["freestream_z"], "input", "continuous",
                 "air velocity relative to the hub along hub z (down the shaft): > 0 in a climb", "m/s", (0.0,),
                 member="freestream[2]"),
    ]  # fmt: skip


def _inflow_outputs(spec) -> list[Variable]:
    """The inflow's outputs, which the rotor FMU has too: λ's, flow, clamps, the disk grid, the probes."""
    from .generate import grid_azimuths, grid_radii  # the disk grid's definition lives with the tables

    n_grid = spec.grid_radii * spec.grid_azimuths
    hub = HUB_AXES
    v = [
        Variable("lambda_0", VR["lambda_0"], "output", "continuous",
                 "Pitt–Peters λ_0 over ΩR: the Galerkin projection of the disk inflow (positive down)",
                 member="lambda_0"),
        Variable("lambda_1c", VR["lambda_1c"], "output", "continuous",
                 "Pitt–Peters λ_1c over ΩR, in the rotor's own azimuth from the tail, hub-fixed", member="lambda_1c"),
        Variable("lambda_1s", VR["lambda_1s"], "output", "continuous", "Pitt–Peters λ_1s over ΩR",
                 member="lambda_1s"),
        Variable("mean_inflow", VR["mean_inflow"], "output", "continuous",
                 "momentum mean inflow λ_m over ΩR (docs/theory.md §2.6)", member="lambda_m"),
        Variable("wake_skew", VR["wake_skew"], "output", "continuous", "wake skew angle χ (docs/theory.md §2.6)",
                 "rad", member="skew"),
        Variable("mass_flow", VR["mass_flow"], "output", "continuous", "mass-flow parameter V_m over ΩR",
                 member="v_m"),
        Variable("clamp_count", VR["clamp_count"], "output", "discrete",
                 "uses of the named clamps since initialisation: the mass-flow floor, the wake tables' last skew "
                 "node, the wake history's length"
                 + (", a blade section's Mach number beyond the airfoil table's (held at its end)" if spec.rotor
                    else ""), type="Int64"),
        Variable("disk_inflow", VR["disk_inflow"], "output", "continuous",
                 f"induced velocity (positive down the shaft) at the {n_grid} disk grid points, radius major "
                 "(disk_grid_r, disk_grid_psi)", "m/s", shape=(n_grid,), member="disk_w[0]"),
        Variable("disk_grid_r", VR["disk_grid_r"], "output", "constant",
                 "radius r/R of each disk_inflow point (equal-area rings)", "",
                 tuple(np.repeat(grid_radii(spec.grid_radii), spec.grid_azimuths)), shape=(n_grid,),
                 member="T_GRID_R"),
        Variable("disk_grid_psi", VR["disk_grid_psi"], "output", "constant",
                 "hub azimuth of each disk_inflow point from the tail toward the right (starboard): the rotor "
                 "azimuth ψ of a counter-clockwise rotor", "rad",
                 tuple(np.tile(grid_azimuths(spec.grid_azimuths), spec.grid_radii)), shape=(n_grid,),
                 member="T_GRID_PSI"),
    ]  # fmt: skip
    for i, p in enumerate(spec.probes):
        where = "below the disk: the adjoint wake with delays" if p.z > 0 else "on or above the disk"
        for j, comp in enumerate("uvw"):
            v.append(Variable(f"{p.name}_{comp}", VR_PROBE0 + 3 * i + j, "output", "continuous",
                              f"induced velocity {comp} at probe {p.name} ({p.x}, {p.y}, {p.z}) m, {hub} ({where})",
                              "m/s", member=f"probe_uvw[{3 * i + j}]"))  # fmt: skip
    return v


def _rotor_inputs(spec) -> list[Variable]:
    """The rotor FMU's controls and hub motion (its loads come from its blades: no thrust, moment or τ input)."""
    def scalar(name, desc, unit, start=0.0, lo=None, hi=None, member=""):
        return Variable(name, VR_ROTOR[name], "input", "continuous", desc, unit, (start,), lo, hi, member=member)

    lim = PITCH_LIMIT_RAD
    v = [
        scalar("theta_0", "collective blade pitch θ_0 at the swashplate (the pitch where the twist is zero)", "rad",
               0.0, -lim, lim, "theta[0]"),
        scalar("theta_1c", "cyclic pitch θ_1c: blade pitch θ_0 + twist + θ_1c cos ψ + θ_1s sin ψ, ψ the "
               "blade's azimuth from the tail in the rotation direction", "rad", 0.0, -lim, lim, "theta[1]"),
        scalar("theta_1s", "cyclic pitch θ_1s (the sin ψ term of the blade pitch)", "rad", 0.0, -lim, lim,
               "theta[2]"),
        scalar("speed_of_sound", "speed of sound a (> 0): the sections' Mach number", "m/s", SPEED_OF_SOUND_ISA,
               member="speed_of_sound"),
    ]  # fmt: skip
    for k, axis in enumerate("xyz"):
        v.append(scalar(f"hub_rate_{axis}", f"hub angular rate about hub {axis} ({HUB_AXES})", "rad/s",
                        member=f"hub_rate[{k}]"))
    for k, axis in enumerate("xyz"):
        v.append(scalar(f"hub_angular_acceleration_{axis}", f"hub angular acceleration about hub {axis}", "rad/s2",
                        member=f"hub_rate_dot[{k}]"))
    for k, axis in enumerate("xyz"):
        v.append(scalar(f"hub_specific_force_{axis}",
                        f"hub specific force (inertial acceleration minus gravity) along hub {axis}: (0, 0, −g) for "
                        "a hub at rest", "m/s2", -STANDARD_GRAVITY if axis == "z" else 0.0,
                        member=f"hub_accel[{k}]"))  # fmt: skip
    v += [
        Variable("trim_revolutions", VR_ROTOR["trim_revolutions"], "parameter", "fixed",
                 "initialisation: at most this many revolutions marched with the inputs held toward the periodic "
                 "steady state (a whole number)", "", (float(TRIM_REVOLUTIONS),), 1.0, float(MAX_TRIM_REVOLUTIONS),
                 member="trim_revolutions"),
        Variable("trim_tolerance", VR_ROTOR["trim_tolerance"], "parameter", "fixed",
                 "initialisation: the march ends after a revolution that changed the blade states (β, ζ [rad], "
                 "β̇/Ω, ζ̇/Ω) and λ_0, λ_1c, λ_1s by at most this", "", (TRIM_TOLERANCE,), 0.0,
                 member="trim_tolerance"),
    ]  # fmt: skip
    return v


def _rotor_outputs(spec) -> list[Variable]:
    """The rotor FMU's loads, flapping and trim outputs."""
    rotor = spec.rotor

    def out(name, desc, unit="", member="", shape=()):
        return Variable(name, VR_ROTOR[name], "output", "continuous", desc, unit, shape=shape, member=member)

    mean = "mean over the last communication step"
    v = []
    for k, axis in enumerate("xyz"):
        v.append(out(f"hub_force_{axis}", f"force the blades exert on the hub along hub {axis} ({mean})", "N",
                     f"hub_force[{k}]"))
    for k, axis in enumerate("xyz"):
        v.append(out(f"hub_moment_{axis}", f"moment the blades exert on the hub about its centre, about hub {axis} "
                     f"({mean})", "N.m", f"hub_moment[{k}]"))  # fmt: skip
    v += [
        out("shaft_torque", "the drag torque the blades exert on the shaft against the rotation (what the shaft "
            f"must deliver in steady running; {mean})", "N.m", "shaft_torque"),
        out("shaft_power", f"shaft power: torque × rotor speed ({mean})", "W", "shaft_power"),
        out("flap_angle", f"flap angle β of each of the {rotor.blades} blades, up positive"
            + (" (blade 1: β_p + β_T, blade 2: β_p − β_T; β_T the teeter angle)" if rotor.hub.kind == "teetering"
               else ""), "rad", "flap_angle[0]", (rotor.blades,)),
    ]  # fmt: skip
    if rotor.hub.lag_hinge_offset_m is not None:
        v.append(out("lag_angle", f"lag angle ζ of each of the {rotor.blades} blades, against the rotation positive",
                     "rad", "lag_angle[0]", (rotor.blades,)))
    v += [
        out("beta_0", "multiblade coning β_0", "rad", "flap_mbc[0]"),
        out("beta_1c", "multiblade longitudinal flapping β_1c (the cos ψ term of β, ψ from the tail)", "rad",
            "flap_mbc[1]"),
        out("beta_1s", "multiblade lateral flapping β_1s (the sin ψ term)", "rad", "flap_mbc[2]"),
        out("blade1_azimuth", "azimuth ψ of blade 1 from the tail in the rotation direction, in [0, 2π)", "rad",
            "blade1_azimuth"),
        out("thrust_coefficient", f"C_T = T / (ρπR²(ΩR)²), T the hub force up the shaft ({mean})", "",
            "thrust_coefficient"),
        out("trim_residual", "the periodic trim's residual: the largest change of the blade states and the λ's over "
            "the last revolution marched in initialisation (trim_tolerance; 0 after a step)", "", "trim_residual"),
    ]  # fmt: skip
    return v


def check_references(vs: tuple[Variable, ...], fmi: int = 3) -> None:
    """Every value reference is unique: the variables' (FMI 3, an array is one reference) or every scalar's (FMI 2,
    an array's elements take ``vr + flat index``, so arrays must not run into the next variable's references)."""
    seen: dict[int, str] = {}
    for var in vs:
        for name, vr, _ in var.scalars() if fmi == 2 else [(var.name, var.vr, ())]:
            if vr in seen:
                raise InflowConfigError(
                    f"FMI {fmi}: value reference {vr} of {name} is also {seen[vr]}'s (an array too long for FMI 2's "
                    "scalars: fewer disk grid points or blade elements)"
                )
            seen[vr] = name
