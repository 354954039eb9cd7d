"""The rotor FMU's generated tables (``rotor-inflow fmu build --rotor``): the rotor's numbers as compiled-in constants
(element radii and spans, chord, twist, the airfoil grid, hub and mass constants) and the two maps that couple its
blades to the inflow in every internal step (fmu/runtime/rotor.c):

* the on-disk inflow at the element radii from the states: w(r_e, ψ)/(ΩR) = Σ_m [A_m(r_e) cos mψ + B_m(r_e) sin mψ]
  with A_m(r_e) = Σ_(j: m_j = m) G_j(r_e) g_j over the cosine set and B_m likewise over the sine set, g = M_NH α in
  the rotor's own azimuth, hub-fixed; G is the Nowak–He field on the disk (η = 0, ``FieldMap``'s NH rows, as the
  disk grid's, docs/theory.md §4.4) times M_NH⁻¹, at ψ = 0 (the sine set's rows equal the cosine set's of the same
  (m, n): the same radial functions, and M_NH's sine blocks are the cosine blocks);
* the element loads onto τ (docs/theory.md §2.3, ``FiniteStateModel.radial_projection``): rows ½ φ_n^m(r_e)/π_m
  times the element's span R Δr̄_e, per odd state in the ``tau`` input's order.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from inflow_core.errors import InflowConfigError
from inflow_core.model import FiniteStateModel
from inflow_core.outputs import FieldMap
from inflow_core.rotor.description import RotorDescription
from inflow_core.stepper import STAGE_REFRESH

#: [s] the rotor FMU's time between the periodic refreshes of the stage LU and of the mean-inflow row
#: (inflow_core.stepper): STAGE_REFRESH steps of the 1/120 s step at which ROTOR_STAGE_MAX_CHANGE was measured.  The
#: refinement's error is O(ε²), ε the coefficients' change since the refresh (X, V: set by the flight and the blades'
#: Nb/rev loads over that time, not by the step), so an interval of time keeps ε at any step; a count of steps
#: would refresh 8.3 times as often at 1 ms for nothing.  Its accuracy against an LU every step: docs/rotor_fmu.md
ROTOR_REFRESH_S = STAGE_REFRESH / 120.0


def rotor_refresh_steps(step_s: float, rotor_speed: float) -> int:
    """The rotor FMU's refresh interval [steps] (``FmuSpec.refresh_steps``): the largest divisor in
    [STAGE_REFRESH, ROTOR_REFRESH_S / step_s] of the steps of a revolution at ``rotor_speed`` [rad/s] in the
    initialisation's march (ceil(T / h − 10⁻⁹), rotor.c), so that its schedule repeats every revolution and a
    periodic state is periodic to rounding (the march, jsbsim_bridge.validate_rotor); without such a divisor
    ROTOR_REFRESH_S / step_s itself, and never fewer than STAGE_REFRESH steps (a step past 1/120 s)."""
    if not (math.isfinite(step_s) and step_s > 0 and math.isfinite(rotor_speed) and rotor_speed > 0):
        raise InflowConfigError(f"step_s = {step_s!r} s and rotor_speed = {rotor_speed!r} rad/s must be finite and > 0")
    most = max(STAGE_REFRESH, math.floor(ROTOR_REFRESH_S / step_s + 1e-9))
    revolution = math.ceil(2.0 * math.pi / rotor_speed / step_s - 1e-9)
    divisors = [d for d in range(STAGE_REFRESH, most + 1) if revolution % d == 0]
    return divisors[-1] if divisors else most


def check_rotor(rotor: RotorDescription) -> None:
    """What the build needs of a rotor beyond RotorDescription's own checks, again at build time (a description's
    tables are arrays, which a caller can change after construction): its airfoil table's own checks (α strictly
    increasing over [−π, π], Mach increasing, finite values of the right shape: ``AirfoilTable``), the hub's and
    the blades' mass (``inflow_core.rotor.hub.hub_model``) and a chord > 0 at every element."""
    from inflow_core.rotor.hub import hub_model

    dataclasses.replace(rotor.airfoil)  # AirfoilTable.__post_init__ checks the table as it is now
    hub_model(rotor)
    if not np.all(rotor.chord_m(rotor.element_radii()) > 0):
        where = f"{rotor.path}: " if rotor.path else ""
        raise InflowConfigError(f"{where}chord_m must be > 0 at every element")


def element_inflow_map(model: FiniteStateModel, r_bar) -> tuple[np.ndarray, np.ndarray]:
    """G of the module docstring: (cos states × elements, sin states × elements), the on-disk NH inflow over ΩR per
    unit of M_NH α and of cos mψ (cosine set) or sin mψ (sine set) at the radii ``r_bar``."""
    r = np.asarray(r_bar, dtype=float)
    pts = np.column_stack([-r, np.zeros_like(r), np.zeros_like(r)])  # ψ = 0: (x, y) = (−r cos ψ, r sin ψ)
    fmap = FieldMap(model, pts, in_plane=False, downstream=False)
    g = (np.hstack(fmap.nh) @ model.alpha_from_nh()).T  # by state, elements across
    nc = model.cos.size
    cos_rows = g[:nc]
    sin_rows = np.array([cos_rows[model.cos.states.index(s)] for s in model.sin.states]).reshape(-1, r.size)
    return cos_rows, sin_rows


