"""Issue 15: figures ready for a paper or a talk.

Styles are shipped matplotlib style sheets chosen with ``--style`` (or ``figure.style``),
refused before anything is computed when unknown; every shipped figure draws in every
shipped style from its committed CSV; the committed curves are densely sampled; titles and
labels are math text; the lower ratio panel is computed from table columns.
"""

from __future__ import annotations

import math
import os
import re
import tomllib

import matplotlib
import numpy as np
import pandas as pd
import pytest

from tests.conftest import REPO, invoke
from twosphere_cli import cases, figures, runs

matplotlib.use("Agg")

OUTPUTS = REPO / "outputs"
FIGURE_CASES = [f"fig{n:02d}" for n in range(1, 14)]

#: One small run of every command (and mode) that draws.
DRAWING = {
    "sweep-R": ["sweep-R", "--xi", "0.5", "--delta", "3.5", "--eps", "2", "--R", "0.1:10:5:log",
                "--method", "exact", "--method", "first-harmonic"],
    "sweep-over": ["sweep", "--over", "eps", "--xi", "0.625", "--delta", "3.5", "--eps",
                   "0.25:1.5:4", "--sigma-a", "8", "--sigma-b", "8", "--method", "exact",
                   "--method", "first-harmonic"],
    "optimize": ["optimize", "--delta", "3:4:3"],
    "optimize-small": ["optimize", "--delta", "3:6:4", "--small-amplitude"],
    "expand": ["expand", "--xi", "0.5", "--delta", "3.5", "--R", "2", "--eps", "0:1.5:7"],
    "power": ["power", "--R-a", "0.1:10:3:log", "--S-a", "0.5:2:3"],
    "relaxation": ["relaxation"],
}


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def committed(name: str):
    """The shipped case ``name`` resolved, and its committed table (outputs/NAME.csv)."""
    path = REPO / "cases" / f"{name}.toml"
    command = tomllib.loads(path.read_text())["command"]
    return cases.resolve(command, path), pd.read_csv(OUTPUTS / f"{name}.csv")


def specs_of(name: str):
    """The figure specs of a shipped case, from its committed CSV (figures are data)."""
    case, table = committed(name)
    return case, table, runs.RECIPES[case.command].present(case, table).figures


def without_math(text: str) -> str:
    return re.sub(r"\$[^$]*\$", "", text or "")


# ----------------------------------------------------------------------------- styles
def test_shipped_styles_are_package_data():
    assert {"paper", "talk"} <= set(figures.style_names())
    assert figures.DEFAULT_STYLE == "paper"
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert "styles/*.mplstyle" in project["tool"]["setuptools"]["package-data"]["twosphere_cli"]


@pytest.mark.parametrize("style", ["paper", "talk"])
def test_legend_handles_show_a_long_dash(style):
    """At least two periods of the Oseen* long dash fit in a legend handle."""
    params = matplotlib.rc_params_from_file(str(figures.style_path(style)),
                                            use_default_template=False)
    on, off = figures.LINESTYLES["long-dash"]["linestyle"][1]
    period = (on + off) * params["lines.linewidth"]  # dashes scale with the line width
    assert params["legend.handlelength"] * params["legend.fontsize"] >= 2 * period


def test_paper_style_is_one_journal_column():
    params = matplotlib.rc_params_from_file(str(figures.style_path("paper")),
                                            use_default_template=False)
    assert params["figure.figsize"][0] == pytest.approx(3.4)
    assert params["font.family"] == ["serif"] and params["mathtext.fontset"] == "stix"
    assert params["axes.titlecolor"] == "none"  # no title: the caption carries it


@pytest.mark.parametrize("command", sorted(DRAWING))
def test_style_paper_works_on_every_command_that_draws(in_tmp, command):
    result = invoke(*DRAWING[command], "--style", "paper", "--out", "o", "-q")
    assert result.exit_code == 0, result.output
    pngs = list((in_tmp / "o").glob("*.png"))
    assert pngs and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    written = tomllib.loads(next((in_tmp / "o").glob("*.case.toml")).read_text())
    assert written["figure"]["style"] == "paper"


