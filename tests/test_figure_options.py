"""Issue 23, item 5: figures to publish.

Every computed point is drawn (markers thinned only when a case asks, and then a line joins
every point; a value that could not be computed is said in the legend); every command that
draws takes ``--xscale --yscale --xlim --ylim`` (and ``--markevery`` where it draws markers),
as does a case file's ``[figure]``; one colour means one model in every figure; the shipped
figures' layout defects stay fixed (the signed-log band, legends inside the figure, the
upright colourbar symbol, the 3-D panel filling its figure, no title on a slide).

The figures a command writes are caught as drawn (``figures.draw`` wrapped), so the tests
count what the command itself plotted.
"""

from __future__ import annotations

import tomllib

import matplotlib
import matplotlib.style
import numpy as np
import pandas as pd
import pytest

from tests.conftest import REPO, invoke, refused
from twosphere_cli import cases, figures, runs
from twosphere_cli.solvers import Status

matplotlib.use("Agg")

#: One small run of every command (and mode) that draws: (arguments, draws markers).
DRAWING = {
    "sweep-R": (["sweep-R", "--xi", "0.5", "--delta", "3.5", "--eps", "2", "--R",
                 "0.1:10:5:log", "--method", "exact", "--method", "first-harmonic"], False),
    "sweep-over": (["sweep", "--over", "eps", "--xi", "0.625", "--delta", "3.5", "--eps",
                    "0.25:1.5:4", "--sigma-a", "8", "--sigma-b", "8"], True),
    "optimize": (["optimize", "--delta", "3:4:3"], True),
    "expand": (["expand", "--xi", "0.5", "--delta", "3.5", "--R", "2", "--eps", "0.1:1.5:7"],
               True),
    "power": (["power", "--R-a", "0.1:10:3:log", "--S-a", "0.5:2:3"], False),
    "relaxation": (["relaxation"], False),
    "navier-stokes": (["navier-stokes", "--R", "0.1:100:20:log"], True),
}


@pytest.fixture
def drawn(monkeypatch):
    """The figures the command under test draws, in order (not closed: the test closes)."""
    caught = []
    draw, close = figures.draw, figures.close

    def recording(spec, table):
        figure = draw(spec, table)
        caught.append((spec, figure))
        return figure

    monkeypatch.setattr(figures, "draw", recording)
    monkeypatch.setattr(figures, "close", lambda figure: None)
    yield caught
    for _, figure in caught:
        close(figure)


def points_drawn(line) -> int:
    """How many of a line's points are drawn: every finite point a line passes through, or
    the finite points that carry a marker on a line of markers only."""
    x = np.asarray(line.get_xdata(), dtype=float)
    y = np.asarray(line.get_ydata(), dtype=float)
    finite = np.isfinite(x) & np.isfinite(y)
    if line.get_linestyle() not in ("None", "none", "", " "):
        return int(finite.sum())
    every = line.get_markevery()
    marked = np.zeros(len(x), dtype=bool)
    marked[::every if isinstance(every, int) and every > 1 else 1] = True
    assert every is None or isinstance(every, int), every  # no thinning by distance
    return int((finite & marked).sum())


def model_lines(axes):
    """The labelled lines of ``axes``, by label."""
    return {line.get_label(): line for line in axes.get_lines()
            if not line.get_label().startswith("_")}


# ----------------------------------------------------------------------------- every point
def test_an_exact_optimize_of_40_delta_draws_40_points_per_model(tmp_path, drawn):
    """The issue's check: ``optimize --delta 2.5:10:40 --method exact`` drew 19 points of
    its 40 (circles thinned to ~22 along the diagonal, the last at delta = 9.6)."""
    result = invoke("optimize", "--delta", "2.5:10:40", "--method", "exact", "--model",
                    "oseen-dipole", "--model", "oseen-star", "--out", tmp_path, "-q",
                    "--format", "csv")
    assert result.exit_code == 0, result.output
    table = pd.read_csv(tmp_path / "optimize-xi.csv")
    assert table.groupby("model").size().to_dict() == {"oseen-dipole": 40, "oseen-star": 40}
    assert [spec.y for spec, _ in drawn] == ["xi_x", "R_xx", "V_xx"]
    for spec, figure in drawn:
        lines = model_lines(figure.axes[0])
        for model in ("Oseen-Dipole", "Oseen*"):
            line = lines[f"{model} (ours)"]
            assert points_drawn(line) == 40, (spec.y, model)
            assert max(line.get_xdata()) == 10.0  # to the end of the range
        rows = table[table["model"] == "oseen-star"].sort_values("delta")
        np.testing.assert_allclose(lines["Oseen* (ours)"].get_ydata(), rows[spec.y])


