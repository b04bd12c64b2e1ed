"""Shared test configuration: a headless matplotlib and deterministic hypothesis."""

import os

import matplotlib

matplotlib.use("Agg")

from hypothesis import settings  # noqa: E402

# Derandomised property tests: the same examples on every run and every machine,
# so that CI is reproducible; deadline off because the machine is shared and noisy.
settings.register_profile("rlviz", derandomize=True, deadline=None, max_examples=100)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "rlviz"))