@pytest.mark.parametrize("command", sorted(DRAWING))
def test_unknown_style_exits_2_naming_the_styles(in_tmp, command, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("computed before the style was checked")

    monkeypatch.setattr(runs, "run", never)
    result = invoke(*DRAWING[command], "--style", "no-such-style", "--out", "o")
    assert result.exit_code == 2, result.output
    assert "no-such-style" in result.output and "paper, talk" in result.output
    assert not (in_tmp / "o").exists()


def test_unknown_style_in_a_case_file_and_in_reproduce(in_tmp):
    (in_tmp / "c.toml").write_text('command = "relaxation"\n[figure]\nstyle = "poster"\n')
    result = invoke("relaxation", "c.toml", "--out", "o")
    assert result.exit_code == 2 and "figure.style" in result.output and "talk" in result.output
    result = invoke("reproduce", "--only", "fig01", "--style", "no-such-style", "--out", "o")
    assert result.exit_code == 2 and "paper, talk" in result.output
    assert not (in_tmp / "o").exists()


def test_style_from_a_file(in_tmp):
    (in_tmp / "mine.mplstyle").write_text("figure.figsize: 5, 3\nlines.linewidth: 3\n")
    result = invoke("relaxation", "--style", "mine.mplstyle", "--out", "o", "-q")
    assert result.exit_code == 0, result.output
    assert (in_tmp / "o" / "relaxation.png").exists()
    result = invoke("relaxation", "--style", str(in_tmp), "--out", "o2")  # a directory
    assert result.exit_code == 2 and "readable style file" in result.output


def test_a_style_file_is_found_from_the_written_case_and_from_its_case_file(in_tmp):
    """A relative --style is recorded as an absolute path (the written case runs from any
    directory); a relative figure.style in a case file is relative to that file."""
    (in_tmp / "mine.mplstyle").write_text("lines.linewidth: 3\n")
    assert invoke("relaxation", "--style", "mine.mplstyle", "--out", "o", "-q").exit_code == 0
    written = tomllib.loads((in_tmp / "o" / "relaxation.case.toml").read_text())
    assert written["figure"]["style"] == str(in_tmp / "mine.mplstyle")
    (in_tmp / "elsewhere").mkdir()
    os.chdir(in_tmp / "elsewhere")
    assert invoke("relaxation", "../o/relaxation.case.toml", "--out", "o2", "-q").exit_code == 0
    (in_tmp / "cases").mkdir()
    (in_tmp / "cases" / "mine.mplstyle").write_text("lines.linewidth: 2\n")
    (in_tmp / "cases" / "c.toml").write_text('[figure]\nstyle = "mine.mplstyle"\n')
    assert invoke("relaxation", "../cases/c.toml", "--out", "o3", "-q").exit_code == 0
    written = tomllib.loads((in_tmp / "elsewhere" / "o3" / "c.case.toml").read_text())
    assert written["figure"]["style"] == str(in_tmp / "cases" / "mine.mplstyle")


@pytest.mark.parametrize("content,needle", [
    ("lines.linewidth: banana\n", "Bad value at line 1"),
    ("no.such.key: 3\n", "Bad key no.such.key at line 1"),
    ("lines.linewidth 3\n", "Missing colon at line 1"),
])
def test_a_style_file_matplotlib_would_complain_about_exits_2(in_tmp, content, needle):
    """matplotlib only logs a bad line and draws on in a style nobody asked for."""
    (in_tmp / "bad.mplstyle").write_text(content)
    result = invoke("relaxation", "--style", "bad.mplstyle", "--out", "o")
    assert result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.strip()]
    assert len(errors) == 1 and needle in errors[0] and "bad.mplstyle" in errors[0], errors
    assert not (in_tmp / "o").exists()
    # heard even where a script quieted matplotlib's logger, which is left as it was
    import logging

    logger = logging.getLogger("matplotlib")
    level = logger.level
    try:
        logger.setLevel(logging.ERROR)
        assert figures.style_file_problem(in_tmp / "bad.mplstyle")
        assert logger.level == logging.ERROR
    finally:
        logger.setLevel(level)


