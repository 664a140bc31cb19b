"""The private Agg canvas: figures on it are the bytes a plain FigureCanvasAgg gives, its text sizes too."""

import io

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties

from mecanum.analysis import canvas
from mecanum.analysis.canvas import new_figure


def _draw(fig):
    t = np.linspace(0, 10, 500)
    ax = fig.subplots(2, 1)
    for a, f in zip(ax, (np.sin, np.cos)):
        a.plot(t, f(t), label=f.__name__)
        a.set_ylabel("y (m)")
        a.legend()
        a.grid(alpha=0.3)
    ax[1].set_yscale("log")  # mathtext tick labels
    ax[0].set_title("a title; x: 1..9")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def test_figure_bytes_are_those_of_a_plain_agg_canvas():
    plain = Figure(figsize=(6, 5))
    FigureCanvasAgg(plain)
    ours, _ = new_figure(figsize=(6, 5))
    ours.clear()
    first = _draw(ours)
    assert first == _draw(plain)
    again, _ = new_figure(figsize=(6, 5))  # now measured from memory
    again.clear()
    assert _draw(again) == first


@pytest.mark.parametrize("text", ["0.0", "t (s)", "e_phi (deg)", "", "Ω ≈ 1"])
@pytest.mark.parametrize("size,dpi", [(8, 80), (10, 110), (6, 300)])
def test_text_sizes_are_the_agg_renderers(text, size, dpi):
    fig, _ = new_figure(figsize=(2, 2), dpi=dpi)
    ours = fig.canvas.get_renderer()
    assert type(ours) is not RendererAgg and isinstance(ours, RendererAgg)
    plain = RendererAgg(200, 200, dpi)
    prop = FontProperties(size=size)
    for _ in range(2):  # measured, then remembered
        assert ours.get_text_width_height_descent(text, prop, False) == plain.get_text_width_height_descent(
            text, prop, False)
    bold = FontProperties(size=size, weight="bold")  # other properties: another entry
    assert ours.get_text_width_height_descent(text, bold, False) == plain.get_text_width_height_descent(
        text, bold, False)


def test_text_sizes_follow_the_settings_they_depend_on():
    fig, _ = new_figure(figsize=(2, 2), dpi=100)
    ours, plain, prop = fig.canvas.get_renderer(), RendererAgg(200, 200, 100), FontProperties(size=9)
    default = ours.get_text_width_height_descent("Hinted text", prop, False)
    for rc in ({"text.hinting": "none"}, {"font.sans-serif": ["DejaVu Sans Mono"]}):  # the same properties
        with matplotlib.rc_context(rc):
            want = plain.get_text_width_height_descent("Hinted text", prop, False)
            assert want != default
            assert ours.get_text_width_height_descent("Hinted text", prop, False) == want
    assert ours.get_text_width_height_descent("Hinted text", prop, False) == default


def test_the_memo_is_bounded(monkeypatch):
    monkeypatch.setattr(canvas, "_METRICS_MAX", 5)
    fig, _ = new_figure(figsize=(2, 2), dpi=100)
    ours, plain, prop = fig.canvas.get_renderer(), RendererAgg(200, 200, 100), FontProperties(size=9)
    for i in range(40):
        s = f"label {i}"
        assert ours.get_text_width_height_descent(s, prop, False) == plain.get_text_width_height_descent(
            s, prop, False)
        assert len(canvas._SIZES) <= 5


def test_other_formats_and_figures_are_savefigs_own(tmp_path):
    """The tight-box shortcut is for PNGs on the private canvas: an SVG (measured at 72 dpi) and a figure
    on another canvas are exactly what savefig writes."""
    from mecanum.analysis.canvas import save_figure

    with matplotlib.rc_context({"svg.hashsalt": "mecanum", "svg.fonttype": "none"}):
        ours, _ = new_figure(figsize=(6, 5))
        ours.clear()
        _draw(ours)
        ours.suptitle("a long suptitle " * 6)
        save_figure(ours, tmp_path / "ours.svg", bbox_inches="tight", metadata={"Date": None})
        ours.savefig(tmp_path / "theirs.svg", dpi=110, bbox_inches="tight", metadata={"Date": None})
        assert (tmp_path / "ours.svg").read_bytes() == (tmp_path / "theirs.svg").read_bytes()
    bare = Figure(figsize=(3, 2))  # no Agg canvas of its own
    bare.subplots().plot([0, 1], [1, 0])
    save_figure(bare, tmp_path / "bare.png", bbox_inches="tight")
    assert (tmp_path / "bare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mathtext_follows_its_settings():
    """The renderers share a parser per mathtext setting: a formula under another mathtext.default is laid
    out afresh, as a plain canvas does."""
    def png(fig):
        fig.text(0.1, 0.5, r"$\alpha x + \mathrm{d}y$", fontsize=14)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100)
        return buf.getvalue()

    first, _ = new_figure(figsize=(2, 1))
    first.clear()
    default = png(first)
    with matplotlib.rc_context({"mathtext.default": "regular"}):
        ours, _ = new_figure(figsize=(2, 1))
        ours.clear()
        plain = Figure(figsize=(2, 1))
        FigureCanvasAgg(plain)
        want = png(plain)
        assert want != default
        assert png(ours) == want


def test_text_sizes_follow_the_fonts_known():
    """A font added (fontManager.addfont) is measured afresh: the memo's key holds the font file resolved."""
    from matplotlib.font_manager import findfont, fontManager

    path = findfont(FontProperties(family="DejaVu Serif"))
    if "DejaVuSerif" not in path:
        pytest.skip("no DejaVu Serif among matplotlib's fonts")
    kept = list(fontManager.ttflist)
    fig, _ = new_figure(figsize=(2, 2), dpi=100)
    ours, plain, prop = fig.canvas.get_renderer(), RendererAgg(200, 200, 100), FontProperties(family="DejaVu Serif")
    try:
        fontManager.ttflist = [f for f in kept if f.name != "DejaVu Serif"]
        fontManager._findfont_cached.cache_clear()  # (what addfont does; the test removes a font by hand)
        without = ours.get_text_width_height_descent("Wide serif words", prop, False)
        assert without == plain.get_text_width_height_descent("Wide serif words", prop, False)
        fontManager.addfont(path)
        want = plain.get_text_width_height_descent("Wide serif words", prop, False)
        assert want != without
        assert ours.get_text_width_height_descent("Wide serif words", prop, False) == want
    finally:
        fontManager.ttflist = kept
        fontManager._findfont_cached.cache_clear()


def test_a_forked_process_parses_with_its_own_fonts():
    """The shared mathtext parser is per process: its parses hold FreeType fonts whose open file a forked
    child would share with its parent (two processes reading glyphs at once read each other's bytes)."""
    import os

    fig, _ = new_figure(figsize=(2, 2), dpi=100)
    parent = fig.canvas.get_renderer().mathtext_parser
    pid = os.fork()
    if pid == 0:  # the child: a new renderer must not get the parent's parser
        code = 1
        try:
            child, _ = new_figure(figsize=(2, 2), dpi=100)
            code = 0 if child.canvas.get_renderer().mathtext_parser is not parent else 3
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    again, _ = new_figure(figsize=(2, 2), dpi=100)
    assert again.canvas.get_renderer().mathtext_parser is parent  # shared within a process
