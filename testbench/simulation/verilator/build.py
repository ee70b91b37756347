"""Compile the generated Verilog and the harness into one shared library, cached.

A build directory is named ``<config digest>-<harness hash>-<verilator version>``
under ``$GBUMP_CACHE/verilator`` (default ``~/.cache/gbump/verilator``). The
harness hash covers the harness source, the generated Verilog, ``ports.json``
and the build flags, so an RTL change rebuilds while a second run of the same
design does not. Builds of one directory are serialized by a file lock, so
parallel test workers share a build instead of racing. An index beside them
records each build under the digest of what generates its Verilog (the
configuration, the RTL generator's code, Amaranth's and Verilator's
versions), so that a cached build is found without generating the Verilog.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from gbump.model import cache
from gbump.model.config import EngineConfig
from gbump.model.errors import ToolError, limit_reached
from gbump.model.progress import shown
from gbump.testbench import children

from gbump.testbench.simulation.ports import PortMap
from gbump.testbench.tools import tool

__all__ = ["Build", "build", "compile_library", "cache_root", "header_text", "cpp_name", "BuildError", "LIBRARY",
           "FLAGS", "CFLAGS", "LDFLAGS", "ENGINE_FLAGS", "verilator_version"]

HARNESS = Path(__file__).with_name("harness.cpp")
LIBRARY = "libgbump_cosim.so"
VERILOG = "gbump_fragment_pipeline.v"
# Verilator's lint warnings are the RTL's business (docs/rtl.md); here they only slow the build.
FLAGS = ("--cc", "--exe", "--build", "-O3", "--x-assign", "fast", "--x-initial", "fast",
         "--noassert", "-Wno-fatal", "-Wno-lint", "-Wno-style")
# A shared library that calls its own functions directly: without semantic interposition and with
# -Bsymbolic the generated model's many small scheduler functions are inlined or called without
# the PLT (a quarter less CPU for a frame's cycles); nothing loads another definition over them.
CFLAGS = "-fPIC -O2 -fno-semantic-interposition"
LDFLAGS = "-shared -Wl,-Bsymbolic"
# The engine's library is the hot loop of every co-simulation. Verilator's makefile would compile
# the harness with -Os (its OPT_FAST, which comes after CFLAGS there); here every file gets
# CFLAGS' -O2, and the link optimizes across files, inlining the scheduler's functions into the
# harness's loop: 7 % fewer instructions a cycle (callgrind, bench-torus 256²).
ENGINE_FLAGS = ("-MAKEFLAGS", "OPT_FAST= OPT_GLOBAL=", "-CFLAGS", "-flto", "-LDFLAGS", "-flto=auto")


class BuildError(ToolError):
    """Verilator or the C++ compiler failed; the message ends with the log's tail."""


@dataclass(frozen=True)
class Build:
    """A compiled engine: the library, the port map it was built from, how long it took."""

    directory: Path
    library: Path
    ports: PortMap
    seconds: float
    cached: bool


def cache_root() -> Path:
    return cache.cache_dir("verilator")


def _source_key(cfg: EngineConfig) -> str:
    """What the generated Verilog is made from: the configuration and the generator's code.

    A build found under this key needs no Verilog generated (an Amaranth
    elaboration of a second or more) to be recognised.
    """
    import gbump.hdl
    import gbump.model.spec

    files = sorted(Path(gbump.hdl.__file__).parent.glob("*.py")) + sorted(
        Path(gbump.model.spec.__file__).parent.glob("*.py")) + [Path(cache.__file__).with_name("config.py")]
    return cache.digest(cfg.digest(), *(f.read_bytes() for f in files), HARNESS.read_bytes(), FLAGS, CFLAGS, LDFLAGS,
                        ENGINE_FLAGS, installed_version("amaranth"), verilator_version())


def _indexed(cfg: EngineConfig, key: str) -> Build | None:
    """The cached build recorded under the source ``key``, if it is still there."""
    try:
        directory = cache_root() / (cache_root() / "index" / key).read_text().strip()
        record = json.loads((directory / "build.json").read_text())
        ports = PortMap.from_json(json.loads((directory / "ports.json").read_text()), cfg)
    except (OSError, ValueError):
        return None
    if not (directory / LIBRARY).exists():
        return None
    return Build(directory, directory / LIBRARY, ports, record["seconds"], True)


def verilator_version() -> str:
    return installed_version("verilator")


def installed_version(name: str) -> str:
    """The version of the installed distribution ``name``, from the name of its ``.dist-info``
    folder, the first on the path as ``importlib.metadata`` finds it, without importing that
    (a twentieth of a second of every co-simulation's start); ``importlib.metadata`` otherwise."""
    for folder in sys.path:
        for found in Path(folder or ".").glob(f"{name}-*.dist-info"):
            version = found.name[len(name) + 1:-len(".dist-info")]
            if "-" not in version:
                return version
    import importlib.metadata

    return importlib.metadata.version(name)


def cpp_name(name: str) -> str:
    """The C++ member name Verilator gives a port: an underscore after an underscore
    is written ``__05F``, so ``frag__valid`` becomes ``frag___05Fvalid``."""
    out = []
    for i, ch in enumerate(name):
        out.append("__05F" if ch == "_" and i and name[i - 1] == "_" else ch)
    return "".join(out)


