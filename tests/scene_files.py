"""The test suite's own scene files (``tests/scenes/``), as text, for the tests that vary them."""

from pathlib import Path

SCENES = Path(__file__).with_name("scenes")


def scene_text(name: str) -> str:
    return (SCENES / f"{name}.toml").read_text()