def test_markers_are_thinned_only_when_asked_and_a_line_then_joins_every_point(tmp_path,
                                                                               drawn):
    result = invoke("optimize", "--delta", "3:6:10", "--method", "exact", "--markevery", "3",
                    "--out", tmp_path, "-q")
    assert result.exit_code == 0, result.output
    line = model_lines(drawn[0][1].axes[0])["Oseen-Dipole (ours)"]
    assert line.get_markevery() == 3 and line.get_marker() == "o"
    assert line.get_linestyle() == "-" and points_drawn(line) == 10
    written = tomllib.loads((tmp_path / "optimize-xi.case.toml").read_text().split("\n", 1)[1])
    assert written["figure"]["markevery"] == 3  # the written case draws the same


def test_a_value_not_computed_is_said_in_the_legend():
    """A NaN (its row's note says why) leaves a gap on its curve, and the legend counts it;
    a value <= 0 on a log axis too (matplotlib would drop it silently)."""
    table = pd.DataFrame({"delta": [3.0, 4.0, 5.0, 6.0], "xi_x": [0.5, np.nan, 0.6, -0.1],
                          "model": "m", "status": [0, int(Status.NOT_CONVERGED), 0, 0]})
    spec = figures.LineFigure(suffix="", x="delta", y="xi_x", yscale="log", curves=[
        figures.Curve({"model": "m"}, "m", style=figures.OURS)])
    with figures.styled("paper"):
        figure = figures.draw(spec, table)
        try:
            labels = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
        finally:
            figures.close(figure)
    assert "1 point not computed (note in the CSV)" in labels
    assert any(label.startswith("1 point $\\leq 0$, not on the log axis") for label in labels)


def test_a_trusted_point_with_no_neighbour_on_its_line_is_a_dot():
    """A line needs two points: one trusted point between untrusted (or missing) ones would
    be on no line (extension-reversal's first-harmonic R_rev at eps = 0.1)."""
    table = pd.DataFrame({"eps": [0.1, 0.2, 0.3, 0.4], "R_rev": [77.9, 77.91, np.nan, 77.93],
                          "status": [0, int(Status.OUTSIDE_MODEL_RANGE), 0, 0]})
    spec = figures.LineFigure(suffix="", x="eps", y="R_rev", curves=[
        figures.Curve({}, "first harmonics")])
    with figures.styled("paper"):
        figure = figures.draw(spec, table)
        try:
            dots = [line for line in figure.axes[0].get_lines() if line.get_marker() == "."]
        finally:
            figures.close(figure)
    (dot,) = dots  # 0.1 beside an untrusted point, 0.4 beside a missing one
    assert dot.get_xdata().tolist() == [0.1, 0.4] and dot.get_color() == "black"


def test_status_names_are_read_as_flags():
    """A table whose status holds flag names (as a CSV read back does) marks the same points
    untrusted as one of integers."""
    names = pd.DataFrame({"R": [1.0, 2.0, 3.0, 4.0, 5.0], "V": [1.0, 2.0, 3.0, 4.0, 5.0],
                          "status": ["OK", "NOT_CONVERGED|AT_EDGE", "", None, "NO_REVERSAL"]})
    codes = names.assign(status=[0, int(Status.NOT_CONVERGED | Status.AT_EDGE), 0, 0,
                                 int(Status.NO_REVERSAL)])
    curve = figures.Curve({}, "V")
    from_names = figures._curve_data(names, curve, "R", "V")
    from_codes = figures._curve_data(codes, curve, "R", "V")
    assert from_names["trusted"].tolist() == [True, False, True, True, True]
    assert from_names["trusted"].tolist() == from_codes["trusted"].tolist()


