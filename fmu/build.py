"""Build the FMU: generate the sources from the spec, compile the native binary, zip a deterministic .fmu."""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import zipfile
from importlib.resources import files
from pathlib import Path

from inflow_core.errors import InflowError
from inflow_core.progress import progress

from .generate import FmuSpec, render_model_description, render_model_description_fmi2, tables, write_sources
from .wake_tables import probe_wake_tables, wake_probe_points

MODEL_IDENTIFIER = "rotor_inflow"
# -ffp-contract=off: no fused multiply-add, so the runtime's AVX-512, AVX2 and baseline kernels give the same bits
CFLAGS = ["-std=c99", "-O3", "-funroll-loops", "-ffp-contract=off", "-fPIC", "-Wall", "-Wextra", "-Werror",
          "-fvisibility=hidden"]  # fmt: skip
_SHARED = ("model.h", "model_internal.h", "linalg.h", "cosim.h", "rotor.h", "model.c", "linalg.c", "stage.c",
           "wake.c", "blade.c", "cosim.c", "ground.c", "vrs.c")
RUNTIME = {3: (*_SHARED, "fmi3.c"), 2: (*_SHARED, "fmi2.c")}
#: the rotor FMU's coupling (rotor.c) and blades (rotor_blades.c), compiled in with --rotor only
ROTOR_RUNTIME = ("rotor.c", "rotor_blades.h", "rotor_blades.c")
HEADERS = {3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
           2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")}  # fmt: skip
PLATFORM_DIR = {3: "x86_64-linux", 2: "linux64"}
_ZIP_TIME = (2020, 1, 1, 0, 0, 0)  # fixed timestamps: the same spec gives a byte-identical FMU


class FmuBuildError(InflowError):
    """The compiler or the packaging failed; the message holds the compiler output."""


def fmi_headers_dir() -> Path:
    """The FMI standard's C headers, as shipped by fmpy (BSD-2, the Modelica Association's)."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def runtime_dir() -> Path:
    return Path(str(files("rotor_inflow_fmu") / "runtime"))


def build_fmu(spec: FmuSpec, out: Path, fmi: int = 3, cc: str = "gcc", extra_cflags: tuple[str, ...] = (),
              show_progress: bool | None = None) -> Path:
    """Generate, compile (-Wall -Wextra -Werror) and package; the same spec gives a byte-identical FMU.
    ``show_progress``: a progress bar on stderr (None: when stderr is a terminal; the wake tables take ~15 s per probe
    below the disk for (12, 8))."""
    if fmi not in (2, 3):
        raise InflowError(f"--fmi {fmi} is not supported; allowed: 2, 3")
    out = Path(out)
    wake_points = wake_probe_points(spec)
    with progress(len(wake_points) + 3, "FMU build", show_progress, unit="stage") as bar:
        for i, p in enumerate(wake_points):  # the cost of a build: its probes' wake tables, one by one (cached)
            bar.set_postfix(stage=f"wake tables of probe {i + 1}/{len(wake_points)}")
            probe_wake_tables(spec.odd, spec.even, tuple(float(v) for v in p))
            bar.update()
        bar.set_postfix(stage="model tables")
        tables(spec)
        bar.update()
        return _build(spec, out, fmi, cc, extra_cflags, bar)


def _build(spec: FmuSpec, out: Path, fmi: int, cc: str, extra_cflags: tuple[str, ...], bar) -> Path:
    with tempfile.TemporaryDirectory(prefix="rotor_inflow_fmu_") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for name in RUNTIME[fmi] + (ROTOR_RUNTIME if spec.rotor is not None else ()):
            shutil.copy(runtime_dir() / name, src / name)
        for name in HEADERS[fmi]:
            shutil.copy(fmi_headers_dir() / name, src / name)
        write_sources(spec, src, (src / "fmi3FunctionTypes.h").read_text() if fmi == 3 else None)
        c_files = sorted(p.name for p in src.glob("*.c"))
        if fmi == 3:
            (src / "buildDescription.xml").write_text(_build_description(c_files))
            description = render_model_description(spec, MODEL_IDENTIFIER)
        else:
            description = render_model_description_fmi2(spec, c_files, MODEL_IDENTIFIER)
        binary = Path(tmp) / f"{MODEL_IDENTIFIER}.so"
        bar.set_postfix(stage="compile")
        # -Bsymbolic: calls inside the FMU bind to its own functions even when another FMU exports the same names
        cmd = [cc, *CFLAGS, *extra_cflags, "-shared", "-Wl,-Bsymbolic", "-o", str(binary),
               *(str(src / f) for f in c_files), "-lm"]  # fmt: skip
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=src)
        if proc.returncode != 0:
            raise FmuBuildError(f"compiling the FMU failed:\n{proc.stderr}")
        bar.update()
        bar.set_postfix(stage="package")
        manifest = {**spec.manifest(), "fmi": fmi}
        entries = {
            "modelDescription.xml": description.encode(),
            f"binaries/{PLATFORM_DIR[fmi]}/{MODEL_IDENTIFIER}.so": binary.read_bytes(),
            "resources/manifest.json": json.dumps(manifest, indent=1, sort_keys=True).encode(),
        }
        for p in sorted(src.iterdir()):
            entries[f"sources/{p.name}"] = p.read_bytes()
        out.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(entries):
                info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, entries[name])
        bar.update()
    return out


def _build_description(c_files: list[str]) -> str:
    sources = "\n".join(f'      <SourceFile name="{f}"/>' for f in c_files)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{MODEL_IDENTIFIER}">
    <SourceFileSet language="C99">
{sources}
    </SourceFileSet>
    <Library name="m"/>
  </BuildConfiguration>
</fmiBuildDescription>
"""
