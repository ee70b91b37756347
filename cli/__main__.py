"""The ``gbump`` command line: one verb per module, errors as one line."""

from __future__ import annotations

import argparse
import atexit
import gc
import importlib
import os
import sys
import threading
import warnings
from typing import NoReturn

from gbump.allocator import keep_freed_memory
from gbump.model.errors import GbumpError
from gbump.model.files import reason
from gbump.model.progress import showing

# Each verb is a module of gbump.verbs with NAME, HELP, add_arguments(parser) and run(args).
VERBS = ["config", "gates", "verilog", "cosim", "vectors", "render", "figures", "compare", "bench", "explore"]

# The exit code of a command whose reader closed the pipe, as a shell reports one killed by SIGPIPE.
BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """Usage mistakes as one line, like every other error; ``--help`` shows the usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(verbs=VERBS) -> argparse.ArgumentParser:
    """The parser of ``verbs`` (default: all of them)."""
    parser = _Parser(
        prog="gbump",
        description="Gouraud bump-mapping engine: golden model, RTL generator and co-verification.")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB", parser_class=_Parser)
    for verb in verbs:
        module = importlib.import_module(f"gbump.verbs.{verb.replace('-', '_')}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.add_argument("--quiet", action="store_true", help="no progress bars")
        p.set_defaults(run=module.run)
    return parser


def main(argv=None) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    # A run of one verb imports that verb alone (start-up time); anything else gets the whole parser.
    verbs = [words[0]] if words and words[0] in VERBS else VERBS
    args = build_parser(verbs).parse_args(words)
    # Warnings are held back: beside an error they would only bury its one line.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        code, message = _run(args)
    if message:
        print(f"gbump {args.verb}: {message}", file=sys.stderr)
    elif code != BROKEN_PIPE:
        for text in dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught):
            print(f"gbump {args.verb}: warning: {text}", file=sys.stderr)
    return code


def _run(args) -> tuple[int, str | None]:
    """The verb's exit code and the one line to print on failure."""
    from gbump.common import progress_display

    if not gc.isenabled():
        # The command's start-up (cli) ran without the cyclic collector: its imports make some
        # hundred thousand objects that live as long as the process and are no garbage, and the
        # collector would have gone through them some fifty times. Frozen, they are left out
        # of every later collection; the verb's work is collected as usual.
        gc.freeze()
        gc.enable()
    try:
        with showing(progress_display(args)):
            code = args.run(args)
        sys.stdout.flush()
        return code, None
    except GbumpError as e:
        return 2, f"error: {e}"
    except BrokenPipeError:
        # The reader has gone: say nothing more, and let nothing flush into the closed pipe at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return BROKEN_PIPE, None
    except KeyboardInterrupt:
        return 130, "interrupted"
    except MemoryError:
        return 2, "error: out of memory (docs/scenes.md states the size limits)"
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        return 2, f"error: {where}{reason(e)}"


def cli() -> NoReturn:
    """The ``gbump`` command: :func:`main` on the process's arguments, then the process ends."""
    gc.disable()   # until the verb runs (_run)
    keep_freed_memory()
    if sys.argv[1:2] == ["cosim"]:
        # The simulator keeps a core of its own beside the model. NumPy's BLAS, not loaded yet,
        # would start a thread per core that spins now and then beside it, for no work:
        # co-simulation multiplies no large matrices.
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        # A repeated co-simulation's RTL run starts now, on the cached words of the last run of
        # these words, while the rest loads; the engine checks it before it takes it over.
        from gbump.testbench.simulation.verilator import head_start
        head_start.start(sys.argv[1:])
    _end(main())


def _end(code: int) -> NoReturn:
    """Exit with ``code``, without the interpreter's teardown when nothing is left running.

    Once the verb has returned, the files it wrote are closed (written atomically, in
    ``with`` blocks); the atexit functions and the flush of stdout and stderr still run here.
    An ordinary exit would add freeing each object of each module one by one and stopping
    NumPy's BLAS threads: a tenth of a second of a one-second render, which the system
    does at once when the process ends. A thread still running, other than the model's
    idle pool, gets the ordinary exit, which waits for it.
    """
    workers = sys.modules.get("gbump.model.pipeline.workers")   # the pool exists only if this is loaded
    if workers is not None:
        workers.close()
    head = sys.modules.get("gbump.testbench.simulation.verilator.head_start")
    if head is not None:
        head.discard()   # a head start the command never reached (it failed first)
    if threading.active_count() > 1:
        sys.exit(code)
    atexit._run_exitfuncs()   # what the interpreter would run first, and then forget
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except OSError:
        sys.exit(code)        # the ordinary exit reports what is left unwritten
    os._exit(code)


if __name__ == "__main__":
    cli()