# ----------------------------------------------------------------------------- axis options
@pytest.mark.parametrize("name", DRAWING)
def test_every_command_that_draws_takes_the_axis_options(name, tmp_path, drawn):
    args, markers = DRAWING[name]
    log_x = name in ("sweep-R", "power", "relaxation", "navier-stokes")
    xlim = ("0.2", "5") if log_x else ("0.2", "4")
    options = ["--xscale", "log", "--yscale", "symlog", "--xlim", ",".join(xlim),
               "--ylim", "-1,1"] + (["--markevery", "2"] if markers else [])
    result = invoke(*args, *options, "--out", tmp_path, "-q")
    assert result.exit_code == 0, result.output
    assert drawn
    for spec, figure in drawn:
        plotted = [a for a in figure.axes if a.get_label() != "<colorbar>"][0]
        if isinstance(spec, figures.SurfaceFigure) and spec.kind == "surface3d":
            np.testing.assert_allclose(plotted.get_xlim(), np.log10([0.2, 5]))
            continue
        np.testing.assert_allclose(plotted.get_xlim(), [float(v) for v in xlim])
        np.testing.assert_allclose(plotted.get_ylim(), [-1, 1])
        assert plotted.get_xscale() == "log"
        assert plotted.get_yscale() == "function"  # the signed log


def test_the_axis_options_in_a_case_file(tmp_path, drawn):
    case = tmp_path / "case.toml"
    case.write_text('command = "optimize-xi"\n[swimmer]\ndelta = [3.0, 3.5, 4.0]\n'
                    '[figure]\nquantity = "V_xx"\nyscale = "log"\nylim = [1e-3, 1e-1]\n'
                    'xlim = [2.5, 4.5]\n')
    result = invoke("optimize", case, "--out", tmp_path / "o", "-q")
    assert result.exit_code == 0, result.output
    (spec, figure), = drawn
    axes = figure.axes[0]
    assert axes.get_yscale() == "log"
    np.testing.assert_allclose(axes.get_ylim(), [1e-3, 1e-1])
    np.testing.assert_allclose(axes.get_xlim(), [2.5, 4.5])
    # a flag overrides the file; the figure seen stays in the fixture's list (it closes it)
    seen = len(drawn)
    result = invoke("optimize", case, "--ylim", "0,0.1", "--yscale", "linear", "--out",
                    tmp_path / "p", "-q")
    assert result.exit_code == 0, result.output
    (_, overridden), = drawn[seen:]
    np.testing.assert_allclose(overridden.axes[0].get_ylim(), [0, 0.1])


@pytest.mark.parametrize("args, needles", [
    (["--xlim", "1"], ["--xlim", "'1' is not two numbers LOW,HIGH"]),
    (["--ylim", "a,b"], ["--ylim", "not two numbers"]),
    (["--xlim", "4,3"], ["--xlim = 4,3 is empty or reversed"]),
    (["--ylim", "0,inf"], ["--ylim[1] = inf must be finite"]),
    (["--xscale", "logarithmic"], ["--xscale", "'linear', 'log', 'symlog'"]),
    (["--markevery", "0"], ["--markevery", "x>=1"]),
    (["--xscale", "log", "--xlim", "0,5"], ["--xlim (figure.xlim) = 0,5: the x axis is log"]),
    (["--no-figure", "--ylim", "0,1"], ["--ylim does not apply with --no-figure"]),
])
def test_bad_axis_options_exit_2_in_one_line(args, needles, tmp_path):
    refused(invoke("optimize", "--delta", "3:4:3", *args, "--out", tmp_path), *needles)
    assert not (tmp_path / "optimize-xi.csv").exists()


def test_a_log_axis_by_default_refuses_limits_at_or_below_zero_before_computing(tmp_path):
    refused(invoke("sweep-R", "--xi", "0.5", "--delta", "3.5", "--eps", "2", "--R",
                   "0.1:10:5:log", "--xlim", "0,10", "--out", tmp_path),
            "the x axis is log here")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("document, needle", [
    ('[figure]\nxlim = [1]\n', "figure.xlim = [1] must be two numbers"),
    ('[figure]\nylim = [2, "x"]\n', "figure.ylim[1] = 'x' is not a number"),
    ('[figure]\nyscale = "lin"\n', "figure.yscale = 'lin' is not allowed"),
    ('[figure]\nmarkevery = 1.5\n', "figure.markevery = 1.5 must be a whole number"),
])
def test_bad_axis_keys_in_a_case_file_exit_2(document, needle, tmp_path):
    case = tmp_path / "case.toml"
    case.write_text('command = "optimize-xi"\n[swimmer]\ndelta = [3.0, 4.0]\n' + document)
    refused(invoke("optimize", case, "--out", tmp_path / "o"), needle)


