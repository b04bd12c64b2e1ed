"""Rerun streams: one module per area; the shared recording helpers are in _recording."""
