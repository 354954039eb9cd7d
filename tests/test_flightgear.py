"""jsbsim_bridge.flightgear: the FGNetFDM v24 packet (FlightGear src/Network/net_fdm.hxx), the UDP sender and the
generic-protocol pilot-input receiver, over loopback on ephemeral ports."""

import math
import re
import select
import socket
import struct
import time
import xml.etree.ElementTree as ET

import pytest

from jsbsim_bridge import flightgear as fg

# Byte offsets of members, counted by hand from net_fdm.hxx v24 (4-byte uint32/float, 8-byte double, no padding
# but the explicit `padding` word): independent of the module's field table.
HEADER_OFFSETS = {
    "version": 0,
    "longitude": 8,
    "altitude": 24,
    "agl": 32,
    "phidot": 56,
    "vcas": 68,
    "v_north": 76,
    "A_X_pilot": 100,
    "slip_deg": 116,
    "num_engines": 120,
    "eng_state": 124,
    "rpm": 140,
    "oil_px": 268,
    "num_tanks": 284,
    "fuel_quantity": 288,
    "num_wheels": 304,
    "wow": 308,
    "gear_compression": 344,
    "cur_time": 356,
    "warp": 360,
    "visibility": 364,
    "elevator": 368,
    "spoilers": 404,
}


def full_state() -> dict:
    """Every key set, to values whose float32 images are exact after the unit conversion (or nearly so)."""
    return {
        "lon_rad": -2.1364621,
        "lat_rad": 0.6574853,
        "alt_m": 1234.5678901234,
        "agl_m": 321.5,
        "phi_rad": 0.125,
        "theta_rad": -0.0625,
        "psi_rad": 3.0,
        "alpha_rad": 0.03125,
        "beta_rad": -0.015625,
        "phidot_rad_s": 0.25,
        "thetadot_rad_s": -0.5,
        "psidot_rad_s": 0.75,
        "vcas_mps": 40.0,
        "climb_rate_mps": -2.5,
        "v_north_mps": 30.0,
        "v_east_mps": -10.0,
        "v_down_mps": 1.5,
        "v_body_u_mps": 31.0,
        "v_body_v_mps": 0.5,
        "v_body_w_mps": 2.0,
        "a_x_pilot_mps2": 0.3,
        "a_y_pilot_mps2": -0.2,
        "a_z_pilot_mps2": -9.80665,
        "stall_warning_norm": 0.0,
        "slip_deg": -1.5,
        "num_engines": 2,
        "eng_state": [2, 1],
        "rpm": [6600.0, 6590.0],
        "fuel_flow_gph": [80.0, 79.0],
        "fuel_px_psi": [25.0, 24.0],
        "egt_degf": [1100.0, 1090.0],
        "cht_degf": [0.0, 0.0],
        "mp_osi_inhg": [0.0, 0.0],
        "tit_degf": [1400.0, 1390.0],
        "oil_temp_degf": [180.0, 179.0],
        "oil_px_psi": [60.0, 59.0],
        "num_tanks": 1,
        "fuel_quantity_gal_us": (200.0,),
        "num_wheels": 3,
        "wow": [1, 1, 0],
        "gear_pos_norm": [1.0, 1.0, 1.0],
        "gear_steer_norm": [0.0, 0.0, 0.0],
        "gear_compression_norm": [0.25, 0.5, 0.0],
        "cur_time_unix_s": 1_700_000_000,
        "warp_s": -3600,
        "visibility_m": 25000.0,
        "elevator_norm": -0.25,
        "elevator_trim_tab_norm": 0.0,
        "left_flap_norm": 0.0,
        "right_flap_norm": 0.0,
        "left_aileron_norm": 0.5,
        "right_aileron_norm": -0.5,
        "rudder_norm": 0.125,
        "nose_wheel_norm": 0.0,
        "speedbrake_norm": 0.0,
        "spoilers_norm": 1.0,
    }