def test_markevery_is_refused_where_no_curve_has_markers(tmp_path):
    refused(invoke("power", "--R-a", "0.1,1", "--S-a", "1,2", "--markevery", "2"),
            "--markevery")
    case = tmp_path / "case.toml"
    case.write_text('command = "relaxation"\n[figure]\nmarkevery = 2\n')
    refused(invoke("relaxation", case), "figure.markevery does not apply",
            "no curve of markers")


def test_axis_options_are_one_decorator_on_every_command_that_draws():
    from twosphere_cli import cli
    axis_keys = [("figure", key) for key in ("xscale", "yscale", "xlim", "ylim", "markevery")]
    flags = {cases.FLAG_NAMES[key] for key in axis_keys}
    for name, spec in cases.COMMANDS.items():
        options = {opt for param in cli.main.commands[name].params for opt in param.opts}
        draws = ("output", "figure") in spec.uses()
        assert ({"--xscale", "--yscale", "--xlim", "--ylim"} <= options) == draws, name
        assert not draws or (flags - {"--markevery"}) <= options


# ----------------------------------------------------------------------------- colours
def _shipped_specs(name: str):
    path = REPO / "cases" / f"{name}.toml"
    case = cases.resolve(tomllib.loads(path.read_text())["command"], path)
    return case, runs.RECIPES[case.command].present(case, pd.read_csv(
        REPO / "outputs" / f"{name}.csv")).figures


SHIPPED_LINE_FIGURES = [p.stem for p in sorted((REPO / "cases").glob("*.toml"))
                        if p.stem not in ("table1", "fig13", "navier-stokes-optimum")]


@pytest.mark.parametrize("name", SHIPPED_LINE_FIGURES)
def test_one_colour_per_model_in_every_figure(name):
    """A curve of a model is drawn in that model's colour, in every figure; a curve of no
    model (a law, a reference function) in none of the models' colours."""
    case, specs = _shipped_specs(name)
    model_colours = {figures.model_color(m) for m in (*figures.MODEL_COLORS, *case.model_names)}
    for spec in specs:
        for curve in spec.curves:
            model = curve.where.get("model") or (
                case.model_names[0] if case.command == "expand" else None)
            if model is not None:
                assert curve.color == figures.model_color(model), (name, curve.label)
            elif case.model_names:  # Fig. 1 draws no model: its black is no model's
                assert curve.color not in model_colours, (name, curve.label, curve.color)


def test_the_colours_of_models_and_swimmers_are_distinct():
    known = set(figures.MODEL_COLORS.values())
    assert len(known) == len(figures.MODEL_COLORS)
    assert not known & set(figures.SWIMMER_COLORS) and figures.NEUTRAL_COLOR not in known
    assert figures.model_color("a-plugin-model") == figures.model_color("a-plugin-model")
    assert figures.model_color("a-plugin-model") not in known
    assert len(set(figures.SWIMMER_COLORS)) >= runs.MOST_SWIMMERS_DRAWN


# ----------------------------------------------------------------------------- signed log
def test_signed_log_is_continuous_increasing_and_inverted():
    forward, inverse = figures.signed_log_functions(1e-5, 1e-3)
    y = np.r_[-np.geomspace(1, 1e-7, 200), 0.0, np.geomspace(1e-8, 1, 200)]
    t = forward(y)
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(inverse(t), y, rtol=1e-12, atol=1e-20)
    # log10 beyond the thresholds: a decade is a unit on either side; the band is thin
    np.testing.assert_allclose(forward(np.array([1e-4, 1e-3, -1e-2, -1e-1])),
                               [1.15, 2.15, -1.15, -2.15])
    assert forward(np.array([1e-5]))[0] - forward(np.array([-1e-3]))[0] == pytest.approx(
        figures.SIGNED_LOG_BAND)
    assert figures.signed_log_thresholds([np.r_[np.geomspace(2e-5, 5e-3, 50),
                                                -np.geomspace(2e-3, 3e-2, 20)]]) == (1e-5, 1e-4)
    assert figures.signed_log_thresholds([np.geomspace(3e-5, 1e-2, 9)]) == (1e-5, 1e-5)


