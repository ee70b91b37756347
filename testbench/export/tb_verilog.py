"""The self-checking Verilog-2005 testbench ``tb.v`` of an exported vector folder.

``tb.v`` reads the folder's ``$readmemh`` files, drives the generated
``gbump_fragment_pipeline`` by the protocol of ``docs/rtl.md`` and compares
every colour with the model's. It makes the per-cycle decisions of the
project's engines in the same order (``gbump.testbench.simulation.protocol``:
table loads while ``idle``, a state record from its first fragment's offer
until taken, the seeded splitmix64 stall hash of
``gbump.testbench.simulation.stalls`` on ``frag.valid`` and ``color.ready``),
so its cycle count and counters equal the pysim and Verilator engines'. It
ends with ``$finish`` after one line ``PASS: ...`` or ``FAIL: ...`` (the first
mismatching fragment's index, pixel, expected and got colour, and the number
of mismatches; or the protocol fault), then ``COUNTERS name=value ...``. A
watchdog fails the run when no port moves for ``WATCHDOG`` cycles.
"""

from __future__ import annotations

from dataclasses import dataclass

from gbump.testbench.simulation.protocol import COUNTERS, WATCHDOG_CYCLES
from gbump.testbench.simulation.stalls import INPUT_LANE, OUTPUT_LANE, StallPattern

__all__ = ["VectorSizes", "testbench_text", "LOAD_KEEP"]

# A load record's table field when that table keeps its contents.
LOAD_KEEP = 0xFFFF


@dataclass(frozen=True)
class VectorSizes:
    """What ``tb.v`` is generated for: record counts, payload widths, table shapes, colour fields."""

    module: str
    fragments: int
    states: int
    loads: int
    frag_width: int
    end_bit: int
    state_width: int
    color_width: int
    color_fields: tuple  # (offset, width) of r, g, b
    power_tables: int = 0
    power_entries: int = 0
    power_addr_width: int = 0
    power_width: int = 0
    palettes: int = 0
    palette_entries: int = 0
    palette_addr_width: int = 0
    palette_width: int = 0


def _memory(name, width, depth, file, read: bool) -> tuple[list, list]:
    lines = [f"    reg [{width - 1}:0] {name} [0:{max(depth, 1) - 1}];"]
    return lines, ([f'        $readmemh("{file}", {name});'] if read else [])


