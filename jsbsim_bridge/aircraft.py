"""The coupled AH-1S, derived at run time from the installed jsbsim package (JSBSim's files are never committed).

The derived aircraft ``ah1s_inflow`` is a copy of the package's ``ah1s`` with three changes, each checked after the
edit so that a change in a future jsbsim release fails loudly instead of silently leaving the stock model in place:

* the ``downwash-delay`` lag filters read ``bridge/theta-downwash-rad`` and ``bridge/phi-downwash-rad`` instead of
  FGRotor's ``propulsion/engine/theta-downwash-rad`` / ``phi-downwash-rad``;
* ``aero/downwash-qbar-psf`` reads ``bridge/vi-fps`` instead of FGRotor's uniform ``propulsion/engine/vi-fps``;
* ``<external_reactions>`` apply ``bridge/force-{x,y,z}-lbs`` at the horizontal tail (body axes) and the moments
  ``bridge/moment-{l,m,n}-lbsft``: the increments the bridge computes from the inflow field.

With ``fixed_rpm`` the main rotor gets ``<ExternalRPM> -1 </ExternalRPM>``: its speed is then dictated by
``propulsion/engine/x-rpm-dict`` (the stock governor loses about 5 rpm after a trim).  Identity coupling (the
bridge writing FGRotor's own values into the bridge properties) reproduces the stock model: tests/test_aircraft.py.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from inflow_core.errors import InflowRuntimeError

#: the stock aircraft this module derives from
STOCK = "ah1s"
DERIVED = "ah1s_inflow"

#: the stock properties replaced, and the bridge properties that replace them
DOWNWASH_INPUTS = {
    "propulsion/engine/theta-downwash-rad": "bridge/theta-downwash-rad",
    "propulsion/engine/phi-downwash-rad": "bridge/phi-downwash-rad",
}
QBAR_INPUT = ("propulsion/engine/vi-fps", "bridge/vi-fps")
#: the wing's own downwash channel (the stock ah1s has one, shared with the horizontal tail)
WING_INPUTS = ("bridge/theta-downwash-wing-rad", "bridge/phi-downwash-wing-rad", "bridge/vi-wing-fps")
#: the fin's local flow (the stock ah1s's fin sees the free stream only): sideslip angle and dynamic pressure
FIN_INPUTS = ("bridge/beta-fin-rad", "bridge/qbar-fin-psf")
FORCE_PROPERTIES = ("bridge/force-x-lbs", "bridge/force-y-lbs", "bridge/force-z-lbs")
MOMENT_PROPERTIES = ("bridge/moment-l-lbsft", "bridge/moment-m-lbsft", "bridge/moment-n-lbsft")
#: a bridge main rotor's hub loads (blade elements, rotor FMU; body axes): the force at the hub, the moment about it
ROTOR_FORCE_PROPERTIES = ("bridge/rotor-force-x-lbs", "bridge/rotor-force-y-lbs", "bridge/rotor-force-z-lbs")
ROTOR_MOMENT_PROPERTIES = ("bridge/rotor-moment-l-lbsft", "bridge/rotor-moment-m-lbsft", "bridge/rotor-moment-n-lbsft")
BRIDGE_PROPERTIES = (*DOWNWASH_INPUTS.values(), QBAR_INPUT[1], *WING_INPUTS, *FIN_INPUTS, *FORCE_PROPERTIES,
                     *MOMENT_PROPERTIES, *ROTOR_FORCE_PROPERTIES, *ROTOR_MOMENT_PROPERTIES)  # fmt: skip
ROTORS = ("fgrotor", "blade-element", "fmu")
#: the main rotors whose loads the bridge applies at the hub (``bridge/rotor-*``), FGRotor's main rotor shrunk
BRIDGE_ROTORS = ("blade-element", "fmu")
#: with a bridge rotor, FGRotor's main rotor is shrunk by this factor in every length, with its Lock number
#: kept (I_β ∝ c R⁴): its loads fall by 1e-8 or more (0.0007 lbf of thrust measured) while its equations stay
#: regular (a zero lift slope or chord makes them NaN), and it still turns the tail rotor (ExternalRPM 0)
FGROTOR_SHRINK = 0.01


class AircraftError(InflowRuntimeError):
    """The installed jsbsim's ah1s does not have what the bridge edits, or its files cannot be read or copied."""


