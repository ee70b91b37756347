"""Gate-count estimates of the generated RTL, from Yosys, and the Verilog checks."""