def test_no_figure_case_runs_again_as_written(in_tmp):
    """A run without figures records no figure keys, so its case file runs as it is."""
    assert invoke("relaxation", "--no-figure", "--out", "o", "-q").exit_code == 0
    written = tomllib.loads((in_tmp / "o" / "relaxation.case.toml").read_text())
    assert "figure" not in written and "figure_formats" not in written["output"]
    assert invoke("relaxation", "o/relaxation.case.toml", "--out", "o2", "-q").exit_code == 0
    (in_tmp / "c.toml").write_text('[output]\nfigure = false\n[figure]\nstyle = "talk"\n')
    result = invoke("relaxation", "c.toml", "--out", "o3")
    assert result.exit_code == 2 and "output.figure = false" in result.output
    # --no-figure over a case file that draws (fig12 sets figure.quantity): its figure
    # settings go, and the written case runs again
    assert invoke("optimize-xi", "fig12", "--no-figure", "--delta", "3,4", "--out", "o4",
                  "-q").exit_code == 0
    written = tomllib.loads((in_tmp / "o4" / "fig12.case.toml").read_text())
    assert "figure" not in written and written["output"]["figure"] is False
    assert sorted(os.listdir(in_tmp / "o4")) == ["fig12.case.toml", "fig12.csv"]
    assert invoke("optimize-xi", "o4/fig12.case.toml", "--out", "o5", "-q").exit_code == 0


def test_reproduce_style_file_is_recorded_so_the_case_runs_from_anywhere(in_tmp):
    (in_tmp / "mine.mplstyle").write_text("lines.linewidth: 3\n")
    result = invoke("reproduce", "--only", "fig01", "--style", "mine.mplstyle", "--out", "rep")
    assert result.exit_code == 0, result.output
    written = tomllib.loads((in_tmp / "rep" / "fig01.case.toml").read_text())
    assert written["figure"]["style"] == str(in_tmp / "mine.mplstyle")
    (in_tmp / "elsewhere").mkdir()
    os.chdir(in_tmp / "elsewhere")
    assert invoke("relaxation", "../rep/fig01.case.toml", "--out", "o", "-q").exit_code == 0


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root reads anything")
def test_unreadable_style_file_exits_2(in_tmp):
    path = in_tmp / "locked.mplstyle"
    path.write_text("lines.linewidth: 3\n")
    path.chmod(0)
    result = invoke("relaxation", "--style", str(path), "--out", "o")
    assert result.exit_code == 2 and "readable" in result.output


def test_style_does_not_change_the_table():
    paper = cases.resolve("relaxation", None, {"figure": {"style": "paper"}})
    talk = cases.resolve("relaxation", None, {"figure": {"style": "talk"}})
    assert paper.study_key() == talk.study_key()


def test_unpaired_dollar_in_a_title_exits_2(in_tmp):
    (in_tmp / "c.toml").write_text('command = "relaxation"\ntitle = "costs $5"\n')
    result = invoke("relaxation", "c.toml", "--out", "o")
    assert result.exit_code == 2 and "unpaired '$'" in result.output


# ----------------------------------------------------------------------------- shipped figures
@pytest.mark.parametrize("name", FIGURE_CASES)
def test_every_shipped_figure_draws_with_every_shipped_style(name, tmp_path):
    case, table, specs = specs_of(name)
    assert specs
    for style in figures.style_names():
        with figures.styled(style):
            for spec in specs:
                figure = figures.draw(spec, table)
                try:
                    figure.savefig(tmp_path / f"{name}{spec.suffix}-{style}.png")
                    titles = [a.get_title() for a in figure.axes] + [figure.get_suptitle()]
                    # a caption (paper) or the slide (talk) carries the title
                    assert not any(spec.title in title for title in titles), style
                finally:
                    figures.close(figure)


@pytest.mark.parametrize("name", FIGURE_CASES)
def test_titles_and_labels_are_math_text(name):
    """No plain-text underscores (R_x, D_hat, rho_a): symbols are written in math text."""
    case, table, specs = specs_of(name)
    for spec in specs:
        texts = [spec.title, spec.annotation,
                 getattr(spec, "xlabel", None) or figures.label_of(spec.x),
                 getattr(spec, "ylabel", None) or figures.label_of(spec.y),
                 figures.label_of(getattr(spec, "z", "")), getattr(spec, "ratio_label", "")]
        texts += [c.label for c in getattr(spec, "curves", [])]
        texts += [p.label for p in getattr(spec, "panels", [])]
        for text in texts:
            assert "_" not in without_math(text), (name, text)
            assert (text or "").count("$") % 2 == 0, (name, text)