@dataclass(frozen=True)
class RotorGeometry:
    """From the installed ah1s (structural frame: x aft, y right, z up [in])."""

    hub_in: tuple[float, float, float]
    shaft_pitch_deg: float  # the thruster's <orient> pitch: 90° = the shaft along −z_body (up)
    radius_ft: float
    nominal_rpm: float
    gear_ratio: float
    cg_in: tuple[float, float, float]
    htail_in: tuple[float, float, float]
    wing_in: tuple[float, float, float]  # mid semi-span of the starboard stub wing, at the aero reference height
    fin_in: tuple[float, float, float]  # the vertical tail: its arm aft of the CG, at the tail rotor's height
    blades: int
    hinge_offset_ft: float
    blade_mass_moment_slugft: float
    polar_moment_slugft2: float
    engine_power_hp: float
    chord_ft: float
    twist_rad: float  # root to tip, linear (FGRotor's <twist>)
    flap_inertia_slugft2: float  # about the flap hinge (FGRotor's <flappingmoment>)


def stock_dir() -> Path:
    return Path(jsbsim.get_default_root_dir()) / "aircraft" / STOCK


def _replace_once(text: str, pattern: str, repl: str, what: str) -> str:
    new, n = re.subn(pattern, repl, text)
    if n < 1:
        raise AircraftError(f"the installed {STOCK} has no {what} (pattern {pattern!r}); jsbsim changed its model")
    return new


def _external_reactions(location_in: tuple[float, float, float], force_props=FORCE_PROPERTIES,
                        moment_props=MOMENT_PROPERTIES) -> str:  # fmt: skip
    x, y, z = location_in
    forces = []
    for prop, direction in zip(force_props, ("1 0 0", "0 1 0", "0 0 1"), strict=True):
        dx, dy, dz = direction.split()
        forces.append(f"""    <force name="{prop.split('/')[-1]}" frame="BODY" unit="LBS">
      <function><property>{prop}</property></function>
      <location unit="IN"><x>{x}</x><y>{y}</y><z>{z}</z></location>
      <direction><x>{dx}</x><y>{dy}</y><z>{dz}</z></direction>
    </force>""")
    moments = []
    for prop, direction in zip(moment_props, ("1 0 0", "0 1 0", "0 0 1"), strict=True):
        dx, dy, dz = direction.split()
        moments.append(f"""    <moment name="{prop.split('/')[-1]}" frame="BODY" unit="LBSFT">
      <function><property>{prop}</property></function>
      <direction><x>{dx}</x><y>{dy}</y><z>{dz}</z></direction>
    </moment>""")
    return "\n".join(forces + moments)


def _number(text: str, tag: str, what: str) -> float:
    m = re.search(rf"<{tag}[^>]*>\s*([-+0-9.eE]+)\s*</{tag}>", text)
    if not m:
        raise AircraftError(f"the installed {STOCK} has no <{tag}> for {what}")
    return float(m.group(1))


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except OSError as exc:
        raise AircraftError(f"cannot read {path} of the installed jsbsim's {STOCK}: {exc.strerror or exc}") from None


def rotor_geometry(src: Path | None = None) -> RotorGeometry:
    """Hub position, shaft orientation, radius and rpm of the main rotor, read from the installed files."""
    src = stock_dir() if src is None else src
    xml = _read(src / f"{STOCK}.xml")
    m = re.search(r'<thruster file="ah1s_rotor">(.*?)</thruster>', xml, re.S)
    if not m:
        raise AircraftError(f"the installed {STOCK} has no main-rotor thruster ah1s_rotor")
    block = m.group(1)
    hub = tuple(_number(block, t, "the hub") for t in ("x", "y", "z"))
    pitch = _number(block, "pitch", "the shaft")
    rotor = _read(src / "Engines" / "ah1s_rotor.xml")
    cg = _location(xml, "CG")
    aero = _location(xml, "AERORP")
    tr = re.search(r'<thruster file="ah1s_tail_rotor">(.*?)</thruster>', xml, re.S)
    if not tr:
        raise AircraftError(f"the installed {STOCK} has no tail-rotor thruster")
    tr_z = _number(tr.group(1), "z", "the tail rotor")
    semi_span_in = 0.5 * 12.0 * _number(xml, "wingspan", "the wing span")
    return RotorGeometry(
        hub_in=hub, shaft_pitch_deg=pitch, radius_ft=0.5 * _number(rotor, "diameter", "the rotor"),
        nominal_rpm=_number(rotor, "nominalrpm", "rpm"), gear_ratio=_number(rotor, "gearratio", "the gear ratio"),
        cg_in=cg, htail_in=(cg[0] + 12.0 * _number(xml, "htailarm", "the horizontal-tail arm"), cg[1], cg[2]),
        wing_in=(aero[0], 0.5 * semi_span_in, aero[2]),
        fin_in=(cg[0] + 12.0 * _number(xml, "vtailarm", "the vertical-tail arm"), 0.0, tr_z),
        blades=int(_number(rotor, "numblades", "the blade count")),
        hinge_offset_ft=_number(rotor, "hingeoffset", "the hinge offset"),
        blade_mass_moment_slugft=_number(rotor, "massmoment", "the blade mass moment"),
        polar_moment_slugft2=_number(rotor, "polarmoment", "the rotor's polar moment"),
        engine_power_hp=_number(_engine_file(src, xml), "power", "the engine power"),
        chord_ft=_number(rotor, "chord", "the blade chord"), twist_rad=_number(rotor, "twist", "the blade twist"),
        flap_inertia_slugft2=_number(rotor, "flappingmoment", "the blade flapping moment"),
    )  # fmt: skip


