// The Verilator engine's driver: runs a whole fragment stream through the
// generated fragment pipeline in one call, so that Python is not in the
// per-cycle loop.
//
// The per-cycle rules are those of gbump.testbench.simulation.protocol (its module
// docstring) and of the pysim engine's driver, gbump.testbench.simulation.pysim: both
// engines must see the same stalls and report the same cycle counts, so
// every decision here is made in the same order as there.
//
// gbump_ports.h (written per build from ports.json by build.py) names the
// top's class and ports and gives the payload word counts.

#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>

#include "verilated.h"
#include "gbump_ports.h"

namespace {

// The splitmix64 stall hash of gbump.testbench.simulation.stalls, bit for bit.
uint64_t splitmix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

bool stalled(uint64_t seed, uint64_t lane, uint64_t cycle, uint64_t threshold) {
    if (threshold == 0) return false;
    const uint64_t key = (((seed << 8) | lane) << 40) ^ cycle;
    return (splitmix64(key) >> 11) < threshold;
}

const uint64_t INPUT_LANE = 0x1, OUTPUT_LANE = 0x2;

// Payload words in and out of Verilator's port types (little-endian words).
inline void put(CData& port, const uint32_t* w) { port = static_cast<CData>(w[0]); }
inline void put(SData& port, const uint32_t* w) { port = static_cast<SData>(w[0]); }
inline void put(IData& port, const uint32_t* w) { port = w[0]; }
inline void put(QData& port, const uint32_t* w) { port = static_cast<QData>(w[0]) | (static_cast<QData>(w[1]) << 32); }
template <std::size_t N>
inline void put(VlWide<N>& port, const uint32_t* w) { for (std::size_t i = 0; i < N; ++i) port[i] = w[i]; }

inline void get(CData port, uint32_t* w) { w[0] = port; }
inline void get(SData port, uint32_t* w) { w[0] = port; }
inline void get(IData port, uint32_t* w) { w[0] = port; }
inline void get(QData port, uint32_t* w) { w[0] = static_cast<uint32_t>(port); w[1] = static_cast<uint32_t>(port >> 32); }
template <std::size_t N>
inline void get(const VlWide<N>& port, uint32_t* w) { for (std::size_t i = 0; i < N; ++i) w[i] = port[i]; }

}  // namespace

// Verilator 5's scheduler, called without the model's eval() wrapper. eval() runs the
// input-combinational region on every call, then the active and NBA regions, inside
// eval_step()'s per-call locking and message flushing. Each cycle here changes the inputs
// once, evaluates (to sample the handshakes), then raises the clock with the inputs
// unchanged: the rising edge needs only the active and NBA regions, and neither call
// needs the wrapper (the design has no dynamic objects or messages). That halves the
// input-combinational work, which holds the whole next-state logic (every register's
// enable depends on the sink's ready). The entry points are declared weak: a Verilator
// that names them otherwise links all the same and runs through eval().
#define GBUMP_CAT2(a, b) a##b
#define GBUMP_CAT(a, b) GBUMP_CAT2(a, b)
#define GBUMP_ROOT GBUMP_CAT(GBUMP_TOP, ___024root)
#define GBUMP_SCHEDULE(name) GBUMP_CAT(GBUMP_ROOT, ___eval##name)

class GBUMP_ROOT;
void GBUMP_SCHEDULE()(GBUMP_ROOT*) __attribute__((weak));
bool GBUMP_SCHEDULE(_phase__act)(GBUMP_ROOT*) __attribute__((weak));
bool GBUMP_SCHEDULE(_phase__nba)(GBUMP_ROOT*) __attribute__((weak));

namespace {

bool direct_schedule() { return GBUMP_SCHEDULE() && GBUMP_SCHEDULE(_phase__act) && GBUMP_SCHEDULE(_phase__nba); }

// The top's inputs but the clock, as the harness drives them: the one-bit and address ports
// by value, each payload port by the row of the run's arrays it was last given (the harness
// is their only writer, so equal rows are equal payloads).
struct Inputs {
    uint64_t frag_valid = 0, state_valid = 0, color_ready = 0, power_we = 0, power_addr = 0,
             palette_we = 0, palette_addr = 0;
    int64_t frag_row = -1, state_row = -1, power_row = -1, palette_row = -1;

