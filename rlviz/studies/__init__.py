"""Studies and statistics: what the lessons and the reproduction measure over many runs."""
