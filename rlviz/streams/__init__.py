"""Rerun streams: one module per area, and the recording helpers they share.

The helpers (written in :mod:`rlviz.streams._recording`) are imported from here:
:func:`save_recording` writes an ``.rrd`` file, :func:`show_recording` opens the
viewer inline, :func:`read_recording` reads a file back.  Rerun itself loads
only when a recording is made.
"""

from rlviz.streams._recording import (VIEWER_HEIGHT, configure_viewer_assets, new_recording, read_recording,
                                      save_recording, send_series, show_recording)

__all__ = ["VIEWER_HEIGHT", "configure_viewer_assets", "new_recording", "read_recording", "save_recording",
           "send_series", "show_recording"]