def assert_state_close(decoded: dict, state: dict) -> None:
    for key, want in state.items():
        got = decoded[key]
        if isinstance(want, list | tuple):
            assert got[: len(want)] == pytest.approx(tuple(want), rel=1e-6, abs=1e-6), key
            assert all(x == 0 for x in got[len(want) :]), key
        elif key in ("lon_rad", "lat_rad", "alt_m") or isinstance(want, int):
            assert got == want, key  # doubles and integers are exact
        else:
            assert got == pytest.approx(want, rel=1e-6, abs=1e-6), key


# ---- the packet ------------------------------------------------------------------------------------------------


def test_packet_size_is_the_headers_408_bytes():
    assert fg.NET_FDM_SIZE == 408
    assert fg.NET_FDM_STRUCT.size == 408
    assert len(fg.pack_net_fdm({})) == 408
    assert len(fg.pack_net_fdm(full_state())) == 408


def test_field_offsets_match_the_header():
    offsets, offset = {}, 0
    for field in fg.NET_FDM_FIELDS:
        offsets[field.wire] = offset
        offset += field.count * struct.calcsize(">" + field.code)
    assert offset == 408
    for wire, want in HEADER_OFFSETS.items():
        assert offsets[wire] == want, wire


def test_big_endian_version_and_zero_defaults():
    packet = fg.pack_net_fdm({})
    assert packet[:4] == b"\x00\x00\x00\x18"  # FG_NET_FDM_VERSION 24, network byte order
    assert packet[4:] == bytes(404)  # padding and every missing field are 0


def test_values_land_big_endian_at_the_header_offsets_in_flightgear_units():
    state = {
        "lon_rad": 1.0,
        "alt_m": -0.5,
        "agl_m": 2.0,
        "phidot_rad_s": 0.25,
        "vcas_mps": 1852.0 / 3600.0,  # 1 kt
        "v_north_mps": 0.3048,  # 1 ft/s
        "a_x_pilot_mps2": 3 * 0.3048,  # 3 ft/s^2
        "num_engines": 1,
        "eng_state": [2],
        "rpm": [0.5],
        "num_wheels": 3,
        "wow": [0, 0, 1],
        "warp_s": -2,
        "spoilers_norm": -1.0,
    }
    p = fg.pack_net_fdm(state)
    o = HEADER_OFFSETS
    assert p[o["longitude"] : o["longitude"] + 8] == struct.pack(">d", 1.0)
    assert struct.unpack_from(">d", p, o["altitude"])[0] == -0.5
    assert struct.unpack_from(">f", p, o["agl"])[0] == 2.0
    assert struct.unpack_from(">f", p, o["phidot"])[0] == 0.25
    assert struct.unpack_from(">f", p, o["vcas"])[0] == pytest.approx(1.0, rel=1e-7)
    assert struct.unpack_from(">f", p, o["v_north"])[0] == pytest.approx(1.0, rel=1e-7)
    assert struct.unpack_from(">f", p, o["A_X_pilot"])[0] == pytest.approx(3.0, rel=1e-7)
    assert p[o["num_engines"] : o["num_engines"] + 4] == b"\x00\x00\x00\x01"
    assert struct.unpack_from(">4I", p, o["eng_state"]) == (2, 0, 0, 0)
    assert struct.unpack_from(">f", p, o["rpm"])[0] == 0.5
    assert struct.unpack_from(">I3I", p, o["num_wheels"]) == (3, 0, 0, 1)
    assert p[o["warp"] : o["warp"] + 4] == b"\xff\xff\xff\xfe"
    assert struct.unpack_from(">f", p, o["spoilers"])[0] == -1.0


def test_pack_unpack_round_trip():
    state = full_state()
    packet = fg.pack_net_fdm(state)
    decoded = fg.unpack_net_fdm(packet)
    assert decoded["version"] == 24
    assert set(decoded) == set(state) | {"version"}
    assert_state_close(decoded, state)
    assert fg.pack_net_fdm(decoded) == packet  # byte-exact through the unit conversions