@pytest.mark.parametrize("name", ["fig06", "fig07", "fig09", "fig10", "fig12"])
def test_axis_names_the_quantity_and_legend_the_method(name):
    """No (1) superscript on the axis beside exact curves; the legend says which is which."""
    case, table, specs = specs_of(name)
    (spec,) = specs
    assert "(1)" not in figures.label_of(spec.y)
    labels = [c.label for c in spec.curves]
    assert any("first harmonics" in label for label in labels)
    assert all(label.endswith("(ours)") for label in labels if "exact" in label)


def test_curves_the_paper_does_not_have_are_ours():
    for name in FIGURE_CASES:
        case, table, specs = specs_of(name)
        for spec in specs:
            for curve in getattr(spec, "curves", []):
                if curve.style == figures.OURS:
                    assert curve.label.endswith("(ours)"), (name, curve.label)
            for panel in getattr(spec, "panels", []):
                if "exact" in panel.label:
                    assert panel.label.endswith("(ours)")


def test_line_styles_follow_the_captions():
    styles = {}
    for name in ("fig03", "fig05", "fig08"):
        case, table, (spec, *_) = specs_of(name)
        styles[name] = {c.label: c.style for c in spec.curves}
    assert styles["fig03"] == {"Oseen-Dipole": "solid", "Oseen*": "long-dash"}
    assert list(styles["fig05"].values()) == ["solid", "short-dash", "long-dash", "dot-dash"]
    assert styles["fig08"]["Oseen-Dipole, first harmonics"] == "solid"
    assert styles["fig08"]["Oseen*, first harmonics"] == "long-dash"
    case, table, (spec,) = specs_of("fig03")
    assert [line.style for line in spec.hlines] == ["short-dash"]


def test_fig01_legend_numbers_the_equations_as_printed():
    case, table, (spec,) = specs_of("fig01")
    labels = [c.label for c in spec.curves]
    assert "Eq. (4.12)" in labels[0] and "Eq. (4.13)" in labels[1]
    assert [c.style for c in spec.curves] == ["long-dash", "solid"]  # dashed, solid


def test_fixed_parameters_are_on_figs_6_and_7():
    for name in ("fig06", "fig07"):
        case, table, (spec,) = specs_of(name)
        for text in (r"\xi = 0.625", r"\delta = 3.5", r"\sigma_a = \sigma_b = 8",
                     "a = 8", "b = 5", "d = 28", r"\rho_a = \rho_b = 8"):
            assert text in spec.annotation, (name, text)


def test_fig11_has_the_exact_optimum_and_names_the_method():
    case, table, (spec,) = specs_of("fig11")
    assert set(table["method"]) == {"first-harmonic", "exact"}
    labels = [c.label for c in spec.curves]
    assert "Oseen-Dipole, first harmonics" in labels and "Oseen-Dipole, exact (ours)" in labels


# ----------------------------------------------------------------------------- sampling
@pytest.mark.parametrize("name", ["fig03", "fig08"])
def test_curves_have_at_least_150_points(name):
    table = pd.read_csv(OUTPUTS / f"{name}.csv")
    counts = table.groupby(["model", "method"]).size()
    assert len(counts) >= 2 and (counts >= 150).all(), counts


def test_curves_other_than_exact_optima_have_at_least_200_points():
    """About 1 us a point: the first-harmonic (and small-amplitude, Eq. 6.1) curves of
    Figs. 1-12 are dense; only the exact optima of Figs. 8-12 are sampled more sparsely."""
    for name in FIGURE_CASES[:12]:
        table = pd.read_csv(OUTPUTS / f"{name}.csv")
        if "method" not in table:
            assert len(table) >= 200, name
            continue
        for (model, method), rows in table.groupby(["model", "method"]):
            optimum = "xi_x" in table and method == "exact"
            assert len(rows) >= (50 if optimum else 200), (name, model, method, len(rows))


