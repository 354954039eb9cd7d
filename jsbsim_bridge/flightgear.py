"""FlightGear link: the native FDM packet out (visuals) and a generic-protocol pilot-input stream in.

FlightGear as an image generator: with ``fgfs --fdm=null --native-fdm=socket,in,60,,5550,udp`` FlightGear runs no
flight model of its own and draws the aircraft wherever the UDP packets of :class:`FlightGearSender` put it.

**The packet** is ``class FGNetFDM`` of FlightGear's ``src/Network/net_fdm.hxx`` with ``FG_NET_FDM_VERSION = 24``,
the layout of FlightGear 2013-10-22 (commit ecfdf354f, which named ``v_body_u/v/w``) to the 2020.3 LTS series
(checked against tag ``version/2020.3.11``), and of JSBSim's own copy, ``src/FDM/JSBSim/input_output/net_fdm.hxx``,
which JSBSim's ``<output type="FLIGHTGEAR">`` sends.  Every field is in network byte order (big-endian: FlightGear's
``htonl``/``htond``/``htonf``), laid out with no padding but the explicit ``padding`` word: 408 bytes.  FlightGear's
development branch ``next`` (after 2020.3) bumped the version to 25 (commit 4049acd84, 2020-10-02) after adding
per-tank ``tank_selected``/``capacity_m3``/``unusable_m3``/``density_kgpm3``/``level_m3``: a version-25 FlightGear
logs "version mismatch" and ignores these packets.  (From 2020-07-17 to that bump ``next`` carried the tank fields
under version 24; the 2020.3 tags do not.)

FlightGear reads the packet (``FGNetFDM2Props`` in ``src/Network/native_fdm.cxx``) in mixed units: lengths in
metres for the position, speeds in ft/s, calibrated airspeed in knots, accelerations in ft/s².
:func:`pack_net_fdm` takes SI and radians for the kinematics (the key names carry the unit: ``v_north_mps``,
``vcas_mps``, ``a_x_pilot_mps2``) and converts; the engine, fuel and gear fields are FlightGear gauge values and keep
FlightGear's units, again named in the keys (``egt_degf``, ``fuel_flow_gph``).  The rates ``phidot/thetadot/psidot``
are Euler-angle rates (``set_Euler_Rates``), not body rates.  An ``agl_m`` at or below :data:`AGL_UNKNOWN_M` makes
FlightGear compute the height above ground from its own terrain.  FlightGear loops over ``num_engines``,
``num_tanks`` and ``num_wheels`` without bounds checks, so larger counts than the arrays hold are refused here.

**Pilot input** comes back as FlightGear's "generic protocol", ASCII lines ``collective,lateral,longitudinal,pedal``
ended by ``\\n``, one line per UDP datagram (:data:`GENERIC_PROTOCOL_XML`: save it as
``$FG_ROOT/Protocol/rotor-inflow-pilot.xml`` and run
``fgfs --generic=socket,out,60,127.0.0.1,5501,udp,rotor-inflow-pilot``).  The values are FlightGear's control
properties as they are (``/controls/engines/engine[0]/throttle``, the collective of FlightGear's helicopters, in
[0, 1]; ``/controls/flight/aileron``, ``elevator`` and ``rudder`` in [-1, 1]), with FlightGear's sign conventions.
:class:`PilotInputReceiver` counts malformed lines and out-of-range values and drops them: it never clamps.

Pure standard library (``socket``, ``struct``); nothing here imports JSBSim.
"""

from __future__ import annotations

import difflib
import math
import operator
import re
import socket
import struct
import time
from collections.abc import Mapping, Sequence
from types import TracebackType
from typing import Any, NamedTuple, Self

__all__ = [
    "AGL_UNKNOWN_M",
    "FG_MAX_ENGINES",
    "FG_MAX_TANKS",
    "FG_MAX_WHEELS",
    "GENERIC_PROTOCOL_NAME",
    "GENERIC_PROTOCOL_XML",
    "NET_FDM_FIELDS",
    "NET_FDM_SIZE",
    "NET_FDM_STRUCT",
    "NET_FDM_VERSION",
    "PILOT_INPUT_FIELDS",
    "PILOT_INPUT_RANGES",
    "FlightGearSender",
    "NetFdmField",
    "PilotInputRangeError",
    "PilotInputReceiver",
    "pack_net_fdm",
    "parse_host_port",
    "parse_pilot_input_line",
    "unpack_net_fdm",
]

