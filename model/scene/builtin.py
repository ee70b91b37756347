"""The built-in scenes: the scene files of ``model/scene/data/`` (see docs/scenes.md).

One per figure of the paper that shows a rendering, plus ``bench-torus``,
the frame of the speed benchmark (the llvmpipe peer's torus, light set and
sphere-cap map). They ship as package data and go through the same loader
as any file, so every one of them is also an example of the format; a
scene's name is its file's name without ``.toml``.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["BUILTIN_SCENES", "DATA"]

# Beside this file, as the C kernels' sources are: importlib.resources would load tempfile and
# random with it at every start-up, for a package that is always installed as files.
DATA = Path(__file__).with_name("data")

BUILTIN_SCENES = {entry.name.removesuffix(".toml"): entry.read_text()
                  for entry in sorted(DATA.iterdir(), key=lambda entry: entry.name) if entry.name.endswith(".toml")}
