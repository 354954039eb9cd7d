"""The probes file is untrusted input: malformed, huge or non-finite files are refused with the key named."""

import json

import pytest
from rotor_inflow_fmu.cli import MAX_PROBES, MAX_PROBES_FILE_BYTES, MAX_WAKE_PROBES, read_probes
from rotor_inflow_fmu.generate import FmuSpec, Probe

from inflow_core.errors import InflowConfigError


def _write(tmp_path, text):
    path = tmp_path / "probes.toml"
    path.write_text(text)
    return path


def _error(tmp_path, text):
    path = _write(tmp_path, text)
    with pytest.raises(InflowConfigError) as info:
        read_probes(path)
    assert str(path) in str(info.value)
    return str(info.value)


def test_a_valid_file(tmp_path):
    text = '[[probe]]\nname = "tail"\nx = -7.0\ny = 0.3\nz = 1\n[[probe]]\nname = "wing"\nx = 1\ny = 2.0\nz = -0.5\n'
    probes = read_probes(_write(tmp_path, text))
    assert probes == (Probe("tail", -7.0, 0.3, 1.0), Probe("wing", 1.0, 2.0, -0.5))


@pytest.mark.parametrize(
    ("value", "key"),
    [("nan", ".x = nan"), ("inf", ".x = inf"), ("-inf", ".x = -inf"), ("1e6", ".x = 1000000.0"), ('"3"', ".x = '3'"),
     ("true", ".x = True")],
)  # fmt: skip
def test_a_bad_coordinate_names_the_probe_and_the_key(tmp_path, value, key):
    message = _error(tmp_path, f'[[probe]]\nname = "tail"\nx = {value}\ny = 0\nz = 1\n')
    assert "probe[0] ('tail')" + key in message


def test_malformed_files(tmp_path):
    assert "not valid TOML" in _error(tmp_path, '[[probe]]\nname = "unterminated\n')
    assert "unknown key(s) ['probes']" in _error(tmp_path, "[[probes]]\n")
    assert "array of tables" in _error(tmp_path, "probe = 3\n")
    assert "keys missing ['z']" in _error(tmp_path, '[[probe]]\nname = "a"\nx = 0\ny = 0\n')
    assert "probe[0].name must be a string" in _error(tmp_path, "[[probe]]\nname = 1\nx = 0\ny = 0\nz = 0\n")
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InflowConfigError, match="not UTF-8"):
        read_probes(path)
    with pytest.raises(InflowConfigError, match="cannot read"):
        read_probes(tmp_path / "absent.toml")


def test_huge_files_and_too_many_probes_are_refused(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# padding\n" * (MAX_PROBES_FILE_BYTES // 10 + 1))
    with pytest.raises(InflowConfigError, match=f"at most {MAX_PROBES_FILE_BYTES} are read"):
        read_probes(big)
    many = "".join(f'[[probe]]\nname = "p{i}"\nx = 0\ny = 0\nz = -1\n' for i in range(MAX_PROBES + 1))
    assert f"{MAX_PROBES + 1} probes; at most {MAX_PROBES}" in _error(tmp_path, many)
    wake = "".join(f'[[probe]]\nname = "p{i}"\nx = 0\ny = 0\nz = 1\n' for i in range(MAX_WAKE_PROBES + 1))
    assert f"{MAX_WAKE_PROBES + 1} probes below the disk" in _error(tmp_path, wake)


def test_names_must_be_unique_identifiers(tmp_path):
    """The name becomes FMU variable names (<name>_u ...): the spec refuses anything else, naming it."""
    for name in ("a b", "1st", 'x"y', "a" * 60, ""):
        path = _write(tmp_path, f"[[probe]]\nname = {json.dumps(name)}\nx = 0\ny = 0\nz = -1\n")  # a TOML string
        with pytest.raises(InflowConfigError, match="unique identifier"):
            FmuSpec(odd=2, even=None, probes=read_probes(path))
    with pytest.raises(InflowConfigError, match="unique identifier"):
        FmuSpec(odd=2, even=None, probes=(Probe("a", 0, 0, -1), Probe("a", 1, 0, -1)))