def _engine_file(src: Path, xml: str) -> str:
    m = re.search(r'<engine file="([^"]+)">\s*(?:<feed>.*?</feed>\s*)*<thruster file="ah1s_rotor">', xml, re.S)
    if not m:
        raise AircraftError(f"the installed {STOCK} has no engine driving ah1s_rotor")
    return _read(src / "Engines" / f"{m.group(1)}.xml")


def _location(xml: str, name: str) -> tuple[float, float, float]:
    m = re.search(rf'<location name="{name}" unit="IN">(.*?)</location>', xml, re.S)
    if not m:
        raise AircraftError(f"the installed {STOCK} has no {name} location")
    return tuple(_number(m.group(1), t, name) for t in ("x", "y", "z"))


_WING_FUNCTIONS = """
    <!-- rotor-inflow bridge: the wing's own downwash (the horizontal tail keeps the stock channel) -->
    <function name="aero/alpha-downwash-wing-rad">
      <difference> <v> -1.570796 </v> <p> aero/theta-downwash-wing-delayed-rad </p> </difference>
    </function>
    <function name="aero/alpha-dw-diff-wing-rad">
      <difference> <p> aero/alpha-downwash-wing-rad </p> <p> aero/alpha-rad </p> </difference>
    </function>
    <function name="aero/downwash-qbar-wing-psf">
      <product>
        <value> 0.5 </value> <property> atmosphere/rho-slugs_ft3 </property>
        <sum> <property> bridge/vi-wing-fps </property> <property> velocities/vt-fps </property> </sum>
        <sum> <property> bridge/vi-wing-fps </property> <property> velocities/vt-fps </property> </sum>
      </product>
    </function>
"""

_WING_LAGS = """
      <lag_filter name="aero/theta-downwash-wing-delayed-rad">
        <input> bridge/theta-downwash-wing-rad </input> <c1> 10.0 </c1>
      </lag_filter>
      <lag_filter name="aero/phi-downwash-wing-delayed-rad">
        <input> bridge/phi-downwash-wing-rad </input> <c1> 10.0 </c1>
      </lag_filter>
"""


def _in_function(xml: str, name: str, old: str, new: str) -> str:
    """Replace ``old`` by ``new`` inside the <function name="name"> block only; it must occur there."""
    m = re.search(rf'<function name="{re.escape(name)}">.*?</function>', xml, re.S)
    if not m or old not in m.group(0):
        raise AircraftError(f"the installed {STOCK}'s {name} does not read {old}; jsbsim changed its model")
    return xml[: m.start()] + m.group(0).replace(old, new) + xml[m.end() :]