def testbench_text(sizes: VectorSizes, stalls: StallPattern, source: str) -> str:
    """The text of ``tb.v``; ``source`` names what the vectors came from (one comment line)."""
    s = sizes
    power, palette = s.power_entries > 0, s.palette_entries > 0
    decls, reads = [], []
    for args in (("frag_mem", s.frag_width, s.fragments, "frag.hex", True),
                 ("state_mem", s.state_width, s.states, "state.hex", True),
                 ("load_mem", 64, s.loads, "loads.hex", s.loads > 0),
                 ("power_mem", max(s.power_width, 1), s.power_tables * s.power_entries, "power.hex", power),
                 ("palette_mem", max(s.palette_width, 1), s.palettes * s.palette_entries, "palette.hex", palette),
                 ("expected_mem", s.color_width, s.fragments, "expected.hex", True),
                 ("pixel_mem", 32, s.fragments, "pixel.hex", True)):
        d, r = _memory(*args)
        decls += d
        reads += r
    (ro, rw), (go, gw), (bo, bw) = s.color_fields

    def rgb(value):
        return f"{value}[{ro + rw - 1}:{ro}], {value}[{go + gw - 1}:{go}], {value}[{bo + bw - 1}:{bo}]"

    ports = [".clk(clk)", ".rst(rst)",
             ".state__valid(state_valid)", ".state__ready(state_ready)", ".state__payload(state_payload)",
             ".frag__valid(frag_valid)", ".frag__ready(frag_ready)", ".frag__payload(frag_payload)",
             ".color__valid(color_valid)", ".color__ready(color_ready)", ".color__payload(color_payload)",
             ".idle(idle)"]
    table_regs = []
    if power:
        ports += [".power_we(power_we)", ".power_addr(power_addr)", ".power_data(power_data)"]
        table_regs += ["    reg power_we = 1'b0;", f"    reg [{s.power_addr_width - 1}:0] power_addr = 0;",
                       f"    reg [{s.power_width - 1}:0] power_data = 0;"]
    if palette:
        ports += [".palette_we(palette_we)", ".palette_addr(palette_addr)", ".palette_data(palette_data)"]
        table_regs += ["    reg palette_we = 1'b0;", f"    reg [{s.palette_addr_width - 1}:0] palette_addr = 0;",
                       f"    reg [{s.palette_width - 1}:0] palette_data = 0;"]
    writes_off = (["power_we = 1'b0;"] if power else []) + (["palette_we = 1'b0;"] if palette else [])
    write_power = f"""
                if (load_p && entry < {s.power_entries}) begin
                    power_we = 1'b1;
                    power_addr = entry;
                    power_data = power_mem[load_mem[next_load][47:32] * {s.power_entries} + entry];
                end""" if power else ""
    write_palette = f"""
                if (load_q && entry < {s.palette_entries}) begin
                    palette_we = 1'b1;
                    palette_addr = entry;
                    palette_data = palette_mem[load_mem[next_load][63:48] * {s.palette_entries} + entry];
                end""" if palette else ""
    counters = " ".join(f"{name}=%0d" for name in COUNTERS)
    counter_values = ", ".join(f"c_{name}" for name in COUNTERS)
    nl = "\n"
    return f"""// tb.v: self-checking testbench of {s.module} (Verilog-2005), written by `gbump vectors`.
// Vectors: {source}.
// Drives the protocol of docs/rtl.md with the project's engines' per-cycle rules (same cycle count),
// compares every colour with the model's, prints PASS or FAIL, then COUNTERS, and calls $finish.
module tb;
    localparam N_FRAGS = {s.fragments};
    localparam N_STATES = {s.states};
    localparam N_LOADS = {s.loads};
    localparam END_BIT = {s.end_bit};
    parameter [63:0] STALL_SEED = 64'd{stalls.seed & ((1 << 64) - 1)};
    parameter [63:0] INPUT_THRESHOLD = 64'd{stalls.input_threshold};
    parameter [63:0] OUTPUT_THRESHOLD = 64'd{stalls.output_threshold};
    parameter integer WATCHDOG = {WATCHDOG_CYCLES};

    reg clk = 1'b0;
    reg rst = 1'b1;
    reg frag_valid = 1'b0;
    reg [{s.frag_width - 1}:0] frag_payload = 0;
    wire frag_ready;
    reg state_valid = 1'b0;
    reg [{s.state_width - 1}:0] state_payload = 0;
    wire state_ready;
    wire color_valid;
    wire [{s.color_width - 1}:0] color_payload;
    reg color_ready = 1'b0;
    wire idle;
{nl.join(table_regs)}

    {s.module} dut (
        {(','+nl+'        ').join(ports)}
    );

{nl.join(decls)}

    // The splitmix64 stall hash of gbump.testbench.simulation.stalls, bit for bit.
    function [63:0] splitmix64;
        input [63:0] x;
        reg [63:0] z;
        begin
            z = x + 64'h9E3779B97F4A7C15;
            z = (z ^ (z >> 30)) * 64'hBF58476D1CE4E5B9;
            z = (z ^ (z >> 27)) * 64'h94D049BB133111EB;
            splitmix64 = z ^ (z >> 31);
        end
    endfunction

    function stalled;
        input [63:0] lane;
        input [63:0] at;
        input [63:0] threshold;
        begin
            stalled = threshold != 0 && (splitmix64((((STALL_SEED << 8) | lane) << 40) ^ at) >> 11) < threshold;
        end
    endfunction

    integer next_frag, next_state, next_load, colors, firsts_offered, quiet, entry, load_length;
    integer mismatches, first_bad, drain;
    integer {", ".join(f"c_{name}" for name in COUNTERS)};
    reg [63:0] cycle;
    reg offering, sink_ready, frag_moves, state_moves, state_offered, progress, load_p, load_q, extra;
    reg [{s.color_width - 1}:0] first_got;

    task cycle_edge;
        begin
            #1 clk = 1'b1;
            #5 clk = 1'b0;
        end
    endtask

    initial begin
{nl.join(reads)}
        next_frag = 0; next_state = 0; next_load = 0; colors = 0; firsts_offered = 0;
        quiet = 0; entry = -1; load_length = 0; mismatches = 0; first_bad = -1; extra = 1'b0;
        cycle = 0; offering = 1'b0; load_p = 1'b0; load_q = 1'b0; first_got = 0;
        {" ".join(f"c_{name} = 0;" for name in COUNTERS)}
        // Two reset cycles, not counted.
        repeat (2) begin
            #4 cycle_edge;
        end
        rst = 1'b0;
        while (colors < N_FRAGS) begin
            progress = 1'b0;
            frag_valid = 1'b0;
            state_valid = 1'b0;
            {" ".join(writes_off)}
            sink_ready = !stalled({OUTPUT_LANE}, cycle, OUTPUT_THRESHOLD);
            color_ready = sink_ready;
            if (entry < 0 && !offering && next_frag < N_FRAGS && next_load < N_LOADS
                    && load_mem[next_load][31:0] == next_frag) begin
                // Rule 2: before a load, wait for idle.
                if (idle) begin
                    entry = 0;
                    load_p = load_mem[next_load][47:32] != 16'h{LOAD_KEEP:04x};
                    load_q = load_mem[next_load][63:48] != 16'h{LOAD_KEEP:04x};
                    load_length = 0;
                    if (load_p && {s.power_entries} > load_length) load_length = {s.power_entries};
                    if (load_q && {s.palette_entries} > load_length) load_length = {s.palette_entries};
                    c_power_reloads = c_power_reloads + load_p;
                    c_palette_reloads = c_palette_reloads + load_q;
                end else begin
                    c_load_wait_cycles = c_load_wait_cycles + 1;
                end
            end else if (entry < 0 && !offering && next_frag < N_FRAGS) begin
                // Rule 3: offer the next fragment unless the input pattern withholds it.
                if (stalled({INPUT_LANE}, cycle, INPUT_THRESHOLD)) begin
                    c_input_stall_cycles = c_input_stall_cycles + 1;
                end else begin
                    offering = 1'b1;
                    // The fragment after one that ends its triangle starts the next.
                    firsts_offered = firsts_offered + (next_frag == 0 || frag_mem[next_frag - 1][END_BIT]);
                end
            end
            if (entry >= 0) begin
                // Rule 1: one entry of each table being loaded per cycle.
                c_load_cycles = c_load_cycles + 1;{write_power}{write_palette}
            end
            if (offering) begin
                frag_valid = 1'b1;
                frag_payload = frag_mem[next_frag];
            end
            // A triangle's state is offered from its first fragment's offer until taken.
            state_offered = next_state < firsts_offered;
            if (state_offered) begin
                state_valid = 1'b1;
                state_payload = state_mem[next_state];
            end
            #4;
            frag_moves = offering && frag_ready;
            state_moves = state_offered && state_ready;
            if (offering && !frag_moves) c_input_wait_cycles = c_input_wait_cycles + 1;
            if (color_valid && !sink_ready) c_output_stall_cycles = c_output_stall_cycles + 1;
            if (color_valid && sink_ready) begin
                if (color_payload !== expected_mem[colors]) begin
                    if (mismatches == 0) begin
                        first_bad = colors;
                        first_got = color_payload;
                    end
                    mismatches = mismatches + 1;
                end
                colors = colors + 1;
                progress = 1'b1;
            end
            cycle_edge;
            cycle = cycle + 1;
            if (state_moves) begin
                next_state = next_state + 1;
                progress = 1'b1;
            end
            if (frag_moves) begin
                next_frag = next_frag + 1;
                offering = 1'b0;
                progress = 1'b1;
            end
            if (entry >= 0) begin
                progress = 1'b1;
                entry = entry + 1;
                if (entry == load_length) begin
                    entry = -1;
                    next_load = next_load + 1;
                end
            end
            quiet = progress ? 0 : quiet + 1;
            if (quiet > WATCHDOG) begin
                $display("FAIL: deadlock: no port moved for %0d cycles (cycle %0d; %0d of %0d fragments in, %0d colours out)",
                         WATCHDOG, cycle, next_frag, N_FRAGS, colors);
                $finish;
            end
        end
        c_cycles = cycle;
        c_fragments_in = next_frag;
        c_states_in = next_state;
        c_colors_out = colors;
        // After the last colour the pipeline must fall idle with no colour left over.
        frag_valid = 1'b0;
        state_valid = 1'b0;
        color_ready = 1'b1;
        for (drain = 0; drain < 4; drain = drain + 1) begin
            #4 if (color_valid) extra = 1'b1;
            cycle_edge;
        end
        if (mismatches != 0)
            $display("FAIL: fragment %0d, pixel (%0d, %0d): expected (%0d, %0d, %0d), got (%0d, %0d, %0d); %0d of %0d colours differ",
                     first_bad, pixel_mem[first_bad][15:0], pixel_mem[first_bad][31:16],
                     {rgb("expected_mem[first_bad]")}, {rgb("first_got")}, mismatches, N_FRAGS);
        else if (next_frag != N_FRAGS || extra)
            $display("FAIL: protocol: the RTL sent more colours than it was sent fragments");
        else if (next_state != N_STATES)
            $display("FAIL: protocol: the RTL took %0d bump states, not %0d", next_state, N_STATES);
        else if (!idle)
            $display("FAIL: protocol: the RTL is not idle after its last colour");
        else
            $display("PASS: %0d fragments, every colour equal to the model's; %0d bump states, %0d table loads, %0d cycles",
                     N_FRAGS, N_STATES, N_LOADS, cycle);
        $display("COUNTERS {counters}", {counter_values});
        $finish;
    end
endmodule
"""
