"""Pieces every command-line verb shares: the --config option, errors, progress."""

from __future__ import annotations

import argparse
import contextlib
import sys

from gbump.model.config import EngineConfig
from gbump.model.errors import GbumpError
from gbump.model.limits import check_frame, check_stream
from gbump.model.presets import PRESETS, preset_config

__all__ = ["add_config_option", "config_from_args", "add_jobs_option", "apply_jobs", "add_executor_options",
           "positive_int", "progress_display", "parse_size", "compare_lines"]


def add_config_option(parser: argparse.ArgumentParser) -> None:
    """``--config FILE`` or ``--preset NAME`` (one of them): the engine configuration."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--config", metavar="FILE", help="engine configuration (TOML); default: the built-in one")
    group.add_argument("--preset", metavar="NAME", choices=list(PRESETS),
                       help=f"a named configuration instead of --config: {', '.join(PRESETS)} (docs/explore.md)")


def config_from_args(args) -> EngineConfig:
    if getattr(args, "preset", None):
        return preset_config(args.preset)
    return EngineConfig.load(args.config) if getattr(args, "config", None) else EngineConfig()


def positive_int(text: str) -> int:
    """A positive integer, for argparse's ``type=``."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, not {text!r}")
    return value


def add_jobs_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--jobs", type=positive_int, metavar="N",
                        help="threads of the model's array work (default: one per CPU)")


def apply_jobs(args) -> None:
    """Size the model's thread pool from ``--jobs`` (before anything uses it)."""
    from gbump.model.pipeline import workers
    workers.set_jobs(getattr(args, "jobs", None))


def add_executor_options(parser: argparse.ArgumentParser, jobs_help: str) -> None:
    """``--jobs N`` local processes, or ``--scheduler ADDRESS`` of a Dask cluster (docs/explore.md)."""
    parser.add_argument("--jobs", type=positive_int, default=2, metavar="N", help=jobs_help)
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the Dask cluster of this scheduler (tcp://HOST:PORT) instead of --jobs "
                             "local processes; needs the 'cluster' extra (docs/explore.md)")


def parse_size(text: str, check=check_frame) -> tuple[int, int]:
    """``WxH`` to (width, height), for argparse's ``type=``; ``check`` refuses a size too large."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WxH, like 640x480, not {text!r}") from None
    try:
        check(w, h)
    except GbumpError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return w, h


def parse_stream_size(text: str) -> tuple[int, int]:
    """``WxH`` of a frame whose whole fragment stream is kept (co-simulation, vector export)."""
    return parse_size(text, check_stream)


def progress_display(args):
    """The display of long work for this run: bars on stderr when stdout is a terminal, else none.

    ``--quiet`` and ``--json`` turn it off, so that scripts and JSON readers see
    exactly what they saw without it.
    """
    if getattr(args, "quiet", False) or getattr(args, "json", False) or not sys.stdout.isatty():
        return None
    return _Bars()


class _Bars:
    """Nested tasks of :mod:`gbump.model.progress` as ``rich`` bars that vanish when done."""

    def __init__(self):
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

        self.bars = Progress(TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
                             TimeElapsedColumn(), console=Console(stderr=True), transient=True)
        self.open = 0

    @contextlib.contextmanager
    def __call__(self, label, total):
        if self.open == 0:
            self.bars.start()
        self.open += 1
        handle = _Bar(self.bars, self.bars.add_task(label, total=total))
        try:
            yield handle
        finally:
            self.bars.remove_task(handle.task)
            self.open -= 1
            if self.open == 0:
                self.bars.stop()


class _Bar:
    def __init__(self, bars, task):
        self.bars, self.task = bars, task

    def advance(self, amount: float = 1) -> None:
        self.bars.advance(self.task, amount)

    def update(self, done: float, total: float | None = None) -> None:
        self.bars.update(self.task, completed=done, **({} if total is None else {"total": total}))

    def describe(self, text: str) -> None:
        self.bars.update(self.task, description=text)


def compare_lines(against: str, metrics: dict, bound: str = "") -> list[str]:
    """The two lines of a comparison's report: the whole frame, then the covered pixels
    (``gbump.model.metrics``; a PSNR of None is that of equal images)."""
    def psnr(m):
        return "inf" if m["psnr_db"] is None else f"{m['psnr_db']:.2f}"
    c = metrics["covered"]
    return [f"against {against}, whole frame: PSNR {psnr(metrics)} dB, max {metrics['max_abs_lsb']:.2f} LSB{bound}, "
            f"mean {metrics['mean_abs_lsb']:.3f} LSB, {metrics['differing_pixels']} of {metrics['pixels']} pixels differ",
            f"against {against}, covered pixels ({c['pixels']}): PSNR {psnr(c)} dB, max {c['max_abs_lsb']:.2f} LSB, "
            f"mean {c['mean_abs_lsb']:.3f} LSB"]
