"""Figures without pyplot: a :class:`matplotlib.figure.Figure` on its own Agg canvas, written atomically.

A library must not touch its user's matplotlib state: nothing here selects a backend
(``matplotlib.use``), imports :mod:`matplotlib.pyplot` or registers a figure with it, so an
interactive session's backend and open figures are left exactly as they were, and a figure
is freed as soon as it goes out of scope (no ``close`` needed).

The canvas' renderer remembers the size of every plain text it measured for the whole process
(matplotlib's own memo is per renderer, and a figure saved with ``bbox_inches="tight"`` is drawn by
two renderers, each figure by others again): the same words in the same font at the same dpi are
measured once. The size is what the Agg renderer computes, so the figures are the same bytes
(docs/decisions.md#text-metrics).

Two more savings, same bytes (docs/decisions.md#report-figures): the renderers share a mathtext
parser (matplotlib gives each its own, and caches parses per parser), one per setting of the
``mathtext.*`` rcParams (the parser's memo does not look at them), so a tick label such as
``$10^{1}$`` is laid out once, not once per renderer; and :func:`save_figure` finds a PNG's tight box
from the figure's layout (``Figure.get_tightbbox``) without a whole layout-only draw before it.
"""

from __future__ import annotations

import os

__all__ = ["new_figure", "save_figure"]

#: The rcParams a plain text's measured size depends on besides its font properties and the dpi
#: (``RendererAgg.get_text_width_height_descent``: hinting, kerning, the font family lists that
#: resolve a generic family); the key also holds the font file the properties resolve to and the
#: number of fonts known, so a font added (``fontManager.addfont``) is measured afresh.
_TEXT_RC = ("text.hinting", "text.hinting_factor", "text.kerning_factor", "font.serif", "font.sans-serif",
            "font.cursive", "font.fantasy", "font.monospace")
_METRICS_MAX = 4096  # texts remembered (then forgotten all at once)
_SIZES: dict = {}  # (text, font properties, dpi, _TEXT_RC values, fonts): (width, height, descent) in pixels
_PARSERS: dict = {}  # the mathtext.* rcParams' values: the renderers' shared MathTextParser
if hasattr(os, "register_at_fork"):  # one per process: a parser's cached parses hold FreeType fonts whose
    os.register_at_fork(after_in_child=_PARSERS.clear)  # open file (and its offset) a forked child would
    # share with its parent, so two processes reading glyphs at once read each other's bytes ("invalid
    # outline"); matplotlib clears its own font cache in a forked child for the same reason
_CANVAS: list = []  # the canvas class, made on first use (matplotlib is imported then)


def _canvas_class():
    """A FigureCanvasAgg whose renderer measures each plain text once per process (module docstring)."""
    if _CANVAS:
        return _CANVAS[0]
    from matplotlib import rcParams
    from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
    from matplotlib.font_manager import fontManager, findfont
    from matplotlib.mathtext import MathTextParser

    sizes = _SIZES

    def _hashable(v):
        return tuple(v) if isinstance(v, list) else v

    class Renderer(RendererAgg):
        def __init__(self, width, height, dpi):
            super().__init__(width, height, dpi)
            rc = tuple(_hashable(v) for k, v in sorted(rcParams.items()) if k.startswith("mathtext."))
            parser = _PARSERS.get(rc)
            if parser is None:  # what RendererAgg makes for itself; its parses are cached per parser
                parser = _PARSERS[rc] = MathTextParser("path")
            self.mathtext_parser = parser

        def get_text_width_height_descent(self, s, prop, ismath):
            if ismath:  # mathtext and TeX depend on more settings: measured by matplotlib every time
                return super().get_text_width_height_descent(s, prop, ismath)
            rc = (*map(_hashable, map(rcParams.__getitem__, _TEXT_RC)), findfont(prop), len(fontManager.ttflist))
            got = sizes.get((s, prop, self.dpi, rc))
            if got is None:
                if len(sizes) >= _METRICS_MAX:
                    sizes.clear()
                got = sizes[(s, prop.copy(), self.dpi, rc)] = super().get_text_width_height_descent(s, prop, ismath)
            return got

    class Canvas(FigureCanvasAgg):
        _size = None

        def get_renderer(self):  # FigureCanvasAgg.get_renderer with this Renderer
            w, h = self.get_width_height(physical=True)
            if self._size != (w, h, self.figure.dpi):
                self.renderer, self._size = Renderer(w, h, self.figure.dpi), (w, h, self.figure.dpi)
            return self.renderer

    _CANVAS.append(Canvas)
    return Canvas


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize, dpi: float | None = None, **subplots_kw):
    """``(figure, axes)`` like ``pyplot.subplots``, on a private Agg canvas (so it can also be blitted)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    _canvas_class()(fig)
    return fig, fig.subplots(nrows, ncols, **subplots_kw)


def save_figure(fig, path, dpi: float = 110, **savefig_kw) -> None:
    """Write ``fig`` to ``path`` atomically, in the format its suffix names (``.png`` ...).

    For a PNG of a figure on this module's canvas (:func:`new_figure`), ``bbox_inches="tight"`` (with
    no layout engine and no ``bbox_extra_artists``) is the box ``savefig`` would find, taken from
    ``Figure.get_tightbbox`` at the saving ``dpi`` and padded by ``savefig.pad_inches``: it lays the
    figure out as that draw would, without the draw (the same file, one layout fewer). Any other
    format (a vector one measures its text at 72 dpi) or figure is left to ``savefig``."""
    from mecanum.io.files import atomic_writer

    fmt = str(path).rsplit(".", 1)[-1]
    if (fmt.lower() == "png" and savefig_kw.get("bbox_inches") == "tight" and type(fig.canvas) is _canvas_class()
            and isinstance(dpi, (int, float)) and fig.get_layout_engine() is None
            and savefig_kw.get("bbox_extra_artists") is None):
        savefig_kw["bbox_inches"] = _tight_box(fig, dpi, savefig_kw.pop("pad_inches", None))
    with atomic_writer(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=dpi, **savefig_kw)


def _tight_box(fig, dpi: float, pad_inches=None):
    """The padded tight bounding box (inches) of ``fig`` drawn at ``dpi``."""
    import matplotlib

    pad = matplotlib.rcParams["savefig.pad_inches"] if pad_inches in (None, "layout") else pad_inches
    kept = fig.dpi
    fig.dpi = dpi
    try:
        box = fig.get_tightbbox(fig.canvas.get_renderer())
    finally:
        fig.dpi = kept
    return box.padded(pad)
