"""The shared drawing helpers of the apps: the blitter, and the whole-frame patch of ipympl's canvas.

``rlviz.apps._canvas._send_whole_frames`` replaces ``get_diff_image`` of the
web canvas and sets private attributes that matplotlib's WebAgg core and
ipympl read (``_png_is_old``, ``_force_full``, ``_last_buff``).  These tests
pin that contract: if ipympl or matplotlib change it, they fail here, before a
lesson shows stale frames in a browser.
"""

import inspect

import ipympl
import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.backends.backend_webagg_core import FigureCanvasWebAggCore
from matplotlib.figure import Figure

from rlviz.apps._canvas import _send_whole_frames
from rlviz.plots.blitting import Blitter


def test_the_versions_the_patch_was_written_for():
    # A new version must be checked against the contract below, then added here.
    assert ipympl.__version__ == "0.10.0"
    assert matplotlib.__version__.startswith("3.11.")


def test_matplotlibs_diff_image_protocol_is_the_one_replaced():
    source = inspect.getsource(FigureCanvasWebAggCore.get_diff_image)
    for name in ("_png_is_old", "_force_full", "_last_buff", "set_image_mode", "get_renderer"):
        assert name in source, name
    assert "_png_is_old" in inspect.getsource(FigureCanvasWebAggCore.draw)
    from matplotlib.backends.backend_webagg_core import FigureManagerWebAgg

    assert "get_diff_image" in inspect.getsource(FigureManagerWebAgg.refresh_all)


def test_ipympl_reads_the_last_frame_back_for_its_static_png():
    from ipympl.backend_nbagg import Canvas

    source = inspect.getsource(Canvas)
    # ipympl keeps _png_is_old as a trait and sends (and saves) the image held in _last_buff
    assert "_png_is_old = Bool()" in source
    assert "self._last_buff.view(dtype=np.uint8)" in inspect.getsource(Canvas.send_binary)
    assert "def get_diff_image" not in source  # matplotlib's protocol, which the patch replaces


def test_a_patched_canvas_sends_whole_opaque_frames():
    fig = Figure(figsize=(2, 1.5), dpi=40)
    canvas = FigureCanvasWebAggCore(fig)
    fig.add_subplot().plot([0, 1], [0, 1])
    _send_whole_frames(canvas)
    FigureCanvasAgg.draw(canvas)  # no manager to send to: render, and mark the image as new
    canvas._png_is_old = True
    png = canvas.get_diff_image()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and canvas._current_image_mode == "full"
    assert canvas.get_diff_image() is None  # nothing new to send
    height, width = canvas._last_buff.shape
    assert (width, height) == (80, 60)


def test_the_blitter_draws_what_a_full_draw_draws():
    fig = Figure(figsize=(3, 2), dpi=50)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    (line,) = ax.plot([0, 1], [0, 1], lw=4)
    ax.legend(["a line"], loc="center")  # painted over the line: must be redrawn over it
    ax.set(xlim=(0, 1), ylim=(0, 1))
    blitter = Blitter(fig, [line])
    line.set_ydata([1, 0])
    blitter.redraw()
    blitted = np.asarray(fig.canvas.buffer_rgba()).copy()
    assert not line.get_animated()
    fig.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(fig.canvas.buffer_rgba()))
    # a new axis range: the background is taken again, and the picture is still right
    ax.set_ylim(-1, 2)
    line.set_ydata([0.5, 0.5])
    blitter.redraw()
    blitted = np.asarray(fig.canvas.buffer_rgba()).copy()
    fig.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(fig.canvas.buffer_rgba()))


def test_the_blitter_without_redrawing_the_legend_would_be_wrong():
    # the counterfactual: only the moving line drawn over the background covers the legend
    fig = Figure(figsize=(3, 2), dpi=50)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    (line,) = ax.plot([0, 1], [0.5, 0.5], lw=6)
    ax.legend(["a line"], loc="center")
    ax.set(xlim=(0, 1), ylim=(0, 1))
    blitter = Blitter(fig, [line])
    blitter.redraw()
    blitter.artists = [line]  # forget what paints over it
    blitter.redraw()
    blitted = np.asarray(fig.canvas.buffer_rgba()).copy()
    fig.canvas.draw()
    assert (blitted != np.asarray(fig.canvas.buffer_rgba())).any()


def test_titles_clear_of_clipped_moving_artists_are_not_redrawn():
    fig = Figure(figsize=(3, 2), dpi=50)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    (line,) = ax.plot([0, 1], [0, 1])
    ax.set_title("a title")
    ax.set_axisbelow(False)  # ticks drawn after the line
    blitter = Blitter(fig, [line])
    blitter.redraw()
    assert ax.title not in blitter.artists and ax.xaxis not in blitter.artists
    assert ax.xaxis.get_major_ticks()[1].tick1line in blitter.artists  # the tick marks, not the labels
    moving_title = Blitter(fig, [line, ax.title])
    moving_title.redraw()
    assert ax.title in moving_title.artists
