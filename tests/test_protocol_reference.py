"""The protocol of docs/rtl.md, driven by its rules alone, in every mode of the RTL.

``gbump.testbench.simulation.reference`` drives ``frag``, ``state`` and
``color`` from three independent processes: bump-state records offered early,
with their first fragment or late; random stalls on both streams; table
reloads by the documented sequence. Every colour must equal the model's, and
the transfers must keep the doc's timing: a state record moves in its
triangle's last fragment's cycle in direct mode and at least one cycle later
in palette mode. A driver that offers a state record only beside its first
fragment must fail, or the check could not tell the rule from that one.
"""

import numpy as np
import pytest

from gbump.hdl.top import FragmentPipeline
from gbump.model.config import EngineConfig
from gbump.model.spec.fragment import fragment_stage_fixed
from gbump.testbench.simulation import pysim
from gbump.testbench.simulation.reference import reference_run

from hdl_testing import SMALL, code_stream, simulate

BOTH = {"half_vector": "interpolated", "light_vector": "interpolated"}

MODES = {
    "palette": SMALL,
    "direct": SMALL.replace(normal_source="direct"),
    "palette-interpolated-half": SMALL.replace(half_vector="interpolated"),
    "direct-interpolated-both": SMALL.replace(normal_source="direct", **BOTH),
    "palette-without-specular": SMALL.replace(specular_unit=False, n_lights=2),
    "direct-without-specular-skip": EngineConfig(n_lights=1, specular_unit=False, normal_source="direct",
                                                 skip_unperturbed=True),
    "palette-specular-only-classic": SMALL.replace(diffuse_unit=False, pipeline_order="texture-blend",
                                                   skip_unperturbed=True, n_lights=3),
    "palette-unit-switch": SMALL.replace(unit_switch=True),
    "direct-unit-switch-interpolated-light": SMALL.replace(unit_switch=True, normal_source="direct",
                                                           light_vector="interpolated", n_lights=2),
}


@pytest.mark.parametrize("seed, name", list(enumerate(sorted(MODES))))
def test_the_reference_driver_gets_every_colour_in_every_mode(seed, name):
    cfg = MODES[name]
    stream = code_stream(cfg, seed=seed, triangles=10, per_triangle=[4, 1, 7, 3, 1, 5, 2, 1, 6, 3],
                         extreme=seed % 2 == 1, tables=3, palettes=2)
    run = reference_run(stream, seed=seed, stall=0.3)
    assert np.array_equal(run.colors, fragment_stage_fixed(stream))
    lag = run.state_cycles - run.frag_cycles[run.end]
    if cfg.normal_source == "direct":
        assert np.all(lag == 0), lag
    else:
        assert np.all(lag >= 1), lag
    assert np.all(np.diff(run.color_cycles) > 0) and run.color_cycles[0] > run.frag_cycles[0]


def _beside_first_driver(stream):
    """A driver that offers a state record only beside its triangle's first fragment."""
    plan, packed = pysim.prepare(stream)
    payloads = pysim._Payloads(packed, plan)
    dut = FragmentPipeline(stream.cfg)
    out = {"colors": [], "deadlock": False}
    limit = 2_000

    async def tables(ctx):
        if stream.cfg.normal_source != "palette":
            return
        for e, entry in enumerate(payloads.palette[0]):
            ctx.set(dut.palette_we, 1)
            ctx.set(dut.palette_addr, e)
            ctx.set(dut.palette_data.as_value(), entry)
            await ctx.tick()
        ctx.set(dut.palette_we, 0)

    async def inputs(ctx):
        await tables(ctx)
        states = iter(payloads.state)
        for payload, first in zip(payloads.frag, payloads.first):
            ctx.set(dut.frag.payload.as_value(), payload)
            ctx.set(dut.frag.valid, 1)
            if first:
                ctx.set(dut.state.payload.as_value(), next(states))
                ctx.set(dut.state.valid, 1)
            for _ in range(limit):
                _, _, ready = await ctx.tick().sample(dut.frag.ready)
                if ready:
                    break
            else:
                out["deadlock"] = True
                return
            ctx.set(dut.frag.valid, 0)
            ctx.set(dut.state.valid, 0)

    async def colours(ctx):
        ctx.set(dut.color.ready, 1)
        for _ in range(limit):
            if len(out["colors"]) == len(payloads.frag):
                break
            _, _, valid, payload = await ctx.tick().sample(dut.color.valid, dut.color.payload.as_value())
            if valid:
                out["colors"].append(payload)

    simulate(dut, inputs, colours, deadline=3 * limit)
    return out["deadlock"], len(out["colors"]), packed.colors_from_ints(out["colors"])


@pytest.mark.parametrize("source", ["palette", "direct"])
def test_a_driver_that_withdraws_the_state_after_the_first_fragment_fails(source):
    cfg = SMALL.replace(specular_unit=False, normal_source=source)
    stream = code_stream(cfg, seed=3, triangles=6, per_triangle=[3, 2, 4, 1, 2, 3], enables=[15] * 6)
    deadlock, count, colors = _beside_first_driver(stream)
    assert deadlock or not np.array_equal(colors, fragment_stage_fixed(stream)[:count])
    # With one fragment a triangle, direct mode takes the state beside that fragment, so there
    # the driver works; in palette mode the fragment reaches the light loop a cycle after its offer.
    single = code_stream(cfg, seed=3, triangles=6, per_triangle=[1] * 6, enables=[15] * 6)
    deadlock, count, colors = _beside_first_driver(single)
    works = not deadlock and np.array_equal(colors, fragment_stage_fixed(single))
    assert works == (source == "direct")
