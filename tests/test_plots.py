"""The figure helpers that put the thesis' statements beside our values."""
import matplotlib

matplotlib.use("Agg")

from granlammps.plots import THESIS_STYLE, new_figure, thesis_points, thesis_value  # noqa: E402


def test_thesis_value_draws_a_labelled_line_at_the_value_and_its_band():
    fig, (ax,) = new_figure()
    line = thesis_value(ax, 0.68, "A = 0.68 (Nesterenko)", band=0.02)
    assert line.get_label() == "thesis: A = 0.68 (Nesterenko)"
    assert list(line.get_ydata()) == [0.68, 0.68] and line.get_linestyle() == THESIS_STYLE["ls"]
    (band,) = ax.patches
    assert band.get_extents().height > 0  # the shaded band is drawn
    vline = thesis_value(ax, 5.0, "width 5 D", axis="x")
    assert list(vline.get_xdata()) == [5.0, 5.0]


def test_thesis_points_are_open_markers_labelled_as_the_thesis():
    fig, (ax,) = new_figure()
    pts = thesis_points(ax, [0.1, 0.5], [0.2, 0.9], "Fig. 2.5")
    assert pts.get_label() == "thesis: Fig. 2.5" and pts.get_marker() == "D" and pts.get_markerfacecolor() == "none"
    assert list(pts.get_xdata()) == [0.1, 0.5]