    bool operator==(const Inputs&) const = default;
};

// Drives the top's inputs and evaluates it. While the inputs stay what the last evaluation
// saw, the input-combinational region would compute again what the last edge's NBA region
// left (Verilator replicates each piece of logic into every region whose variables it
// reads), so it is skipped: in a fragment's light cycles only the sink's ready may change.
class Driver {
public:
    explicit Driver(GBUMP_TOP* top) : top_(top) {}

    void frag(const uint32_t* words, int64_t row) {
        top_->GBUMP_FRAG_VALID = 1;
        load(top_->GBUMP_FRAG_PAYLOAD, words, row, FRAG_WORDS, now_.frag_row);
    }
    void state(const uint32_t* words, int64_t row) {
        top_->GBUMP_STATE_VALID = 1;
        load(top_->GBUMP_STATE_PAYLOAD, words, row, STATE_WORDS, now_.state_row);
    }
#if GBUMP_HAS_POWER
    void power(const uint32_t* words, int64_t table, int64_t entry) {
        top_->power_we = 1;
        top_->power_addr = entry;
        load(top_->power_data, words, table * POWER_ENTRIES + entry, POWER_WORDS, now_.power_row);
    }
#endif
#if GBUMP_HAS_PALETTE
    void palette(const uint32_t* words, int64_t palette, int64_t entry) {
        top_->palette_we = 1;
        top_->palette_addr = entry;
        load(top_->palette_data, words, palette * PALETTE_ENTRIES + entry, PALETTE_WORDS, now_.palette_row);
    }
#endif

    // The inputs have changed (or may have): every region, as eval() runs them.
    void evaluate() {
        if (!direct_schedule()) { top_->eval(); return; }
        read_scalars();
        if (!seen_valid_ || !(now_ == seen_)) {
            seen_ = now_;
            seen_valid_ = true;
            GBUMP_SCHEDULE()(top_->rootp);
        } else {
            clock_regions();  // the clock's fall, seen by the edge detector
        }
    }

    // The clock rises, nothing else changes since evaluate().
    void rising_edge() {
        top_->clk = 1;
        if (!direct_schedule()) { top_->eval(); return; }
        clock_regions();
    }

private:
    // A payload port given row `row` of `words` (`row_words` words a row); `last` is the row it
    // holds, so a row it holds already is not copied in again.
    template <typename Port>
    static void load(Port& port, const uint32_t* words, int64_t row, std::size_t row_words, int64_t& last) {
        if (row != last) put(port, words + row * row_words);
        last = row;
    }

    void read_scalars() {
        now_.frag_valid = top_->GBUMP_FRAG_VALID;
        now_.state_valid = top_->GBUMP_STATE_VALID;
        now_.color_ready = top_->GBUMP_COLOR_READY;
#if GBUMP_HAS_POWER
        now_.power_we = top_->power_we;
        now_.power_addr = top_->power_addr;
#endif
#if GBUMP_HAS_PALETTE
        now_.palette_we = top_->palette_we;
        now_.palette_addr = top_->palette_addr;
#endif
    }

    void clock_regions() {
        do { while (GBUMP_SCHEDULE(_phase__act)(top_->rootp)) {} } while (GBUMP_SCHEDULE(_phase__nba)(top_->rootp));
    }

    GBUMP_TOP* top_;
    Inputs now_, seen_;
    bool seen_valid_ = false;
};

}  // namespace

// The order of gbump.testbench.simulation.protocol.COUNTERS.
enum Counter {
    CYCLES, FRAGMENTS_IN, STATES_IN, COLORS_OUT, INPUT_STALL, INPUT_WAIT, OUTPUT_STALL,
    LOAD_WAIT, LOAD_CYCLES, POWER_RELOADS, PALETTE_RELOADS, N_COUNTERS
};

// Return codes of gbump_run (gbump.testbench.simulation.verilator.engine names them).
enum Status { OK = 0, DEADLOCK = 1, EXTRA_COLOR = 2, STATE_PROTOCOL = 3, LAYOUT = 4, CANCELLED = 5 };