def _wing_channel(xml: str) -> str:
    """The wing's downwash from its own bridge properties: lag filters, angle, projection and dynamic pressure."""
    xml = _replace_once(xml, r'(<channel name="downwash-delay">)', r"\1" + _WING_LAGS.replace("\\", "\\\\"),
                        "downwash-delay channel")  # fmt: skip
    xml = _replace_once(xml, r'(\s*<function name="aero/raw-alpha-dw-iw-rad">)', _WING_FUNCTIONS + r"\1",
                        "aero/raw-alpha-dw-iw-rad")  # fmt: skip
    xml = _in_function(xml, "aero/raw-alpha-dw-iw-rad", "aero/alpha-downwash-rad", "aero/alpha-downwash-wing-rad")
    for delayed in ("theta", "phi"):
        xml = _in_function(xml, "aero/downwash-window-wing", f"aero/{delayed}-downwash-delayed-rad",
                           f"aero/{delayed}-downwash-wing-delayed-rad")  # fmt: skip
    for axis in ("Lc_La_wing_dw", "Lc_D0_wing", "Lc_Di_wing", "Dc_La_wing_dw", "Dc_D0_wing", "Dc_Di_wing"):
        name = f"aero/force/{axis}"
        xml = _in_function(xml, name, "aero/downwash-qbar-psf", "aero/downwash-qbar-wing-psf")
        xml = _in_function(xml, name, "aero/alpha-dw-diff-rad", "aero/alpha-dw-diff-wing-rad")
    return xml


def _fin_channel(xml: str) -> str:
    """The fin's yawing moment from its local flow: a copy of CNb_vt looked up at bridge/beta-fin-rad, and
    aero/moment/Nb_vt with bridge/qbar-fin-psf in place of the free stream's q̄."""
    m = re.search(r'<function name="aero/coefficient/CNb_vt">.*?</function>', xml, re.S)
    if not m or "aero/beta-rad" not in m.group(0):
        raise AircraftError(f"the installed {STOCK} has no aero/coefficient/CNb_vt of aero/beta-rad")
    copy = m.group(0).replace('name="aero/coefficient/CNb_vt"', 'name="aero/coefficient/CNb_vt_fin"')
    copy = copy.replace("aero/beta-rad", "bridge/beta-fin-rad")
    xml = xml[: m.end()] + "\n    <!-- rotor-inflow bridge: the fin in its local flow -->\n    " + copy + xml[m.end() :]
    xml = _in_function(xml, "aero/moment/Nb_vt", "aero/coefficient/CNb_vt </", "aero/coefficient/CNb_vt_fin </")
    return _in_function(xml, "aero/moment/Nb_vt", "aero/qbar-psf", "bridge/qbar-fin-psf")


def derive(root: Path, fixed_rpm: bool = False, rotor: str = "fgrotor", hinge_offset_ft: float | None = None,
           ground_effect: bool = True) -> Path:  # fmt: skip
    """Write the derived aircraft under root/aircraft/ah1s_inflow; return root (for FGFDMExec(root)).

    ``rotor`` in :data:`BRIDGE_ROTORS` (``"blade-element"``, ``"fmu"``): the main rotor's loads come from the bridge
    (``bridge/rotor-*`` at the hub) and FGRotor's main rotor is shrunk out of the way (FGROTOR_SHRINK); the rotor
    speed is then always dictated.  ``hinge_offset_ft``: FGRotor's ``<hingeoffset>`` replaced (``"fgrotor"`` only;
    the trim table's FGRotor without hub moments, ``trim_table.py``).  ``ground_effect`` False: FGRotor's own
    ground effect off (``<groundeffectexp>`` 0, which FGRotor reads as none: FGRotor::CalcStatePart1), for the
    ground-effect flights' reference out of ground effect at the same height (``ground_flights.py``)."""
    if rotor not in ROTORS:
        raise AircraftError(f"rotor {rotor!r}: allowed {', '.join(ROTORS)}")
    if hinge_offset_ft is not None and (rotor != "fgrotor" or not (hinge_offset_ft >= 0.0)):
        raise AircraftError(f"hinge_offset_ft = {hinge_offset_ft!r}: allowed a length >= 0 [ft] with rotor 'fgrotor'")
    src = stock_dir()
    if not (src / f"{STOCK}.xml").is_file():
        raise AircraftError(f"the installed jsbsim has no {STOCK} at {src}")
    try:
        return _write_derived(src, root, fixed_rpm, rotor, hinge_offset_ft, ground_effect)
    except OSError as exc:  # the work folder full or gone, or the package's files unreadable
        where = f" ({exc.filename})" if exc.filename else ""
        raise AircraftError(f"cannot write the derived aircraft under {root}{where}: {exc.strerror or exc}") from None


