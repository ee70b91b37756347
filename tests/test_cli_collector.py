"""The command's collector setting: start-up runs without the cyclic collector, the verb with it."""

import subprocess
import sys

CHILD = r"""
import gc, sys
import gbump.verbs.config as verb
def run(args):
    print(gc.isenabled(), gc.get_freeze_count() > 10000)   # the start-up's objects, frozen
    return 0
verb.run = run
sys.argv = ["gbump", "config"]
from gbump.__main__ import cli
print(gc.isenabled(), gc.get_freeze_count())
cli()
"""


def test_the_verb_runs_with_the_collector_and_the_start_up_frozen():
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["True", "0", "True", "True"]


def test_main_leaves_the_collector_as_it_finds_it():
    import gc
    from gbump.__main__ import main

    assert gc.isenabled()
    frozen = gc.get_freeze_count()
    assert main(["config"]) == 0
    assert gc.isenabled() and gc.get_freeze_count() == frozen