# ----------------------------------------------------------------------------------------------------------------
# The native FDM packet (net_fdm.hxx, FG_NET_FDM_VERSION 24)
# ----------------------------------------------------------------------------------------------------------------

NET_FDM_VERSION = 24
FG_MAX_ENGINES = 4
FG_MAX_WHEELS = 3
FG_MAX_TANKS = 4
NET_FDM_SIZE = 408

# net_fdm.hxx's only sentinel: FGNetFDM2Props uses agl only when agl > -9000, else terrain elevation from FlightGear.
AGL_UNKNOWN_M = -9999.0

_FT_PER_M = 1.0 / 0.3048  # international foot, exact
_KT_PER_MPS = 3600.0 / 1852.0  # international knot, exact
_FLT_MAX = struct.unpack(">f", b"\x7f\x7f\xff\xff")[0]


class NetFdmField(NamedTuple):
    """One member of ``FGNetFDM``, in declaration order.

    ``wire`` is the C member name, ``code`` its ``struct`` code (``d`` double, ``f`` float, ``I`` uint32, ``i``
    int32), ``count`` its array length (1 for a scalar), ``key`` the name in the dicts of :func:`pack_net_fdm` and
    :func:`unpack_net_fdm` (None for the members the functions fill themselves), and ``wire_per_key`` the factor
    from the key's unit to the packet's (wire = key value * factor).
    """

    wire: str
    code: str
    count: int
    key: str | None
    wire_per_key: float = 1.0