def _write_derived(src: Path, root: Path, fixed_rpm: bool, rotor: str, hinge_offset_ft: float | None = None,
                   ground_effect: bool = True) -> Path:  # fmt: skip
    dst = root / "aircraft" / DERIVED
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    (dst / f"{STOCK}.xml").rename(dst / f"{DERIVED}.xml")
    path = dst / f"{DERIVED}.xml"
    xml = path.read_text()
    for old, new in DOWNWASH_INPUTS.items():
        xml = _replace_once(xml, rf"<input>\s*{re.escape(old)}\s*</input>", f"<input> {new} </input>",
                            f"downwash-delay input {old}")  # fmt: skip
    qbar = re.search(r'<function name="aero/downwash-qbar-psf">.*?</function>', xml, re.S)
    if not qbar:
        raise AircraftError(f"the installed {STOCK} has no aero/downwash-qbar-psf")
    block = qbar.group(0).replace(QBAR_INPUT[0], QBAR_INPUT[1])
    if QBAR_INPUT[1] not in block:
        raise AircraftError(f"aero/downwash-qbar-psf of the installed {STOCK} does not read {QBAR_INPUT[0]}")
    xml = xml[: qbar.start()] + block + xml[qbar.end() :]
    xml = _wing_channel(xml)
    xml = _fin_channel(xml)
    geom = rotor_geometry(src)
    reactions = ("  <external_reactions>\n" + _external_reactions(geom.htail_in) + "\n"
                 + _external_reactions(geom.hub_in, ROTOR_FORCE_PROPERTIES, ROTOR_MOMENT_PROPERTIES)
                 + "\n  </external_reactions>\n")  # fmt: skip
    xml = _replace_once(xml, r"(\s*)<propulsion>", "\n" + reactions.replace("\\", "\\\\") + r"\1<propulsion>",
                        "<propulsion> section")  # fmt: skip
    # the bridge properties exist from load on (a read of a missing property is an error in JSBSim)
    declared = "\n".join(f'    <property value="0.0"> {p} </property>' for p in BRIDGE_PROPERTIES)
    xml = _replace_once(xml, r"(\s*)<flight_control",
                        f'\n  <system name="rotor-inflow bridge">\n{declared}\n  </system>\n' + r"\1<flight_control",
                        "<flight_control> section")  # fmt: skip
    path.write_text(xml)
    if fixed_rpm or rotor in BRIDGE_ROTORS or hinge_offset_ft is not None or not ground_effect:
        engine = dst / "Engines" / "ah1s_rotor.xml"
        text = engine.read_text()
        if not ground_effect:
            text = _replace_once(text, r"(<groundeffectexp[^>]*>)\s*[-+0-9.eE]+\s*(</groundeffectexp>)",
                                 r"\g<1> 0.0 \g<2>", "the rotor's <groundeffectexp>")  # fmt: skip
        if fixed_rpm or rotor in BRIDGE_ROTORS:
            text = _replace_once(text, r"(</rotor>)", r"  <ExternalRPM> -1 </ExternalRPM>\n\1", "</rotor>")
        if hinge_offset_ft is not None:
            text = _replace_once(text, r"(<hingeoffset[^>]*>)\s*[-+0-9.eE]+\s*(</hingeoffset>)",
                                 rf"\g<1> {hinge_offset_ft!r} \g<2>", "the rotor's <hingeoffset>")  # fmt: skip
        if rotor in BRIDGE_ROTORS:
            k = FGROTOR_SHRINK
            for tag, power in (("diameter", 1), ("chord", 1), ("hingeoffset", 1), ("massmoment", 4),
                               ("flappingmoment", 5), ("polarmoment", 5)):  # fmt: skip
                value = _number(text, tag, f"the rotor's {tag}") * k**power
                text = _replace_once(text, rf"(<{tag}[^>]*>)\s*[-+0-9.eE]+\s*(</{tag}>)", rf"\g<1> {value!r} \g<2>",
                                     f"the rotor's <{tag}>")  # fmt: skip
        engine.write_text(text)
    # the derived model must read the bridge properties and no longer FGRotor's
    final = path.read_text()
    for _old, new in [*DOWNWASH_INPUTS.items(), QBAR_INPUT]:
        if new not in final:
            raise AircraftError(f"the derived aircraft does not read {new}")
    for old in DOWNWASH_INPUTS:
        if re.search(rf"<input>\s*{re.escape(old)}\s*</input>", final):
            raise AircraftError(f"the derived aircraft still reads {old}")
    return root