def test_dense_at_small_delta_where_the_curves_bend():
    table = pd.read_csv(OUTPUTS / "fig08.csv")
    delta = np.sort(table[(table["model"] == "oseen-star")
                          & (table["method"] == "first-harmonic")]["delta"].to_numpy())
    steps = np.diff(delta)
    assert steps[0] < steps[-1] / 3


def test_fig13_grid_and_surface():
    table = pd.read_csv(OUTPUTS / "fig13.csv")
    for method, rows in table.groupby("method"):
        assert rows["R_a"].nunique() >= 40 and rows["S_a"].nunique() >= 20
        assert len(rows) >= 800
    assert (OUTPUTS / "fig13-surface.png").exists()
    case, table, specs = specs_of("fig13")
    assert [s.kind for s in specs] == ["contour", "surface3d"]
    assert [p.label for p in specs[1].panels] == ["first harmonics"]  # the paper's D_hat^(1)


# ----------------------------------------------------------------------------- drawing
def test_ratio_panel_is_computed_from_table_columns():
    """Fig. 7's lower panel: each curve's V_x over the Oseen-Dipole first-harmonic V_x at
    the same eps, both columns of the CSV."""
    case, table, (spec,) = specs_of("fig07")
    assert spec.ratio_to.where == {"model": "oseen-dipole", "method": "first-harmonic"}
    with figures.styled("paper"):
        figure = figures.draw(spec, table)
        try:
            upper, lower = figure.axes
            lines = lower.get_lines()
            reference = table[(table["model"] == "oseen-dipole")
                              & (table["method"] == "first-harmonic")].set_index("eps")["V_x"]
            exact = table[(table["model"] == "oseen-star") & (table["method"] == "exact")]
            expected = exact["V_x"].to_numpy() / reference.loc[exact["eps"]].to_numpy()
            drawn = lines[3].get_ydata()
            np.testing.assert_allclose(drawn, expected, rtol=1e-12)
            np.testing.assert_allclose(lines[0].get_ydata(), 1.0)
        finally:
            figures.close(figure)


def test_log_ticks_are_round():
    assert figures.log_ticks(0.5, 2.0) == ([0.5, 1.0, 2.0], ["0.5", "1", "2"])
    values, labels = figures.log_ticks(0.05, 100.0)
    assert labels == ["0.1", "1", "10", "100"]
    values, labels = figures.log_ticks(5e-6, 1e-2)
    assert labels == ["$10^{-5}$", "$10^{-4}$", "$10^{-3}$", "$10^{-2}$"]


def test_contour_levels_are_round():
    case, table, specs = specs_of("fig13")
    with figures.styled("paper"):
        figure = figures.draw(specs[0], table)
        try:
            figure.canvas.draw()
            colorbar = figure.axes[-1]
            ticks = colorbar.get_yticks()
            step = np.diff(ticks)
            assert np.allclose(step, step[0])
            assert all(math.isclose(t / step[0], round(t / step[0]), abs_tol=1e-6)
                       for t in ticks)
            assert [t.get_text() for t in colorbar.get_yticklabels()][0] == "0.750"
        finally:
            figures.close(figure)


# ----------------------------------------------------------------------------- exact_delta
def test_exact_delta_samples_the_exact_optimum_apart(in_tmp):
    result = invoke("optimize", "--delta", "3:4:5", "--exact-delta", "3,4", "--method",
                    "first-harmonic", "--method", "exact", "--out", "o", "-q")
    assert result.exit_code == 0, result.output
    table = pd.read_csv(in_tmp / "o" / "optimize-xi.csv")
    assert sorted(table[table["method"] == "exact"]["delta"]) == [3.0, 4.0]
    assert len(table[table["method"] == "first-harmonic"]) == 5
    result = invoke("optimize", "--delta", "3:4:5", "--exact-delta", "3,4", "--out", "o")
    assert result.exit_code == 2 and "--exact-delta applies only with" in result.output
    result = invoke("optimize", "--delta", "3:4:5", "--small-amplitude", "--exact-delta", "3")
    assert result.exit_code == 2 and "--exact-delta does not apply" in result.output


