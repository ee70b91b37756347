"""``gbump explore``: the front of gates against error, searched over the engine's configuration."""

from __future__ import annotations


from gbump.model.progress import task

from gbump.common import add_config_option, add_executor_options, config_from_args, parse_size, positive_int

NAME = "explore"
HELP = ("search the engine configurations for the front of gate equivalents, bump storage, error bound "
        "and covered-pixel error (docs/explore.md)")

DEFAULT_SCENES = ("teapot-mexican-hat", "torus-spheres")


def add_arguments(parser):
    add_config_option(parser)
    parser.add_argument("-o", "--out", required=True, metavar="DIR",
                        help="output directory: points.csv, front.json, front_bound.png, front_error.png, index.html")
    parser.add_argument("--budget", type=positive_int, default=64, metavar="N",
                        help="distinct points to evaluate, the presets and the base among them (default 64)")
    parser.add_argument("--scenes", metavar="A,B,...", default=",".join(DEFAULT_SCENES),
                        help=f"built-in scenes or scene files to measure the error on (default {','.join(DEFAULT_SCENES)})")
    parser.add_argument("--size", type=parse_size, default=(256, 256), metavar="WxH",
                        help="frame size of the error measurements (default 256x256)")
    parser.add_argument("--space", metavar="SWEEP",
                        help="search only a gate sweep's [values] around its [base] (a sweep TOML file or "
                             "'paper', 'accuracy'); default: every field of the configuration")
    parser.add_argument("--seed", type=int, default=0, help="seed of the NSGA-II sampler (default 0)")
    parser.add_argument("--resume", action="store_true",
                        help="take points evaluated before (same configuration, scenes, size and tool version) "
                             "from the cache instead of evaluating them again")
    add_executor_options(parser, "local worker processes (default 2)")
    parser.add_argument("--json", action="store_true", help="print front.json")


def run(args) -> int:
    from gbump.model.errors import ConfigError
    from gbump.model.files import output_folder
    from gbump.model.scene.description import load_scene
    from gbump.testbench.executor import Executor
    from gbump.testbench.explore.outputs import write_outputs
    from gbump.testbench.explore.search import explore
    from gbump.testbench.explore.space import full_space, sweep_space
    from gbump.testbench.gates.sweep import load_sweep

    output_folder(args.out)  # a bad folder fails before the search, not after it
    base = config_from_args(args)
    scenes = tuple(n.strip() for n in args.scenes.split(",") if n.strip())
    if not scenes:
        raise ConfigError("--scenes names no scene")
    most_lights = max(len(load_scene(name).bump_lights) for name in scenes)
    space = sweep_space(load_sweep(args.space), base) if args.space else full_space(base, most_lights)
    with Executor(args.jobs, args.scheduler) as executor:
        with task(f"explore ({args.budget} points, {executor.where})", args.budget) as bar:
            result = explore(space, args.budget, scenes, args.size, executor, resume=args.resume, seed=args.seed,
                             progress=bar.advance)
    meta = {"scenes": list(scenes), "size": list(args.size), "budget": args.budget, "space_size": space.size,
            "axes": list(space.axes), "executor": executor.where}
    paths = write_outputs(result, args.out, meta)
    if args.json:
        print(paths["json"].read_text(), end="")
        return 0
    front = [r for r in result.rows if r["on_front"]]
    print(f"{len(result.rows)} points ({result.evaluated} evaluated, {result.cached} cached, {result.method}) "
          f"in {result.seconds:.1f} s; {len(front)} on the front")
    for r in sorted(front, key=lambda r: r["ge"]):
        print(f"  {r['name'] or r['digest']:<16} {r['ge']:>9,.0f} GE  {r['storage_bits_per_texel']:>2} bits/texel  "
              f"bound {r['bound_lsb']:7.2f}  covered mean {r['covered_mean_float']:.3f} max "
              f"{r['covered_max_float']:.2f} LSB  {r['light_slots']} slots")
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0
