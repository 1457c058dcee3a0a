"""Figures fit for a paper: format by extension, nothing clipped, legends off the data,
the comparison figure shows the table's variance change, ISS runs get z and attitude panels."""

from __future__ import annotations

import struct

import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
import pytest

from rattle6d.cli.compare import comparison_table
from rattle6d.exceptions import Rattle6dError
from rattle6d.viz import VizError, plot_comparison, plot_estimates, plot_trajectory
from rattle6d.viz.comparison import comparison_figure
from rattle6d.viz.figure_file import PNG_DPI
from rattle6d.viz.plots import estimates_figure, trajectory_figure

MAGIC = {"pdf": b"%PDF-", "png": b"\x89PNG\r\n\x1a\n"}


def _result(i: int, factor: float, reached: bool = True) -> dict:
    return {
        "theta_std": {
            "m": 1.0 * factor + 0.1 * i,
            "cx": 0.002 * factor * (1 + 0.3 * i),
            "cy": 0.0017 * factor,
            "Izz": 0.02 * factor - 0.001 * i,
        },
        "theta_est": {
            "m": 31.0 + 0.2 * i * factor,
            "cx": 0.001 * i,
            "cy": -0.11,
            "Izz": 0.95 + 0.01 * factor,
        },
        "theta_true": {"m": 31.368, "cx": 0.0, "cy": -0.1147, "Izz": 0.9818},
        "time_to_goal_s": 80.0 + i * factor if reached else None,
        "reached_goal": reached,
        "fuel_Ns": 12.0 + i + factor,
    }


INFO = [_result(i, 1.0) for i in range(3)]
NOMINAL = [_result(0, 2.5, reached=False)] + [_result(i, 2.5) for i in (1, 2)]


def _png_dpi(data: bytes) -> float:
    """Resolution from the PNG's pHYs chunk [dots per inch]."""
    pos = 8
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        if kind == b"pHYs":
            ppm_x, ppm_y, unit = struct.unpack(">IIB", data[pos + 8 : pos + 17])
            assert unit == 1 and ppm_x == ppm_y  # pixels per metre
            return ppm_x * 0.0254
        pos += 12 + length
    raise AssertionError("no pHYs chunk")


@pytest.mark.parametrize("ext", ["pdf", "svg", "png", "PDF"])
def test_format_follows_the_extension(ext, granite_case, tmp_path):
    scenario, robot, log = granite_case
    files = [
        plot_estimates(log, tmp_path / f"e.{ext}"),
        plot_trajectory(log, scenario, robot, tmp_path / f"t.{ext}"),
        plot_comparison(INFO, NOMINAL, tmp_path / f"c.{ext}"),
    ]
    for f in files:
        data = f.read_bytes()
        fmt = ext.lower()
        if fmt == "svg":
            head = data[:400].decode("utf-8")
            assert head.startswith("<?xml") and "<svg" in head
            assert b"<image" not in data  # vector all through, no embedded raster
        else:
            assert data.startswith(MAGIC[fmt])
        if fmt == "png":
            assert _png_dpi(data) == pytest.approx(PNG_DPI, abs=0.5) and PNG_DPI >= 200
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f.name for f in files)


def test_vector_output_is_reproducible(granite_case, tmp_path):
    _, _, log = granite_case
    for ext in ("pdf", "svg"):
        a = plot_estimates(log, tmp_path / f"a.{ext}").read_bytes()
        b = plot_estimates(log, tmp_path / f"b.{ext}").read_bytes()
        assert a == b  # no timestamps, fixed SVG ids


@pytest.mark.parametrize("name", ["x.jpg", "x.eps", "x", "x.png.bak"])
def test_other_extensions_are_refused_before_drawing(name, granite_case, tmp_path):
    scenario, robot, log = granite_case
    for call in (
        lambda p: plot_estimates(log, p),
        lambda p: plot_trajectory(log, scenario, robot, p),
        lambda p: plot_comparison(INFO, NOMINAL, p),
    ):
        with pytest.raises(VizError, match=r"must end in \.pdf, \.svg, \.png") as err:
            call(tmp_path / name)
        assert isinstance(err.value, Rattle6dError) and "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []
    assert plt.get_fignums() == []  # nothing left open


# -- layout ---------------------------------------------------------------------------------


def _figures(granite_case, iss_case):
    out = {}
    for key, (scenario, robot, log) in (("granite", granite_case), ("iss", iss_case)):
        out[f"estimates/{key}"] = estimates_figure(log)
        out[f"trajectory/{key}"] = trajectory_figure(log, scenario, robot)
    out["comparison"] = comparison_figure(INFO, NOMINAL)
    return out


def _inside(inner, outer, tol_px: float = 1.0) -> bool:
    return (
        inner.x0 >= outer.x0 - tol_px
        and inner.y0 >= outer.y0 - tol_px
        and inner.x1 <= outer.x1 + tol_px
        and inner.y1 <= outer.y1 + tol_px
    )


@pytest.fixture(scope="module")
def drawn(granite_case, iss_case):
    figs = _figures(granite_case, iss_case)
    for fig in figs.values():
        fig.canvas.draw()
    yield figs
    for fig in figs.values():
        plt.close(fig)


