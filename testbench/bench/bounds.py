"""Every error bound against the worst case the adversarial search finds (the table of docs/numerics.md).

    gbump bench bounds [--configs NAMES] [--shininess LIST] [--size N] [--json]

Per configuration of the search (``testbench/bench/adversarial.py``,
``CONFIGS``), shininess and bounded quantity (the dot product, fd and fs of one
light, and the output with 1 and 4 lights): the bound of ``model/spec/bounds.py``,
the worst found, and their ratio, which must stay at most 1.5. The output rows
are in output codes, the rest in 1/255. Exits 1 if anything found exceeds its
bound or a bound is more than 1.5 times the worst found.
"""

from __future__ import annotations

import argparse
import json
import time

from gbump.testbench.bench.adversarial import CONFIGS, SHININESS, SIZE, search_all

__all__ = ["TIGHT", "measure", "run", "add_arguments"]

TIGHT = 1.5


def measure(names, shininess, size: int = SIZE, progress=None) -> list[dict]:
    """One row per configuration, shininess and quantity: bound, found, ratio, seconds of the search."""
    rows = []
    for name in names:
        for s in shininess:
            start = time.perf_counter()
            found = search_all(CONFIGS[name], s, (1, 4), size)
            seconds = time.perf_counter() - start
            for quantity, (worst, bound) in found.items():
                scale = 1 if quantity.startswith("output") else 255
                rows.append({"config": name, "shininess": s, "quantity": quantity, "bound": bound * scale,
                             "found": worst * scale, "ratio": bound / max(worst, 1e-12),
                             "seconds": round(seconds, 1)})
            if progress:
                progress(rows[-len(found):])
    return rows


def _names(text):
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in CONFIGS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"configurations must be among {', '.join(CONFIGS)}, not {text!r}")
    return names


def _shininess(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"shininess must be comma-separated positive numbers, not {text!r}")
    return values


def add_arguments(p):
    p.add_argument("--configs", type=_names, default=list(CONFIGS), metavar="A,B",
                   help=f"configurations of the search (default all: {', '.join(CONFIGS)})")
    p.add_argument("--shininess", type=_shininess, default=SHININESS, metavar="S,T",
                   help="shininess values (default " + ",".join(f"{s:g}" for s in SHININESS) + ")")
    p.add_argument("--size", type=int, default=SIZE, metavar="N", help=f"search size (default {SIZE}, make verify's)")


def _line(row):
    return (f"| {row['config']} | {row['shininess']:g} | {row['quantity']} | {row['bound']:.2f} | "
            f"{row['found']:.2f} | {row['ratio']:.2f} |")


def run(args) -> int:
    """``gbump bench bounds``: the table (Markdown, rows as they are found) or ``--json``."""
    if not args.json:
        print("| configuration | s | quantity | bound | found | bound / found |")
        print("|---|---|---|---|---|---|", flush=True)
    show = None if args.json else (lambda rows: print("\n".join(map(_line, rows)), flush=True))
    start = time.perf_counter()
    rows = measure(args.configs, args.shininess, args.size, show)
    bad = [r for r in rows if r["found"] > r["bound"] * (1 + 1e-9) or r["ratio"] > TIGHT]
    if args.json:
        print(json.dumps({"size": args.size, "seconds": round(time.perf_counter() - start, 1), "rows": rows,
                          "failing": bad}, indent=1))
    else:
        print(f"\n{len(rows)} rows in {time.perf_counter() - start:.0f} s; "
              + (f"{len(bad)} above their bound or looser than {TIGHT}x" if bad else f"every bound holds within {TIGHT}x"))
    return 1 if bad else 0