def element_tau_rows(model: FiniteStateModel, rotor: RotorDescription) -> np.ndarray:
    """(odd states × elements) rows of the τ projection in the tau input's order (the cosine set's odd states, then
    the sine set's): ½ φ_n^m(r_e)/π_m · R Δr̄_e, so that τ_k = Σ_blades trig(m_k ψ_b) Σ_e rows_ke f_be / (ρΩ²R⁴)
    with f the running normal load [N/m] (docs/theory.md §2.3)."""
    spans = np.diff(rotor.element_edges()) * rotor.radius_m
    rows = [radial for radial, _ in model.radial_projection(rotor.element_radii())]
    return np.vstack(rows) * spans[None, :]


def rotor_tables(spec) -> dict[str, np.ndarray]:
    """The rotor's generated tables (model_data.c), the RotorConst arrays of fmu/runtime/rotor_blades.h: element
    centres and spans [m], chord [m] and twist [rad] at the centres, the airfoil grid, the inflow maps and τ rows."""
    from inflow_core.rotor.blades import alpha_buckets

    rotor = spec.rotor
    model = FiniteStateModel(spec.odd, spec.even)
    r_bar = rotor.element_radii()
    af = rotor.airfoil
    g_cos, g_sin = element_inflow_map(model, r_bar)
    return {
        "T_AF_BUCKETS": alpha_buckets(af.alpha_rad),  # the section lookup's index (rotor_blades.h: alpha_buckets)
        "T_ROTOR_R": r_bar * rotor.radius_m,
        "T_ROTOR_SPAN": np.diff(rotor.element_edges()) * rotor.radius_m,  # inflow_core.rotor.blades: span_m
        "T_ROTOR_CHORD": np.asarray(rotor.chord_m(r_bar), dtype=float),
        "T_ROTOR_TWIST": np.asarray(rotor.twist_rad(r_bar), dtype=float),
        "T_AF_ALPHA": np.asarray(af.alpha_rad, dtype=float),
        "T_AF_MACH": np.asarray(af.mach, dtype=float),
        "T_AF_CL": np.asarray(af.cl, dtype=float).ravel(),
        "T_AF_CD": np.asarray(af.cd, dtype=float).ravel(),
        "T_AF_CM": np.asarray(af.cm, dtype=float).ravel(),
        "T_ELEM_GC": g_cos.ravel(),
        "T_ELEM_GS": g_sin.ravel() if g_sin.size else np.zeros(1),
        "T_M_S": np.array([m for m, _ in model.sin.states] or [0], dtype=np.int32),
        "T_ELEM_TAU": element_tau_rows(model, rotor).ravel(),
    }


def rotor_constants(spec) -> tuple[dict[str, int], dict[str, float]]:
    """config.h's rotor defines: sizes and flags (integers) and the hub's and blades' constants (doubles), from
    inflow_core.rotor.hub.hub_model (which checks them)."""
    from inflow_core.rotor.blades import MAX_SUBSTEP_RAD, alpha_buckets
    from inflow_core.rotor.hub import hub_model

    rotor = spec.rotor
    hub = hub_model(rotor)
    kinds = {"articulated": 0, "hingeless": 1, "teetering": 2}  # rotor_blades.h: ROTOR_HUB_*
    ints = {"ROTOR_NB": rotor.blades, "ROTOR_NE": rotor.elements, "ROTOR_HUB_KIND": kinds[hub.kind],
            "ROTOR_HAS_LAG": int(hub.has_lag), "ROTOR_N_ALPHA": rotor.airfoil.alpha_rad.size,
            "ROTOR_N_MACH": rotor.airfoil.mach.size,
            "ROTOR_N_ALPHA_BUCKETS": alpha_buckets(rotor.airfoil.alpha_rad).size}  # fmt: skip
    doubles = {"ROTOR_SENSE": float(rotor.rotation_sense), "ROTOR_RADIUS": rotor.radius_m,
               "ROTOR_BODY_MASS": hub.body.mass_kg, "ROTOR_BODY_S": hub.body.s_kgm, "ROTOR_BODY_I": hub.body.i_kgm2,
               "ROTOR_HINGE": hub.hinge_m, "ROTOR_LAG_LINK": hub.lag_link_m, "ROTOR_UNDERSLING": hub.undersling_m,
               "ROTOR_PRECONE": hub.precone_rad, "ROTOR_TAN_DELTA3": hub.tan_delta3,
               "ROTOR_FLAP_SPRING": hub.flap_spring, "ROTOR_LAG_SPRING": hub.lag_spring,
               "ROTOR_LAG_DAMPER": hub.lag_damper, "ROTOR_MAX_SUBSTEP": MAX_SUBSTEP_RAD}  # fmt: skip
    return ints, doubles