@pytest.mark.parametrize("style", ["paper", "talk"])
def test_navier_stokes_panels_give_the_band_around_zero_little_room(style):
    """matplotlib's symlog gave the linear band two decades, and the negative side the
    decades of the positive one: a quarter of the panel held no curve."""
    case, specs = _shipped_specs("navier-stokes")
    table = pd.read_csv(REPO / "outputs" / "navier-stokes.csv")
    with figures.styled(style):
        for spec in specs:
            figure = figures.draw(spec, table)
            try:
                axes = figure.axes[0]
                transform = axes.yaxis.get_transform()
                low, high = transform.transform(np.array(axes.get_ylim()))
                rows = table[(table["series"] == spec.curves[0].where["series"])
                             & table["v2"].notna()]
                positive, negative = figures.signed_log_thresholds([rows["v2"]])
                band = transform.transform(np.array([positive])) - transform.transform(
                    np.array([-negative]))
                assert band[0] / (high - low) < 0.06, spec.suffix
            finally:
                figures.close(figure)


def test_the_navier_stokes_curves_are_dense_where_they_cross_zero():
    """The streaming curve turned over between R = 77 and 84 in one straight step; the
    shipped case samples the curves 4 times more densely (< 1 % apart in R)."""
    case, _ = _shipped_specs("navier-stokes")
    R = np.sort(case.settings["R"])
    assert np.max(np.diff(np.log(R))) < 0.025


# ----------------------------------------------------------------------------- layout
@pytest.mark.parametrize("style", ["paper", "talk"])
@pytest.mark.parametrize("name", ["extension-fig05", "navier-stokes", "fig05"])
def test_outside_legends_are_inside_the_figure(name, style):
    case, specs = _shipped_specs(name)
    table = pd.read_csv(REPO / "outputs" / f"{name}.csv")
    with figures.styled(style):
        for spec in specs:
            figure = figures.draw(spec, table)
            try:
                figure.canvas.draw()
                legend, = figure.legends
                box, page = legend.get_window_extent(), figure.bbox
                assert page.x0 <= box.x0 and box.x1 <= page.x1, (spec.suffix, box, page)
                assert page.y0 <= box.y0 and box.y1 <= page.y1
                for axes in figure.axes:  # the legend is beside the axes, not over them
                    assert not axes.get_window_extent().overlaps(box)
            finally:
                figures.close(figure)


def test_no_shipped_style_draws_a_title_but_a_style_may():
    case, (spec, *_) = _shipped_specs("fig08")
    table = pd.read_csv(REPO / "outputs" / "fig08.csv")
    for style in figures.style_names():
        with figures.styled(style):
            figure = figures.draw(spec, table)
            assert all(not axes.get_title() for axes in figure.axes), style
            figures.close(figure)
    with matplotlib.style.context({"axes.titlecolor": "auto"}):
        figure = figures.draw(spec, table)
        assert figure.axes[0].get_title() == spec.title
        figures.close(figure)


def test_the_colourbar_symbol_is_upright():
    """Rotated math text draws the hat of D_hat off its letter."""
    case, specs = _shipped_specs("fig13")
    table = pd.read_csv(REPO / "outputs" / "fig13.csv")
    with figures.styled("paper"):
        figure = figures.draw(specs[0], table)
        try:
            bar = next(a for a in figure.axes if a.get_label() == "<colorbar>")
            label = bar.yaxis.get_label()
            assert label.get_text() == figures.label_of("D_hat") and label.get_rotation() == 0
        finally:
            figures.close(figure)


@pytest.mark.parametrize("style", ["paper", "talk"])
def test_the_surface_fills_its_figure_clear_of_the_edges(style):
    """fig13-surface touched its left edge, with a sixth of the figure empty right and
    below."""
    case, specs = _shipped_specs("fig13")
    table = pd.read_csv(REPO / "outputs" / "fig13.csv")
    with figures.styled(style):
        figure = figures.draw(specs[1], table)
        try:
            figure.canvas.draw()
            renderer = figure.canvas.get_renderer()
            drawn = figure.axes[0].get_tightbbox(renderer)
            page = figure.bbox
            gaps = np.array([drawn.x0 - page.x0, page.x1 - drawn.x1, drawn.y0 - page.y0])
            assert (gaps > 0).all() and (gaps < 0.05 * page.width).all(), gaps
        finally:
            figures.close(figure)


def test_the_reversal_figure_shows_its_flat_quantity_from_zero():
    case, (spec,) = _shipped_specs("extension-reversal")
    assert spec.ylim == (0.0, 100.0)
    table = pd.read_csv(REPO / "outputs" / "extension-reversal.csv")
    assert (table["R_rev"].dropna().between(*spec.ylim)).all()
