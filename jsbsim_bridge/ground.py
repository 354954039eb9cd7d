"""The ground under the aircraft, as the rotor FMU's inputs and the CSV see it: the hub's height above the terrain
and the ground plane's normal in hub axes, and the skids' height for a scenario's ``wheel_height_ft``.

JSBSim's ``position/h-agl-ft`` is the CG's height above the terrain (FGPropagate integrates the CG; checked against
each contact's own ``gear/unit[i]/AGL-ft`` in tests/test_ground_flight_geometry.py).  A point r of the aircraft
(body axes, from the CG) lies ``down(θ, φ) · r`` below the CG, with down(θ, φ) the local vertical (NED z) in body
axes, the third column of the local-to-body rotation of the Euler angles ψ, θ, φ (z-y-x):

    down = (−sin θ, cos θ sin φ, cos θ cos φ),

so the hub's height is h_hub = h_agl(CG) − down · r_hub.  The terrain is level (JSBSim's default ground: the
ellipsoid at ``position/terrain-elevation-asl-ft``), so its normal from the hub toward the ground is the local
down, turned into hub axes (``units.body_to_hub_vector``), and the hub's height along that normal is h_hub.  The
heading does not enter: the ground is level in every direction.

Every property read here is looked up once with ``get_node(name, False)`` and refused if JSBSim has none (a
misspelt name would otherwise read a new node's 0).
"""

from __future__ import annotations

import math

from rotor_inflow_fmu.variables import GROUND_HEIGHT_START

from inflow_core.ground import GROUND_MAX_TILT_DEG

from .coupling import BridgeError
from .units import FT_M, IN_M, HubFrame, body_to_hub_vector

#: the properties the feed reads each frame
CG_HEIGHT = "position/h-agl-ft"
ATTITUDE = ("attitude/theta-rad", "attitude/phi-rad")
TERRAIN = "position/terrain-elevation-asl-ft"
CG_STRUCTURAL = ("inertia/cg-x-in", "inertia/cg-y-in", "inertia/cg-z-in")
#: the ground-reaction units JSBSim calls gear (BOGEY contacts: the AH-1S's four skid points); STRUCTURE contacts
#: (the tail bumper) are ``contact/unit[i]`` and are not the landing gear
GEAR_UNIT = "gear/unit[{}]"


def local_down_body(theta_rad: float, phi_rad: float) -> tuple[float, float, float]:
    """The local vertical (down) in body axes at pitch θ and roll φ [rad] (module docstring)."""
    ct = math.cos(theta_rad)
    return (-math.sin(theta_rad), ct * math.sin(phi_rad), ct * math.cos(phi_rad))


def depth_below_cg(r_body, theta_rad: float, phi_rad: float) -> float:
    """How far the point r (body axes, from the CG; any length unit) lies below the CG, in that unit."""
    d = local_down_body(theta_rad, phi_rad)
    return d[0] * r_body[0] + d[1] * r_body[1] + d[2] * r_body[2]


def hub_height_m(cg_height_ft: float, theta_rad: float, phi_rad: float, frame: HubFrame) -> float:
    """The hub's height above level terrain [m] from the CG's [ft] and the attitude."""
    return cg_height_ft * FT_M - depth_below_cg(frame.hub_from_cg_body_m, theta_rad, phi_rad)


def ground_normal_hub(theta_rad: float, phi_rad: float, frame: HubFrame) -> tuple[float, float, float]:
    """The level ground's unit normal from the hub toward the ground, hub axes (the FMU's ``ground_normal_*``)."""
    return body_to_hub_vector(frame, local_down_body(theta_rad, phi_rad))


def clamp_tilt(n, max_tilt_deg: float | None = None) -> tuple[tuple[float, float, float], bool]:
    """The unit normal n (hub axes) turned toward the shaft (hub +z) to at most ``max_tilt_deg`` from it (None:
    :data:`MAX_TILT_DEG`), in the plane of n and the shaft (its tilt azimuth kept); and whether it was turned."""
    limit = math.radians(MAX_TILT_DEG if max_tilt_deg is None else max_tilt_deg)
    if n[2] >= math.cos(limit):
        return (n[0], n[1], n[2]), False
    horizontal = math.hypot(n[0], n[1])
    s = math.sin(limit) / horizontal
    return (n[0] * s, n[1] * s, math.cos(limit)), True


def _node(pm, name: str):
    n = pm.get_node(name, False)
    if n is None:
        raise BridgeError(f"JSBSim has no property {name!r}")
    return n


