// The driver of a combinational circuit compiled by Verilator: one call
// evaluates it on every input vector of an array, so that Python is not in
// the per-vector loop (gbump.testbench.simulation.verilator.circuit).
//
// circuit_ports.h (written per build) names the top's class and gives the
// uint32 words of its input port `i` and output port `o`.

#include <cstdint>
#include <memory>

#include "verilated.h"
#include "circuit_ports.h"

namespace {

// A port of up to 64 bits is an integer; a wider one is a VlWide of 32-bit words.
template <typename Port>
void load(Port& port, const uint32_t* w) {
    if constexpr (sizeof(Port) <= sizeof(uint64_t)) {
        uint64_t value = w[0];
        if (sizeof(Port) > sizeof(uint32_t)) value |= static_cast<uint64_t>(w[1]) << 32;
        port = static_cast<Port>(value);
    } else {
        for (int k = 0; k < CIRCUIT_IN_WORDS; ++k) port[k] = w[k];
    }
}

template <typename Port>
void store(const Port& port, uint32_t* w) {
    if constexpr (sizeof(Port) <= sizeof(uint64_t)) {
        const uint64_t value = port;
        w[0] = static_cast<uint32_t>(value);
        if (CIRCUIT_OUT_WORDS > 1) w[1] = static_cast<uint32_t>(value >> 32);
    } else {
        for (int k = 0; k < CIRCUIT_OUT_WORDS; ++k) w[k] = port[k];
    }
}

}  // namespace

extern "C" {

// The word counts this library was built for, to be checked against the caller's.
void circuit_layout(uint64_t* words) {
    words[0] = CIRCUIT_IN_WORDS;
    words[1] = CIRCUIT_OUT_WORDS;
}

// out[v] = circuit(in[v]) for v < n; in is n x CIRCUIT_IN_WORDS, out n x CIRCUIT_OUT_WORDS.
void circuit_eval(uint64_t n, const uint32_t* in, uint32_t* out) {
    auto context = std::make_unique<VerilatedContext>();
    auto top = std::make_unique<CIRCUIT_TOP>(context.get());
    for (uint64_t v = 0; v < n; ++v) {
        load(top->i, in + v * CIRCUIT_IN_WORDS);
        top->eval();
        store(top->o, out + v * CIRCUIT_OUT_WORDS);
    }
    top->final();
}

}
