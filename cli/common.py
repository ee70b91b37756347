"""Pieces every command-line verb shares: the --config option, errors, progress."""

from __future__ import annotations

import argparse
import sys
import time

from gbump.model.config import EngineConfig

__all__ = ["add_config_option", "config_from_args", "Progress", "parse_size"]


def add_config_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="FILE", help="engine configuration (TOML); default: the built-in one")


def config_from_args(args) -> EngineConfig:
    return EngineConfig.load(args.config) if getattr(args, "config", None) else EngineConfig()


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` to (width, height), for argparse's ``type=``."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WxH, like 640x480, not {text!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"size must be between 1x1 and 16384x16384, not {text!r}")
    return w, h


class Progress:
    """A one-line progress bar on a terminal's stderr; silent when stderr is not a terminal."""

    def __init__(self, label: str, total: int, stream=None):
        self.label, self.total = label, max(int(total), 1)
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty()
        self.start = time.perf_counter()
        self.done = 0

    def advance(self, amount: int = 1) -> None:
        self.done += amount
        if self.enabled:
            frac = min(self.done / self.total, 1.0)
            bar = "#" * int(frac * 30)
            elapsed = time.perf_counter() - self.start
            self.stream.write(f"\r{self.label} [{bar:<30}] {frac:6.1%} {elapsed:6.1f}s")
            self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