def header_text(ports: PortMap, cfg: EngineConfig) -> str:
    """``gbump_ports.h``: the top's class, its stream ports and the payload word counts."""
    lines = [f"// Written by gbump.testbench.simulation.verilator.build for {ports.top}.",
             f'#include "V{ports.top}.h"', f"#define GBUMP_TOP V{ports.top}"]
    for stream in ("state", "frag", "color"):
        for part in ("valid", "ready", "payload"):
            lines.append(f"#define GBUMP_{stream.upper()}_{part.upper()} {cpp_name(f'{stream}__{part}')}")
    power, palette = ports.has_power, ports.has_palette
    lines += [
        f"#define STATE_WORDS {ports.stream('state', 'payload').words}",
        f"#define FRAG_WORDS {ports.stream('frag', 'payload').words}",
        f"#define COLOR_WORDS {ports.stream('color', 'payload').words}",
        f"#define GBUMP_HAS_POWER {int(power)}",
        f"#define POWER_ENTRIES {cfg.power_entries if power else 0}",
        f"#define POWER_WORDS {ports.table_data('power').words if power else 1}",
        f"#define GBUMP_HAS_PALETTE {int(palette)}",
        f"#define PALETTE_ENTRIES {cfg.palette_entries if palette else 0}",
        f"#define PALETTE_WORDS {ports.table_data('palette').words if palette else 1}",
    ]
    return "\n".join(lines) + "\n"


def _generate(cfg: EngineConfig, directory: Path) -> None:
    from gbump.hdl.verilog import generate_verilog
    generate_verilog(cfg, directory)


def build(cfg: EngineConfig, generate=_generate, log=None) -> Build:
    """The engine library for ``cfg``, compiled now or taken from the cache.

    ``generate(cfg, directory)`` writes the Verilog and ``ports.json``; ``log``
    (a text stream, default stderr) hears one line when a build starts.
    """
    key = _source_key(cfg) if generate is _generate else None
    found = _indexed(cfg, key) if key else None
    if found is not None:
        return found
    made = _build(cfg, generate, log)
    if key:
        index = cache_root() / "index"
        index.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=index, delete=False) as f:
            f.write(made.directory.name)
        os.replace(f.name, index / key)
    return made


def _build(cfg: EngineConfig, generate, log) -> Build:
    with tempfile.TemporaryDirectory(prefix="gbump-verilog-") as tmp:
        tmp = Path(tmp)
        generate(cfg, tmp)
        sources = {name: (tmp / name).read_bytes() for name in (VERILOG, "ports.json")}
    ports = PortMap.from_json(json.loads(sources["ports.json"]), cfg)
    header = header_text(ports, cfg).encode()
    digest = hashlib.sha256()
    for part in (HARNESS.read_bytes(), sources[VERILOG], sources["ports.json"], header,
                 " ".join(FLAGS + (CFLAGS, LDFLAGS) + ENGINE_FLAGS).encode()):
        digest.update(hashlib.sha256(part).digest())
    directory = cache_root() / f"{cfg.digest()}-{digest.hexdigest()[:12]}-{verilator_version()}"
    files = {**sources, "gbump_ports.h": header, "harness.cpp": HARNESS.read_bytes()}
    message = (f"gbump: compiling the Verilator engine for configuration {cfg.digest()} "
               f"(once; cached in {directory})")
    seconds, cached = compile_library(directory, files, ports.top, {"config": cfg.digest()}, message, log,
                                      ENGINE_FLAGS)
    return Build(directory, directory / LIBRARY, ports, seconds, cached)


def compile_library(directory: Path, files: dict, top: str, record: dict, message: str, log=None,
                    flags=()) -> tuple[float, bool]:
    """Compile ``files`` (name: bytes; the Verilog and the harness among them) into
    ``directory/LIBRARY`` once: ``(seconds the build took, whether it was there already)``.

    Builds of one directory are serialized by a file lock; ``message`` is printed (to
    ``log``, default stderr) when a build starts; ``record`` goes into ``build.json``;
    ``flags`` are added to Verilator's command line.
    """
    directory.parent.mkdir(parents=True, exist_ok=True)
    with open(directory.parent / f"{directory.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if (directory / LIBRARY).exists():
            return json.loads((directory / "build.json").read_text())["seconds"], True
        print(message, file=log or sys.stderr)
        return _compile(directory, files, top, record, tuple(flags)), False


@shown("Verilator build")
def _compile(directory: Path, files: dict, top: str, record: dict, flags: tuple) -> float:
    start = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix=directory.name + ".", dir=directory.parent))
    try:
        for name, text in files.items():
            (work / name).write_bytes(text)
        sources = sorted(name for name in files if name.endswith((".v", ".cpp")))
        command = [tool("verilator-cli"), *FLAGS, "-j", str(os.cpu_count() or 1), "--top-module", top,
                   "--Mdir", "obj", "-CFLAGS", f"{CFLAGS} -I{work}", "-LDFLAGS", LDFLAGS,
                   *flags, "-o", LIBRARY, *sources]
        done = children.run(command, cwd=work)
        (work / "build.log").write_text(done.stdout + done.stderr)
        if done.returncode != 0:
            tail = limit_reached(done.stdout + done.stderr) or " | ".join((done.stdout + done.stderr).strip().splitlines()[-6:])
            raise BuildError(f"Verilator build failed (log: {work / 'build.log'}): {tail}")
        shutil.move(str(work / "obj" / LIBRARY), work / LIBRARY)
        shutil.rmtree(work / "obj")
        seconds = time.perf_counter() - start
        (work / "build.json").write_text(json.dumps({"seconds": seconds, **record,
                                                     "verilator": verilator_version()}))
        if directory.exists():
            shutil.rmtree(directory)
        work.rename(directory)
    except BaseException:
        if work.exists() and not (work / "build.log").exists():
            shutil.rmtree(work, ignore_errors=True)
        raise
    return seconds
