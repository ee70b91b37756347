"""The verification taken outside the project: ``$readmemh`` vectors and a self-checking Verilog testbench."""