// One run's inputs and outputs; the ctypes twin is harness_run.run_type.
struct GbumpRun {
    uint64_t n_frags, n_states, n_loads;
    const uint32_t* frag_words;      // n_frags x FRAG_WORDS
    const uint8_t* first;            // n_frags
    const uint32_t* state_words;     // n_states x STATE_WORDS
    const int64_t* load_at;          // n_loads
    const int64_t* load_power;       // n_loads, -1: keep
    const int64_t* load_palette;     // n_loads, -1: keep
    const uint32_t* power_words;     // tables x POWER_ENTRIES x POWER_WORDS
    const uint32_t* palette_words;   // palettes x PALETTE_ENTRIES x PALETTE_WORDS
    uint64_t stall_seed, input_threshold, output_threshold, watchdog;
    uint32_t* color_words;           // out: n_frags x COLOR_WORDS
    uint64_t counters[N_COUNTERS];   // out
    // Fragments 0..frags_ready-1 of frag_words are packed: Python may pack the rest while the
    // run goes on (gbump_feed raises it; gbump_cancel ends a run that waits). Waiting costs no cycle.
    uint64_t frags_ready, cancelled;
    // Colours 0..colors_done-1 of color_words are written (raised every COLOR_STEP colours), and
    // the run has returned: Python may unpack colours while the run goes on (gbump_wait_colors).
    uint64_t colors_done, finished;
};

namespace {

std::mutex feed_mutex;
std::condition_variable feed_moved;

const uint64_t COLOR_STEP = 4096;

// Set `field` of a run and wake whoever waits on any run.
void publish(uint64_t* field, uint64_t value) {
    {
        std::lock_guard<std::mutex> lock(feed_mutex);
        __atomic_store_n(field, value, __ATOMIC_RELEASE);
    }
    feed_moved.notify_all();
}

// Fragment `row` is packed (after waiting for it), or the run was cancelled (false).
bool packed(GbumpRun* r, uint64_t row) {
    if (row < __atomic_load_n(&r->frags_ready, __ATOMIC_ACQUIRE)) return true;
    std::unique_lock<std::mutex> lock(feed_mutex);
    feed_moved.wait(lock, [&] { return row < __atomic_load_n(&r->frags_ready, __ATOMIC_ACQUIRE) || r->cancelled; });
    return !r->cancelled;
}

// The whole run; gbump_run's status.
int run_stream(GbumpRun* r) {
    auto context = std::make_unique<VerilatedContext>();
    auto top = std::make_unique<GBUMP_TOP>(context.get());
    uint64_t* count = r->counters;
    std::memset(count, 0, sizeof r->counters);

    // Two reset cycles, not counted: registers at their initial values, as in pysim.
    top->clk = 0;
    top->rst = 1;
    for (int i = 0; i < 2; ++i) { top->eval(); top->clk = 1; top->eval(); top->clk = 0; }
    top->rst = 0;
    Driver drive(top.get());

    uint64_t next_frag = 0, next_state = 0, next_load = 0, colors = 0, firsts_offered = 0;
    uint64_t cycle = 0, quiet = 0;
    bool offering = false;
    int64_t entry = -1;  // the table entry being written, -1 when no load runs
    uint64_t load_length = 0;
    while (colors < r->n_frags) {
        bool progress = false;
        top->clk = 0;
        top->GBUMP_FRAG_VALID = 0;
        top->GBUMP_STATE_VALID = 0;
#if GBUMP_HAS_POWER
        top->power_we = 0;
#endif
#if GBUMP_HAS_PALETTE
        top->palette_we = 0;
#endif
        const bool sink_ready = !stalled(r->stall_seed, OUTPUT_LANE, cycle, r->output_threshold);
        top->GBUMP_COLOR_READY = sink_ready;

        // Rule 2: before a load, wait for idle (nothing offered, nothing written yet).
        if (entry < 0 && !offering && next_frag < r->n_frags && next_load < r->n_loads
                && static_cast<uint64_t>(r->load_at[next_load]) == next_frag) {
            drive.evaluate();
            if (top->idle) {
                entry = 0;
                const bool p = r->load_power[next_load] >= 0, q = r->load_palette[next_load] >= 0;
                load_length = 0;
                if (p && POWER_ENTRIES > load_length) load_length = POWER_ENTRIES;
                if (q && PALETTE_ENTRIES > load_length) load_length = PALETTE_ENTRIES;
                count[POWER_RELOADS] += p;
                count[PALETTE_RELOADS] += q;
            } else {
                ++count[LOAD_WAIT];
            }
        } else if (entry < 0 && !offering && next_frag < r->n_frags) {
            // Rule 3: offer the next fragment unless the input pattern withholds it.
            if (stalled(r->stall_seed, INPUT_LANE, cycle, r->input_threshold)) ++count[INPUT_STALL];
            else if (!packed(r, next_frag)) return CANCELLED;
            else { offering = true; firsts_offered += r->first[next_frag]; }
        }
        // Rule 1: one entry of each table being loaded per cycle.
        if (entry >= 0) {
            ++count[LOAD_CYCLES];
#if GBUMP_HAS_POWER
            const int64_t table = r->load_power[next_load];
            if (table >= 0 && entry < POWER_ENTRIES) {
                drive.power(r->power_words, table, entry);
            }
#endif
#if GBUMP_HAS_PALETTE
            const int64_t palette = r->load_palette[next_load];
            if (palette >= 0 && entry < PALETTE_ENTRIES) {
                drive.palette(r->palette_words, palette, entry);
            }
#endif
        }
        if (offering) {
            drive.frag(r->frag_words, next_frag);
        }
        // A triangle's state is offered from its first fragment's offer until taken.
        if (next_state < firsts_offered) {
            if (next_state >= r->n_states) return STATE_PROTOCOL;
            drive.state(r->state_words, next_state);
        }
        drive.evaluate();

        // Sample the handshakes of this cycle, then clock.
        const bool frag_moves = offering && top->GBUMP_FRAG_READY;
        const bool state_moves = top->GBUMP_STATE_VALID && top->GBUMP_STATE_READY;
        const bool color_valid = top->GBUMP_COLOR_VALID;
        if (offering && !frag_moves) ++count[INPUT_WAIT];
        if (color_valid && !sink_ready) ++count[OUTPUT_STALL];
        if (color_valid && sink_ready) {
            if (colors >= r->n_frags) return EXTRA_COLOR;
            get(top->GBUMP_COLOR_PAYLOAD, r->color_words + colors * COLOR_WORDS);
            ++colors;
            if (colors % COLOR_STEP == 0) publish(&r->colors_done, colors);
            progress = true;
        }
        drive.rising_edge();
        ++cycle;
        // A run started before it was checked (head_start.py) is stopped between cycles when told.
        if ((cycle & 0xFFF) == 0 && __atomic_load_n(&r->cancelled, __ATOMIC_RELAXED)) return CANCELLED;

        if (state_moves) { ++next_state; progress = true; }
        if (frag_moves) { ++next_frag; offering = false; progress = true; }
        if (entry >= 0) {
            progress = true;
            if (static_cast<uint64_t>(++entry) == load_length) { entry = -1; ++next_load; }
        }
        quiet = progress ? 0 : quiet + 1;
        if (quiet > r->watchdog) { count[CYCLES] = cycle; return DEADLOCK; }
    }
    count[CYCLES] = cycle;
    count[FRAGMENTS_IN] = next_frag;
    count[STATES_IN] = next_state;
    count[COLORS_OUT] = colors;
    top->final();
    publish(&r->colors_done, colors);
    if (next_frag != r->n_frags) return EXTRA_COLOR;
    return next_state == r->n_states ? OK : STATE_PROTOCOL;
}

}  // namespace

