"""The package's and the benchmark's versions, in a module of their own that imports nothing."""

__version__ = "0.1.0"
"""The package's release (``football-bench --version``)."""

BENCHMARK_VERSION = 0
"""SPEC.md's version: task dynamics, rewards, state distributions and the evaluation protocol."""
