"""Benchmarks: run time against error, throughput, and the peer renderer."""