#: the largest angle between the ground's normal and the shaft the rotor FMU takes [deg] (its tables' last tilt
#: node); a steeper ground (the aircraft banked or pitched past it near the ground) is fed at this tilt, counted
MAX_TILT_DEG = GROUND_MAX_TILT_DEG - 1e-6  # a microdegree inside: the clamped normal's rounding stays within it
#: the rotor FMU's ground inputs for no ground: its start values (far beyond the image's fade-out at 10 R, where the
#: FMU's outputs are the ground-less FMU's to the bit: tests/test_fmu_ground.py)
NO_GROUND = (GROUND_HEIGHT_START, 0.0, 0.0, 1.0)


class GroundFeed:
    """The hub's height above the terrain and the ground's normal from the aircraft's state now (module
    docstring); :meth:`inputs` is the rotor FMU's ``ground_height``, ``ground_normal_x/y/z`` (the normal at most
    :data:`MAX_TILT_DEG` from the shaft, counted in ``tilt_clamps``), or :data:`NO_GROUND` with ``present`` False
    (the reference flight out of ground effect at the same height)."""

    def __init__(self, fdm, frame: HubFrame, present: bool = True) -> None:
        pm = fdm.get_property_manager()
        self.frame, self.present = frame, present
        #: frames whose normal was steeper than MAX_TILT_DEG from the shaft and fed at it (clamp_tilt)
        self.tilt_clamps = 0
        self.cg_height = _node(pm, CG_HEIGHT)
        self.attitude = tuple(_node(pm, p) for p in ATTITUDE)

    def hub_height_m(self) -> float:
        theta, phi = (n.get_double_value() for n in self.attitude)
        return hub_height_m(self.cg_height.get_double_value(), theta, phi, self.frame)

    def inputs(self) -> tuple[float, float, float, float]:
        """(ground_height [m], ground_normal_x, _y, _z [hub axes]) now."""
        if not self.present:
            return NO_GROUND
        theta, phi = (n.get_double_value() for n in self.attitude)
        n, clamped = clamp_tilt(ground_normal_hub(theta, phi, self.frame))
        self.tilt_clamps += clamped
        return (hub_height_m(self.cg_height.get_double_value(), theta, phi, self.frame), n[0], n[1], n[2])


def gear_points_body_ft(fdm) -> list[tuple[float, float, float]]:
    """The landing gear's contact points (``gear/unit[i]/{x,y,z}-position``, structural [in]) relative to the CG
    (``inertia/cg-*-in``), body axes [ft]; at least one, or a BridgeError."""
    pm = fdm.get_property_manager()
    cg = [_node(pm, p).get_double_value() for p in CG_STRUCTURAL]
    points = []
    i = 0
    while pm.get_node(GEAR_UNIT.format(i) + "/x-position", False) is not None:
        s = [_node(pm, GEAR_UNIT.format(i) + f"/{c}-position").get_double_value() for c in "xyz"]
        # structural (x aft, y right, z up) to body (x forward, y right, z down)
        points.append((-(s[0] - cg[0]) * IN_M / FT_M, (s[1] - cg[1]) * IN_M / FT_M, -(s[2] - cg[2]) * IN_M / FT_M))
        i += 1
    if not points:
        raise BridgeError("the aircraft has no landing gear (no gear/unit[0]/x-position): no wheel height")
    return points


def cg_altitude_for_wheel_height(fdm, wheel_height_ft: float, theta_rad: float, phi_rad: float) -> float:
    """The CG's altitude above sea level [ft] that puts the lowest gear contact ``wheel_height_ft`` above the
    terrain at this attitude."""
    pm = fdm.get_property_manager()
    terrain = _node(pm, TERRAIN).get_double_value()
    lowest = max(depth_below_cg(p, theta_rad, phi_rad) for p in gear_points_body_ft(fdm))
    return terrain + wheel_height_ft + lowest


def wheel_height_ft(fdm) -> float:
    """The lowest gear contact's height above the terrain now (JSBSim's ``gear/unit[i]/AGL-ft``) [ft]."""
    pm = fdm.get_property_manager()
    heights = []
    i = 0
    while (n := pm.get_node(GEAR_UNIT.format(i) + "/AGL-ft", False)) is not None:
        heights.append(n.get_double_value())
        i += 1
    if not heights:
        raise BridgeError("the aircraft has no landing gear (no gear/unit[0]/AGL-ft): no wheel height")
    return min(heights)
