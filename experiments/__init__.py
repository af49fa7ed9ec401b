"""Experiments, benchmarks, figures and the ``iaco-dwa`` command line."""