extern "C" {

// The word counts this build was made for, so that Python can check its packing.
void gbump_layout(uint64_t* out) {
    out[0] = STATE_WORDS; out[1] = FRAG_WORDS; out[2] = COLOR_WORDS;
    out[3] = POWER_ENTRIES; out[4] = POWER_WORDS; out[5] = PALETTE_ENTRIES; out[6] = PALETTE_WORDS;
    out[7] = N_COUNTERS;
}

// Whether the clock edges run Verilator's scheduler directly (1) or through eval() (0).
int gbump_direct_schedule() { return direct_schedule(); }

// The stall decisions of cycles 0..n-1 on one lane, so that Python can check them.
void gbump_stalls(uint64_t seed, uint64_t lane, uint64_t threshold, uint64_t n, uint8_t* out) {
    for (uint64_t c = 0; c < n; ++c) out[c] = stalled(seed, lane, c, threshold);
}

// Fragments 0..frags_ready-1 are packed now.
void gbump_feed(GbumpRun* r, uint64_t frags_ready) { publish(&r->frags_ready, frags_ready); }

// No more fragments will be packed: a run waiting for one returns CANCELLED, and so does a
// running one, within 4,096 cycles.
void gbump_cancel(GbumpRun* r) { publish(&r->cancelled, 1); }

// Colours written so far, once they are at least `n` or the run has returned.
uint64_t gbump_wait_colors(GbumpRun* r, uint64_t n) {
    std::unique_lock<std::mutex> lock(feed_mutex);
    feed_moved.wait(lock, [&] { return r->colors_done >= n || r->finished; });
    return r->colors_done;
}

int gbump_run(GbumpRun* r) {
    const int status = run_stream(r);
    publish(&r->finished, 1);
    return status;
}

}  // extern "C"
