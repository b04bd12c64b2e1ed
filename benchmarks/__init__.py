"""rlviz benchmarks: each case is timed against its baseline side by side, in one run."""