@pytest.mark.parametrize(
    "key",
    ["estimates/granite", "estimates/iss", "trajectory/granite", "trajectory/iss", "comparison"],
)
def test_nothing_is_clipped_and_no_legend_covers_an_axis(key, drawn):
    fig = drawn[key]
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.get_visible()]
    for ax in axes:  # what each axis draws: ticks in view, labels, title, offset text, legend
        for part in (ax, ax.xaxis, ax.yaxis):
            box = part.get_tightbbox(renderer)  # None: draws nothing (shared, hidden labels)
            assert box is None or _inside(box, fig.bbox), (key, ax.get_ylabel(), box, fig.bbox)
    fig_texts = [t for t in fig.texts if t.get_text().strip()] + [fig._suptitle]
    for t in fig_texts:
        assert _inside(t.get_window_extent(renderer), fig.bbox), (key, t.get_text())
    legends = [lg for ax in axes for lg in [ax.get_legend()] if lg is not None] + fig.legends
    assert legends or key == "comparison"
    for lg in legends:
        box = lg.get_window_extent(renderer)
        assert _inside(box, fig.bbox), key
        for ax in axes:
            overlap = box.intersection(box, ax.get_window_extent(renderer))
            assert overlap is None or overlap.width * overlap.height < 1.0, (key, ax.get_ylabel())


@pytest.mark.parametrize("key", ["estimates/iss", "trajectory/iss", "comparison"])
def test_titles_labels_and_offset_texts_of_an_axis_do_not_overlap(key, drawn):
    fig = drawn[key]
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        parts = [ax.title, ax.xaxis.label, ax.yaxis.label, ax.yaxis.get_offset_text()]
        boxes = [p.get_window_extent(renderer) for p in parts if p.get_text().strip()]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                assert not a.overlaps(b), (key, ax.get_title(), a, b)


# -- content --------------------------------------------------------------------------------


def test_comparison_figure_shows_the_tables_variance_change():
    table = comparison_table(INFO, NOMINAL)
    fig = comparison_figure(INFO, NOMINAL)
    try:
        axes = np.array(fig.axes).reshape(3, -1)
        for i, name in enumerate(("m", "cx", "cy", "Izz")):
            row = table["parameters"][name]
            assert axes[0][i].get_title() == f"{row['variance_change_pct']:+.1f} % vs nominal"
            assert axes[1][i].get_title() == f"{row['error_change_pct']:+.1f} % vs nominal"
            assert "var" in axes[0][i].get_ylabel()
            bars = [p.get_height() for p in axes[0][i].patches]
            var_i = np.mean([r["theta_std"][name] ** 2 for r in INFO])
            var_n = np.mean([r["theta_std"][name] ** 2 for r in NOMINAL])
            assert bars == pytest.approx([var_i, var_n], rel=1e-12)
            # the variance change differs from the std change: the figure shows the former
            std_pct = 100 * (
                np.mean([r["theta_std"][name] for r in INFO])
                / np.mean([r["theta_std"][name] for r in NOMINAL])
                - 1
            )
            assert abs(std_pct - row["variance_change_pct"]) > 1.0
        for j, key in enumerate(("time_to_goal_s", "fuel_Ns")):
            assert axes[2][j].get_title() == f"{table[key]['change_pct']:+.1f} % vs nominal"
        assert "2/3" in axes[2][0].get_xticklabels()[1].get_text()  # one nominal run missed
    finally:
        plt.close(fig)


def test_iss_trajectory_has_altitude_and_attitude_panels(iss_case, granite_case):
    scenario, robot, log = iss_case
    fig = trajectory_figure(log, scenario, robot)
    try:
        by_label = {ax.get_ylabel(): ax for ax in fig.axes}
        assert {"y [m]", "z [m]", "attitude [deg]"} <= set(by_label)
        z_line = next(ln for ln in by_label["z [m]"].lines if ln.get_label() == "executed")
        assert np.allclose(z_line.get_xdata(), log.t_s)
        assert np.allclose(z_line.get_ydata(), log.x_true[:, 2])
        rpy = np.array(
            [
                pin.rpy.matrixToRpy(pin.Quaternion(*x[3:7][[3, 0, 1, 2]]).normalized().matrix())
                for x in log.x_true
            ]
        )
        expected = np.degrees(np.unwrap(rpy, axis=0))
        lines = {ln.get_label(): ln for ln in by_label["attitude [deg]"].lines}
        for i, name in enumerate(("roll", "pitch", "yaw")):
            assert np.allclose(lines[name].get_ydata(), expected[:, i], atol=1e-9)
        assert np.ptp(expected[:, 2]) > 40.0  # the synthetic run does turn
    finally:
        plt.close(fig)
    g_scenario, g_robot, g_log = granite_case
    fig = trajectory_figure(g_log, g_scenario, g_robot)
    try:
        assert [ax.get_ylabel() for ax in fig.axes] == ["y [m]"]  # planar: the top view says all
    finally:
        plt.close(fig)
