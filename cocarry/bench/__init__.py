"""Benchmarks (timing lives here, never in unit tests)."""