NET_FDM_FIELDS: tuple[NetFdmField, ...] = (
    NetFdmField("version", "I", 1, None),
    NetFdmField("padding", "I", 1, None),
    # positions: geodetic radians, metres above sea level / ground
    NetFdmField("longitude", "d", 1, "lon_rad"),
    NetFdmField("latitude", "d", 1, "lat_rad"),
    NetFdmField("altitude", "d", 1, "alt_m"),
    NetFdmField("agl", "f", 1, "agl_m"),
    NetFdmField("phi", "f", 1, "phi_rad"),
    NetFdmField("theta", "f", 1, "theta_rad"),
    NetFdmField("psi", "f", 1, "psi_rad"),
    NetFdmField("alpha", "f", 1, "alpha_rad"),
    NetFdmField("beta", "f", 1, "beta_rad"),
    # velocities: Euler rates in rad/s; vcas in knots, the rest in ft/s on the wire
    NetFdmField("phidot", "f", 1, "phidot_rad_s"),
    NetFdmField("thetadot", "f", 1, "thetadot_rad_s"),
    NetFdmField("psidot", "f", 1, "psidot_rad_s"),
    NetFdmField("vcas", "f", 1, "vcas_mps", _KT_PER_MPS),
    NetFdmField("climb_rate", "f", 1, "climb_rate_mps", _FT_PER_M),
    NetFdmField("v_north", "f", 1, "v_north_mps", _FT_PER_M),
    NetFdmField("v_east", "f", 1, "v_east_mps", _FT_PER_M),
    NetFdmField("v_down", "f", 1, "v_down_mps", _FT_PER_M),
    NetFdmField("v_body_u", "f", 1, "v_body_u_mps", _FT_PER_M),
    NetFdmField("v_body_v", "f", 1, "v_body_v_mps", _FT_PER_M),
    NetFdmField("v_body_w", "f", 1, "v_body_w_mps", _FT_PER_M),
    # pilot-station accelerations, body axes, ft/s^2 on the wire
    NetFdmField("A_X_pilot", "f", 1, "a_x_pilot_mps2", _FT_PER_M),
    NetFdmField("A_Y_pilot", "f", 1, "a_y_pilot_mps2", _FT_PER_M),
    NetFdmField("A_Z_pilot", "f", 1, "a_z_pilot_mps2", _FT_PER_M),
    NetFdmField("stall_warning", "f", 1, "stall_warning_norm"),
    NetFdmField("slip_deg", "f", 1, "slip_deg"),  # slip-skid ball deflection (JSBSim sends beta in degrees)
    # engines (FlightGear gauge units)
    NetFdmField("num_engines", "I", 1, "num_engines"),
    NetFdmField("eng_state", "I", FG_MAX_ENGINES, "eng_state"),  # 0 off, 1 cranking, 2 running
    NetFdmField("rpm", "f", FG_MAX_ENGINES, "rpm"),
    NetFdmField("fuel_flow", "f", FG_MAX_ENGINES, "fuel_flow_gph"),
    NetFdmField("fuel_px", "f", FG_MAX_ENGINES, "fuel_px_psi"),
    NetFdmField("egt", "f", FG_MAX_ENGINES, "egt_degf"),
    NetFdmField("cht", "f", FG_MAX_ENGINES, "cht_degf"),
    NetFdmField("mp_osi", "f", FG_MAX_ENGINES, "mp_osi_inhg"),
    NetFdmField("tit", "f", FG_MAX_ENGINES, "tit_degf"),
    NetFdmField("oil_temp", "f", FG_MAX_ENGINES, "oil_temp_degf"),
    NetFdmField("oil_px", "f", FG_MAX_ENGINES, "oil_px_psi"),
    # consumables
    NetFdmField("num_tanks", "I", 1, "num_tanks"),
    NetFdmField("fuel_quantity", "f", FG_MAX_TANKS, "fuel_quantity_gal_us"),
    # gear
    NetFdmField("num_wheels", "I", 1, "num_wheels"),
    NetFdmField("wow", "I", FG_MAX_WHEELS, "wow"),  # weight on wheels, 0 or 1
    NetFdmField("gear_pos", "f", FG_MAX_WHEELS, "gear_pos_norm"),
    NetFdmField("gear_steer", "f", FG_MAX_WHEELS, "gear_steer_norm"),
    NetFdmField("gear_compression", "f", FG_MAX_WHEELS, "gear_compression_norm"),
    # environment (FlightGear ignores cur_time and warp on input)
    NetFdmField("cur_time", "I", 1, "cur_time_unix_s"),
    NetFdmField("warp", "i", 1, "warp_s"),
    NetFdmField("visibility", "f", 1, "visibility_m"),
    # control surface positions, normalised
    NetFdmField("elevator", "f", 1, "elevator_norm"),
    NetFdmField("elevator_trim_tab", "f", 1, "elevator_trim_tab_norm"),
    NetFdmField("left_flap", "f", 1, "left_flap_norm"),
    NetFdmField("right_flap", "f", 1, "right_flap_norm"),
    NetFdmField("left_aileron", "f", 1, "left_aileron_norm"),
    NetFdmField("right_aileron", "f", 1, "right_aileron_norm"),
    NetFdmField("rudder", "f", 1, "rudder_norm"),
    NetFdmField("nose_wheel", "f", 1, "nose_wheel_norm"),
    NetFdmField("speedbrake", "f", 1, "speedbrake_norm"),
    NetFdmField("spoilers", "f", 1, "spoilers_norm"),
)

NET_FDM_STRUCT = struct.Struct(">" + "".join(f"{f.count}{f.code}" if f.count > 1 else f.code for f in NET_FDM_FIELDS))
if NET_FDM_STRUCT.size != NET_FDM_SIZE:  # pragma: no cover - a layout edit that breaks the header's size
    raise ImportError(f"FGNetFDM layout is {NET_FDM_STRUCT.size} bytes, net_fdm.hxx v24 is {NET_FDM_SIZE}")