def test_numpy_inputs_are_accepted():
    np = pytest.importorskip("numpy")
    state = {"phi_rad": np.float32(0.5), "num_engines": np.int64(1), "rpm": np.array([100.0]), "wow": np.array([1])}
    decoded = fg.unpack_net_fdm(fg.pack_net_fdm(state))
    assert decoded["phi_rad"] == 0.5 and decoded["num_engines"] == 1
    assert decoded["rpm"] == (100.0, 0.0, 0.0, 0.0) and decoded["wow"] == (1, 0, 0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(
    "key, value_of, name",
    [
        ("lat_rad", lambda x: x, "lat_rad"),
        ("theta_rad", lambda x: x, "theta_rad"),
        ("v_down_mps", lambda x: x, "v_down_mps"),
        ("rpm", lambda x: [1.0, x], "rpm[1]"),
    ],
)
def test_non_finite_values_are_refused_naming_the_field(bad, key, value_of, name):
    with pytest.raises(ValueError, match=rf"'{re.escape(name)}'.*not finite"):
        fg.pack_net_fdm({key: value_of(bad)})


def test_float32_overflow_is_refused_naming_the_field():
    with pytest.raises(ValueError, match="'v_east_mps'.*float32"):
        fg.pack_net_fdm({"v_east_mps": 2e38})  # finite in m/s, 6.6e38 ft/s overflows float32
    fg.pack_net_fdm({"alt_m": 1e300})  # a double member: fine


@pytest.mark.parametrize(
    "state, match",
    [
        ({"v_north_fps": 1.0}, "unknown FGNetFDM key 'v_north_fps'.*v_north_mps"),
        ({"rpm": [1.0] * 5}, "'rpm' has 5 values"),
        ({"num_engines": 5}, "'num_engines' = 5 exceeds"),
        ({"num_wheels": 4}, "'num_wheels' = 4 exceeds"),
        ({"num_tanks": -1}, "'num_tanks' = -1 is outside"),
        ({"eng_state": [3]}, r"'eng_state\[0\]' = 3 is not one of"),
        ({"wow": [0, 2]}, r"'wow\[1\]' = 2 is not one of"),
        ({"warp_s": 2**31}, "'warp_s'.*int32"),
        ({"version": 25}, "'version' is 25"),
    ],
)
def test_invalid_states_raise_value_error(state, match):
    with pytest.raises(ValueError, match=match):
        fg.pack_net_fdm(state)


@pytest.mark.parametrize(
    "state", [{"phi_rad": "0.1"}, {"num_engines": 1.0}, {"rpm": 100.0}, {"rpm": "1234"}, {"wow": [0.5]}]
)
def test_wrong_types_raise_type_error(state):
    with pytest.raises(TypeError):
        fg.pack_net_fdm(state)


def test_unpack_refuses_wrong_size_version_and_counts():
    packet = fg.pack_net_fdm({})
    with pytest.raises(ValueError, match="408 bytes, got 407"):
        fg.unpack_net_fdm(packet[:-1])
    with pytest.raises(ValueError, match="version is 25"):
        fg.unpack_net_fdm(struct.pack(">I", 25) + packet[4:])
    o = HEADER_OFFSETS["num_engines"]
    with pytest.raises(ValueError, match="num_engines = 9"):
        fg.unpack_net_fdm(packet[:o] + struct.pack(">I", 9) + packet[o + 4 :])


# ---- the UDP sender --------------------------------------------------------------------------------------------


def test_sender_delivers_a_decodable_packet_over_loopback():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as listener:
        listener.bind(("127.0.0.1", 0))
        listener.settimeout(1.0)
        port = listener.getsockname()[1]
        state = full_state()
        with fg.FlightGearSender("127.0.0.1", port) as sender:
            sent = sender.send(state)
            assert sender.packets_sent == 1
        assert sender.closed
        data = listener.recv(2048)
    assert data == sent and len(data) == 408
    assert_state_close(fg.unpack_net_fdm(data), state)
    with pytest.raises(ValueError, match="closed"):
        sender.send(state)


def test_sender_refuses_bad_port_and_sends_nothing_for_a_bad_state():
    with pytest.raises(ValueError, match="outside 1..65535"):
        fg.FlightGearSender("127.0.0.1", 0)
    with fg.FlightGearSender("127.0.0.1", 9) as sender:  # discard port: nothing listens, nothing is sent
        with pytest.raises(ValueError, match="not finite"):
            sender.send({"psi_rad": math.nan})
        assert sender.packets_sent == 0


@pytest.mark.parametrize(
    "text, want",
    [
        ("127.0.0.1:5550", ("127.0.0.1", 5550)),
        ("localhost:1", ("localhost", 1)),
        ("fg-host.example:65535", ("fg-host.example", 65535)),
        ("[::1]:5550", ("::1", 5550)),
    ],
)
def test_parse_host_port_accepts(text, want):
    assert fg.parse_host_port(text) == want


@pytest.mark.parametrize(
    "text",
    [
        "",
        "localhost",
        "localhost:",
        ":5550",
        "host:abc",
        "host:0",
        "host:65536",
        "host:-1",
        "host: 5550",
        "a:b:5550",
        "::1:5550",
        "[localhost]:5550",
        "[::1]5550",
        " host:5550",
        "host:5550x",
    ],
)
def test_parse_host_port_errors_name_the_value_and_the_form(text):
    with pytest.raises(ValueError) as info:
        fg.parse_host_port(text)
    message = str(info.value)
    assert repr(text) in message
    assert "HOST:PORT" in message


# ---- pilot input -----------------------------------------------------------------------------------------------


def poll_until(receiver: fg.PilotInputReceiver, lines_expected: int, timeout_s: float = 1.0) -> list[dict]:
    """Poll until `lines_expected` lines have been counted (loopback delivery is immediate on Linux; this just
    makes the test independent of it).  Returns the non-None poll results."""
    results = []
    deadline = time.monotonic() + timeout_s
    while True:
        sample = receiver.poll()
        if sample is not None:
            results.append(sample)
        counted = receiver.accepted_packets + receiver.bad_packets + receiver.out_of_range_packets
        if counted >= lines_expected:
            return results
        remaining = deadline - time.monotonic()
        assert remaining > 0, f"only {counted} of {lines_expected} lines arrived"
        select.select([receiver], [], [], remaining)


@pytest.fixture
def link():
    with fg.PilotInputReceiver(0) as receiver, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        assert receiver.port != 0

        def send(*datagrams: bytes) -> None:
            for d in datagrams:
                tx.sendto(d, ("127.0.0.1", receiver.port))

        yield receiver, send


def test_poll_returns_none_without_blocking_when_nothing_arrived(link):
    receiver, _ = link
    t0 = time.perf_counter()
    assert receiver.poll() is None
    assert time.perf_counter() - t0 < 0.05
    assert receiver.latest is None


def test_pilot_input_over_loopback(link):
    receiver, send = link
    send(b"0.5,0.1,-0.2,0.3\n")
    (sample,) = poll_until(receiver, 1)
    assert sample == {"collective_norm": 0.5, "lateral_norm": 0.1, "longitudinal_norm": -0.2, "pedal_norm": 0.3}
    assert list(sample) == list(fg.PILOT_INPUT_FIELDS)
    assert receiver.poll() is None  # nothing new...
    assert receiver.latest == sample  # ...but the last sample is held
    assert receiver.latest_time_s is not None

    send(b"0,-1,1,-1\n", b"1.0000,1.0000,-1.0000,1.0000\n0.25, 0.5 ,-0.5,1e-1\n")  # range ends; 2 lines in one
    poll_until(receiver, 4)
    assert receiver.latest == {
        "collective_norm": 0.25,
        "lateral_norm": 0.5,
        "longitudinal_norm": -0.5,
        "pedal_norm": 0.1,
    }
    assert (receiver.accepted_packets, receiver.bad_packets, receiver.out_of_range_packets) == (4, 0, 0)


def test_malformed_and_out_of_range_lines_are_counted_and_dropped(link):
    receiver, send = link
    send(b"0.5,0,0,0\n")
    poll_until(receiver, 1)
    good = receiver.latest
    malformed = [
        b"0.5,0,0\n",  # three fields
        b"0.5,0,0,0,0\n",  # five
        b"x,0,0,0\n",  # not a number
        b"nan,0,0,0\n",  # not finite
        b"0.5,inf,0,0\n",
        b"0.5,0,1_0,0\n",  # Python's float() would take it
        b"0x1,0,0,0\n",
        b"0.5,0,0,0",  # no terminator
        b"\n",  # empty line
        b"\xff\xfe,0,0,0\n",  # not ASCII
    ]
    out_of_range = [b"1.5,0,0,0\n", b"-0.01,0,0,0\n", b"0.5,1.01,0,0\n", b"0.5,0,-1.5,0\n", b"0.5,0,0,2e3\n"]
    send(*malformed, *out_of_range)
    results = poll_until(receiver, 1 + len(malformed) + len(out_of_range))
    assert results == []  # nothing valid arrived: poll said None
    assert receiver.latest == good  # the last valid sample, not a clamped one
    assert receiver.bad_packets == len(malformed)
    assert receiver.out_of_range_packets == len(out_of_range)
    assert receiver.accepted_packets == 1


def test_a_datagram_with_bad_and_good_lines_keeps_the_good_ones(link):
    receiver, send = link
    send(b"0.1,0,0,0\n2,0,0,0\nbad\n0.2,0,0,0\n")
    (sample,) = poll_until(receiver, 4)
    assert sample["collective_norm"] == 0.2
    assert (receiver.accepted_packets, receiver.bad_packets, receiver.out_of_range_packets) == (2, 1, 1)


def test_closed_receiver_refuses_poll():
    receiver = fg.PilotInputReceiver(0)
    receiver.close()
    assert receiver.closed
    with pytest.raises(ValueError, match="closed"):
        receiver.poll()


def test_parse_pilot_input_line_raises_the_range_error_subclass():
    assert fg.parse_pilot_input_line("1,-1,1,-1") == dict(
        zip(fg.PILOT_INPUT_FIELDS, (1.0, -1.0, 1.0, -1.0), strict=True)
    )
    with pytest.raises(fg.PilotInputRangeError, match="collective_norm = 1.5"):
        fg.parse_pilot_input_line("1.5,0,0,0")
    with pytest.raises(ValueError) as info:
        fg.parse_pilot_input_line("a,0,0,0")
    assert not isinstance(info.value, fg.PilotInputRangeError)


def test_generic_protocol_xml_matches_the_receiver():
    root = ET.fromstring(fg.GENERIC_PROTOCOL_XML.encode())
    assert root.tag == "PropertyList"
    output = root.find("generic/output")
    assert output.findtext("binary_mode") == "false"
    assert output.findtext("var_separator") == ","
    assert output.findtext("line_separator") == "newline"
    chunks = output.findall("chunk")
    assert [c.findtext("name") + "_norm" for c in chunks] == list(fg.PILOT_INPUT_FIELDS)
    assert [c.findtext("node") for c in chunks] == [
        "/controls/engines/engine[0]/throttle",
        "/controls/flight/aileron",
        "/controls/flight/elevator",
        "/controls/flight/rudder",
    ]
    assert all(c.findtext("type") == "float" for c in chunks)
    # FlightGear's ASCII output: each chunk's printf format, joined by var_separator, ended by the line separator.
    values = (1.0, -0.123456, 0.5, -1.0)
    line = ",".join(c.findtext("format") % v for c, v in zip(chunks, values, strict=True))
    assert fg.parse_pilot_input_line(line) == pytest.approx(
        dict(zip(fg.PILOT_INPUT_FIELDS, values, strict=True)), abs=1e-5
    )
    assert fg.GENERIC_PROTOCOL_NAME + ".xml" in fg.GENERIC_PROTOCOL_XML


def test_sender_and_receiver_resolve_localhost_to_ipv4():
    with fg.PilotInputReceiver(0, host="localhost") as receiver, fg.FlightGearSender("localhost", 5550) as sender:
        assert receiver.address[0] == "127.0.0.1"
        assert sender.address == ("127.0.0.1", 5550)