def test_untrusted_points_are_drawn_faint_with_one_legend_entry():
    """A point whose status has an UNTRUSTED flag is not on the curve's own line but on a
    faint dotted one, and the legend says once what faint means; informational flags
    (NO_REVERSAL) and OK points draw as usual."""
    from twosphere_cli.solvers import Status

    R = np.geomspace(0.01, 10, 7)
    low = np.arange(7) < 3  # the first three points flagged
    flagged = np.where(low, int(Status.OUTSIDE_MODEL_RANGE), 0)
    table = pd.DataFrame({"R": np.r_[R, R], "V": np.r_[R, 2 * R],
                          "model": ["a"] * 7 + ["b"] * 7,
                          "status": np.r_[flagged, np.full(7, int(Status.NO_REVERSAL))]})
    spec = figures.LineFigure(suffix="", x="R", y="V", xscale="log", curves=[
        figures.Curve({"model": "a"}, "a"), figures.Curve({"model": "b"}, "b", color="red")])
    with figures.styled("paper"):
        figure = figures.draw(spec, table)
        try:
            axes, = figure.axes
            main_a, faint_a, main_b = axes.get_lines()[:3]
            assert np.isnan(main_a.get_ydata()[low]).all()
            np.testing.assert_array_equal(main_a.get_ydata()[~low], R[~low])
            # the faint line covers the flagged points and joins the first trusted one
            faint = faint_a.get_ydata()
            np.testing.assert_array_equal(faint[:3], R[:3])
            assert np.isnan(faint[4:]).all() and faint[3] == R[3]
            assert faint_a.get_alpha() < 1 and faint_a.get_color() == main_a.get_color()
            np.testing.assert_array_equal(main_b.get_ydata(), 2 * R)
            labels = [text.get_text() for text in axes.get_legend().get_texts()]
            assert labels.count(figures.UNTRUSTED_LABEL) == 1
        finally:
            figures.close(figure)
    table["status"] = 0
    with figures.styled("paper"):
        figure = figures.draw(spec, table)
        try:
            labels = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
            assert figures.UNTRUSTED_LABEL not in labels and len(figure.axes[0].get_lines()) == 2
        finally:
            figures.close(figure)


# ----------------------------------------------------------------------------- saving
@pytest.mark.parametrize("name", ["fig07", "fig13"])  # a ratio panel; contours, colourbar
def test_save_lays_out_once_and_writes_what_savefig_writes(name, tmp_path):
    """figures.save computes the constrained layout once (then none is left to run again)
    and writes the pixels matplotlib's own savefig writes of the same figure, with the
    axes where savefig's layout puts them; a second format keeps that layout."""
    from matplotlib.image import imread

    case, table, specs = specs_of(name)
    with figures.styled("paper"):
        ours, theirs = (figures.draw(specs[0], table) for _ in range(2))
        try:
            figures.save(ours, tmp_path / "ours.png", "png")
            assert ours.get_layout_engine() is None
            placed = [a.get_position().bounds for a in ours.axes]
            figures.save(ours, tmp_path / "ours.pdf", "pdf")
            assert [a.get_position().bounds for a in ours.axes] == placed
            theirs.savefig(tmp_path / "theirs.png")
            np.testing.assert_allclose(placed, [a.get_position().bounds for a in theirs.axes],
                                       atol=1e-6)
        finally:
            figures.close(ours)
            figures.close(theirs)
    a, b = imread(tmp_path / "ours.png"), imread(tmp_path / "theirs.png")
    assert a.shape == b.shape
    # the same figure: pixels apart only where antialiasing meets a position that agrees to
    # 1e-6 of the figure (0.3 % of fig07's pixels, none visible)
    assert np.mean(np.any(a != b, axis=-1)) < 1e-2


@pytest.mark.parametrize("style", ["paper", "talk"])
def test_svg_text_is_text(style, tmp_path):
    case, table, specs = specs_of("fig05")
    with figures.styled(style):
        figure = figures.draw(specs[0], table)
        try:
            figures.save(figure, tmp_path / "f.svg", "svg")
        finally:
            figures.close(figure)
    svg = (tmp_path / "f.svg").read_text()
    assert "<text" in svg and "font-family" in svg
    assert "<dc:date>" not in svg  # the same figure is the same file
