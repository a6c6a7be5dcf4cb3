"""Benchmarks: speed is measured here, never in timed tests. `make bench` runs them all."""