_KEYS = tuple(f.key for f in NET_FDM_FIELDS if f.key is not None)
_FIELD_BY_KEY = {f.key: f for f in NET_FDM_FIELDS if f.key is not None}
# Counts and the arrays they govern: FlightGear reads `count` entries of each array.
_COUNT_LIMITS = {"num_engines": FG_MAX_ENGINES, "num_tanks": FG_MAX_TANKS, "num_wheels": FG_MAX_WHEELS}
# Enumerated integer members: allowed values.
_INT_CHOICES = {"eng_state": (0, 1, 2), "wow": (0, 1)}
_INT_RANGES = {"I": (0, 2**32 - 1), "i": (-(2**31), 2**31 - 1)}


def _unknown_key_error(key: object) -> ValueError:
    close = difflib.get_close_matches(str(key), _KEYS, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else f"; known keys: {', '.join(_KEYS)}"
    return ValueError(f"unknown FGNetFDM key {key!r}{hint}")


def _wire_float(name: str, value: Any, factor: float) -> float:
    if isinstance(value, str | bytes) or not isinstance(value, int | float) and not hasattr(value, "__float__"):
        raise TypeError(f"FGNetFDM field {name!r} must be a real number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"FGNetFDM field {name!r} is not finite: {x!r}")
    return x * factor


def _wire_int(name: str, value: Any, code: str, choices: tuple[int, ...] | None) -> int:
    try:
        n = operator.index(value)
    except TypeError:
        raise TypeError(f"FGNetFDM field {name!r} must be an integer, got {type(value).__name__}") from None
    lo, hi = _INT_RANGES[code]
    if not lo <= n <= hi:
        raise ValueError(f"FGNetFDM field {name!r} = {n} is outside the {'u' if code == 'I' else ''}int32 range")
    if choices is not None and n not in choices:
        raise ValueError(f"FGNetFDM field {name!r} = {n} is not one of {choices}")
    return n


def pack_net_fdm(state: Mapping[str, Any]) -> bytes:
    """The 408-byte ``FGNetFDM`` (version 24, big-endian) for a state given in the units its keys name.

    Keys are those of :data:`NET_FDM_FIELDS` (``lon_rad``, ``lat_rad``, ``alt_m``, ``agl_m``, ``phi_rad`` ...
    ``v_north_mps`` ... ``spoilers_norm``); missing keys are 0, unknown keys are refused (a misspelt key would
    otherwise send a silent 0).  Array members (``eng_state``, ``rpm``, ..., ``wow``, ``gear_pos_norm`` ...) take a
    sequence of at most the array's length, zero-padded.  A ``"version"`` key, as :func:`unpack_net_fdm` returns,
    must be 24.  Non-finite numbers, and finite ones that overflow the packet's float32, raise ValueError naming the
    field; counts above FlightGear's arrays (4 engines, 4 tanks, 3 wheels) raise ValueError.
    """
    for key in state:
        if key not in _FIELD_BY_KEY and key != "version":
            raise _unknown_key_error(key)
    if "version" in state and state["version"] != NET_FDM_VERSION:
        raise ValueError(f"FGNetFDM 'version' is {state['version']!r}; this packer writes {NET_FDM_VERSION} only")

    values: list[float | int] = []
    for field in NET_FDM_FIELDS:
        if field.key is None:
            values.append(NET_FDM_VERSION if field.wire == "version" else 0)
            continue
        if field.count == 1:
            items: Sequence[Any] = (state.get(field.key, 0),)
            names = (field.key,)
        else:
            raw = state.get(field.key, ())
            if isinstance(raw, str | bytes) or not hasattr(raw, "__len__") or not hasattr(raw, "__iter__"):
                raise TypeError(f"FGNetFDM field {field.key!r} must be a sequence of up to {field.count} values")
            items = list(raw)
            if len(items) > field.count:
                raise ValueError(f"FGNetFDM field {field.key!r} has {len(items)} values; FGNetFDM holds {field.count}")
            items += [0] * (field.count - len(items))
            names = tuple(f"{field.key}[{i}]" for i in range(field.count))
        for name, item in zip(names, items, strict=True):
            if field.code in "Ii":
                n = _wire_int(name, item, field.code, _INT_CHOICES.get(field.key))
                limit = _COUNT_LIMITS.get(field.key)
                if limit is not None and n > limit:
                    raise ValueError(f"FGNetFDM field {name!r} = {n} exceeds FlightGear's array size {limit}")
                values.append(n)
            else:
                x = _wire_float(name, item, field.wire_per_key)
                if field.code == "f" and abs(x) > _FLT_MAX:
                    raise ValueError(f"FGNetFDM field {name!r} = {float(item)!r} overflows the packet's float32")
                values.append(x)
    return NET_FDM_STRUCT.pack(*values)


def unpack_net_fdm(data: bytes) -> dict[str, Any]:
    """The inverse of :func:`pack_net_fdm`: a dict with ``"version"`` and every key, in the keys' units.

    Array members come back as tuples of their full length.  Float members are the packet's float32 values
    converted back (so ``pack_net_fdm(unpack_net_fdm(b)) == b``).  Raises ValueError when ``data`` is not 408
    bytes, its version is not 24, or a count exceeds its array (FlightGear would read past the array).
    """
    if len(data) != NET_FDM_SIZE:
        raise ValueError(f"FGNetFDM v{NET_FDM_VERSION} packet is {NET_FDM_SIZE} bytes, got {len(data)}")
    flat = NET_FDM_STRUCT.unpack(data)
    out: dict[str, Any] = {}
    i = 0
    for field in NET_FDM_FIELDS:
        chunk = flat[i : i + field.count]
        i += field.count
        if field.key is None:
            if field.wire == "version":
                out["version"] = chunk[0]
            continue
        if field.code == "f" or field.code == "d":
            chunk = tuple(x / field.wire_per_key for x in chunk)
        out[field.key] = chunk[0] if field.count == 1 else tuple(chunk)
    if out["version"] != NET_FDM_VERSION:
        raise ValueError(f"FGNetFDM version is {out['version']}, expected {NET_FDM_VERSION}")
    for key, limit in _COUNT_LIMITS.items():
        if out[key] > limit:
            raise ValueError(f"FGNetFDM {key} = {out[key]} exceeds FlightGear's array size {limit}")
    return out


# ----------------------------------------------------------------------------------------------------------------
# UDP sender
# ----------------------------------------------------------------------------------------------------------------

_HOST_PORT_FORM = "HOST:PORT or [ipv6-address]:PORT, PORT an integer in 1..65535 (e.g. 127.0.0.1:5550)"


def parse_host_port(value: str) -> tuple[str, int]:
    """``"HOST:PORT"`` (or ``"[ipv6-address]:PORT"``) as ``(host, port)``; ValueError naming the value and the form."""

    def bad(why: str) -> ValueError:
        return ValueError(f"invalid address {value!r}: {why}; expected {_HOST_PORT_FORM}")

    if not isinstance(value, str):
        raise bad("not a string")
    if value.startswith("["):
        host, sep, port_text = value[1:].partition("]:")
        if not sep or ":" not in host:
            raise bad("bracketed host must be an IPv6 address followed by ]:PORT")
    else:
        host, sep, port_text = value.rpartition(":")
        if not sep:
            raise bad("no ':' before the port")
        if ":" in host:
            raise bad("more than one ':' (write IPv6 addresses in brackets)")
    if not host or host != host.strip():
        raise bad("empty or space-padded host")
    if not re.fullmatch(r"[0-9]{1,5}", port_text):
        raise bad(f"port {port_text!r} is not a decimal integer")
    port = int(port_text)
    if not 1 <= port <= 65535:
        raise bad(f"port {port} is out of range")
    return host, port


def _udp_address(host: str, port: int) -> tuple[int, int, tuple[Any, ...]]:
    """``(family, proto, sockaddr)`` of ``host``, IPv4 first: SimGear's sockets, and so FlightGear's, are IPv4, and
    ``localhost`` often resolves to ``::1`` first."""
    infos = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
    family, _, proto, _, sockaddr = next((i for i in infos if i[0] == socket.AF_INET), infos[0])
    return family, proto, sockaddr


class FlightGearSender:
    """Sends ``FGNetFDM`` packets over UDP to FlightGear's ``--native-fdm=socket,in,...,PORT,udp``.

    The socket is unconnected (``sendto``), so packets sent before FlightGear listens are simply lost rather than
    raising ICMP "connection refused" on a later send.  ``host`` is resolved once, here, IPv4 first.
    """

    def __init__(self, host: str, port: int) -> None:
        port = operator.index(port)
        if not 1 <= port <= 65535:
            raise ValueError(f"FlightGear port {port} is outside 1..65535")
        family, proto, sockaddr = _udp_address(host, port)
        self.host = host
        self.port = port
        self.address: tuple[Any, ...] = sockaddr
        self._sock: socket.socket | None = socket.socket(family, socket.SOCK_DGRAM, proto)
        self.packets_sent = 0

    def send(self, state: Mapping[str, Any]) -> bytes:
        """Pack ``state`` (see :func:`pack_net_fdm`), send it, and return the packet."""
        if self._sock is None:
            raise ValueError("FlightGearSender is closed")
        packet = pack_net_fdm(state)
        self._sock.sendto(packet, self.address)
        self.packets_sent += 1
        return packet

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    @property
    def closed(self) -> bool:
        return self._sock is None

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


# ----------------------------------------------------------------------------------------------------------------
# Pilot input: FlightGear generic protocol, ASCII over UDP
# ----------------------------------------------------------------------------------------------------------------

PILOT_INPUT_FIELDS = ("collective_norm", "lateral_norm", "longitudinal_norm", "pedal_norm")
PILOT_INPUT_RANGES: dict[str, tuple[float, float]] = {
    "collective_norm": (0.0, 1.0),
    "lateral_norm": (-1.0, 1.0),
    "longitudinal_norm": (-1.0, 1.0),
    "pedal_norm": (-1.0, 1.0),
}
GENERIC_PROTOCOL_NAME = "rotor-inflow-pilot"

GENERIC_PROTOCOL_XML = """\
<?xml version="1.0"?>
<!--
  rotor-inflow pilot input: FlightGear generic protocol (docs-mini/README.protocol).
  Save as $FG_ROOT/Protocol/rotor-inflow-pilot.xml and start fgfs with its "generic" option set to
    socket,out,60,127.0.0.1,5501,udp,rotor-inflow-pilot
  (60 lines a second to UDP port 5501 of this machine; XML comments cannot hold the option's two dashes).
  Each datagram is one line "collective,lateral,longitudinal,pedal\\n"; collective in [0, 1], the others in [-1, 1].
  jsbsim_bridge.flightgear.PilotInputReceiver reads it.  Change a <node> to take a control from another property.
-->
<PropertyList>
  <generic>
    <output>
      <binary_mode>false</binary_mode>
      <var_separator>,</var_separator>
      <line_separator>newline</line_separator>
      <chunk>
        <name>collective</name>
        <type>float</type>
        <format>%.5f</format>
        <node>/controls/engines/engine[0]/throttle</node>
      </chunk>
      <chunk>
        <name>lateral</name>
        <type>float</type>
        <format>%.5f</format>
        <node>/controls/flight/aileron</node>
      </chunk>
      <chunk>
        <name>longitudinal</name>
        <type>float</type>
        <format>%.5f</format>
        <node>/controls/flight/elevator</node>
      </chunk>
      <chunk>
        <name>pedal</name>
        <type>float</type>
        <format>%.5f</format>
        <node>/controls/flight/rudder</node>
      </chunk>
    </output>
  </generic>
</PropertyList>
"""

# A plain decimal number, as printf's %f / %e write it: no nan/inf, no underscores, no hex.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


class PilotInputRangeError(ValueError):
    """A well-formed pilot-input line with a value outside its range."""


def parse_pilot_input_line(line: str) -> dict[str, float]:
    """One line (without its ``\\n``) ``collective,lateral,longitudinal,pedal`` as a dict keyed by
    :data:`PILOT_INPUT_FIELDS`.

    Raises PilotInputRangeError (a ValueError) for a value outside :data:`PILOT_INPUT_RANGES`, ValueError for any
    other malformation (wrong field count, a field that is not a plain decimal number).
    """
    fields = line.split(",")
    if len(fields) != len(PILOT_INPUT_FIELDS):
        raise ValueError(f"pilot input {line!r}: {len(fields)} fields, expected {len(PILOT_INPUT_FIELDS)}")
    sample: dict[str, float] = {}
    for name, text in zip(PILOT_INPUT_FIELDS, fields, strict=True):
        text = text.strip()
        if not _NUMBER.fullmatch(text):
            raise ValueError(f"pilot input {line!r}: {name} = {text!r} is not a decimal number")
        sample[name] = float(text)
    for name, x in sample.items():
        lo, hi = PILOT_INPUT_RANGES[name]
        if not lo <= x <= hi:
            raise PilotInputRangeError(f"pilot input {line!r}: {name} = {x} is outside [{lo:g}, {hi:g}]")
    return sample


class PilotInputReceiver:
    """Non-blocking UDP receiver of the :data:`GENERIC_PROTOCOL_XML` stream.

    Binds ``(host, port)`` (port 0: an ephemeral port, see :attr:`port`).  :meth:`poll` drains what has arrived and
    never blocks.  Counters, per line (FlightGear sends one line per datagram): :attr:`accepted_packets`,
    :attr:`bad_packets` (malformed: not ASCII, not ``\\n``-terminated, wrong field count, not a decimal number) and
    :attr:`out_of_range_packets` (well-formed, a value outside its range; rejected, never clamped).
    """

    MAX_DATAGRAMS_PER_POLL = 1024  # a flooding sender cannot keep poll() from returning
    _RECV_BYTES = 65536

    def __init__(self, port: int, host: str = "127.0.0.1") -> None:
        port = operator.index(port)
        if not 0 <= port <= 65535:
            raise ValueError(f"pilot input port {port} is outside 0..65535")
        family, proto, sockaddr = _udp_address(host, port)
        sock = socket.socket(family, socket.SOCK_DGRAM, proto)
        try:
            sock.bind(sockaddr)
            sock.setblocking(False)
        except BaseException:
            sock.close()
            raise
        self._sock: socket.socket | None = sock
        self.address: tuple[Any, ...] = sock.getsockname()
        self.accepted_packets = 0
        self.bad_packets = 0
        self.out_of_range_packets = 0
        self.latest: dict[str, float] | None = None  # the last accepted sample, held across polls
        self.latest_time_s: float | None = None  # time.monotonic() of the poll that received `latest`

    @property
    def port(self) -> int:
        return int(self.address[1])

    def poll(self) -> dict[str, float] | None:
        """The newest valid sample that arrived since the previous poll, or None if none did (hold :attr:`latest`
        for a sample of any age).  Never blocks."""
        if self._sock is None:
            raise ValueError("PilotInputReceiver is closed")
        newest: dict[str, float] | None = None
        for _ in range(self.MAX_DATAGRAMS_PER_POLL):
            try:
                data = self._sock.recv(self._RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionResetError:  # Windows reports an earlier ICMP port-unreachable here
                continue
            sample = self._parse_datagram(data)
            if sample is not None:
                newest = sample
        if newest is not None:
            self.latest = newest
            self.latest_time_s = time.monotonic()
        return newest

    def _parse_datagram(self, data: bytes) -> dict[str, float] | None:
        """The last valid line of one datagram, or None; counts every line."""
        try:
            text = data.decode("ascii")
        except UnicodeDecodeError:
            self.bad_packets += max(1, data.count(b"\n"))
            return None
        lines = text.split("\n")
        tail = lines.pop()  # text after the last "\n": empty for a terminated datagram
        if tail:
            self.bad_packets += 1
        newest = None
        for line in lines:
            try:
                sample = parse_pilot_input_line(line)
            except PilotInputRangeError:
                self.out_of_range_packets += 1
            except ValueError:
                self.bad_packets += 1
            else:
                self.accepted_packets += 1
                newest = sample
        return newest

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    @property
    def closed(self) -> bool:
        return self._sock is None

    def fileno(self) -> int:
        """The socket's descriptor, for ``select`` by callers that want to wait."""
        if self._sock is None:
            raise ValueError("PilotInputReceiver is closed")
        return self._sock.fileno()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
