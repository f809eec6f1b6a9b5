"""The headless-Chromium helpers of tests/conftest.py: CI fails without a browser, the probe sees
plotly's drawing and every figure, and catches a figure that does not load."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


def _root_conftest():
    """tests/conftest.py loaded under its own name (``import conftest`` may give another one)."""
    spec = importlib.util.spec_from_file_location(
        "ejecta_tests_root_conftest", Path(__file__).with_name("conftest.py")
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_missing_chromium_fails_in_ci_and_skips_elsewhere(monkeypatch):
    require_chromium = _root_conftest().require_chromium
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="required in CI"):
        require_chromium()
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception, match="skipped outside CI"):
        require_chromium()


def _page(tmp_path, images):
    import plotly.graph_objects as go
    import plotly.offline

    (tmp_path / "plotly.min.js").write_text(plotly.offline.get_plotlyjs())
    fig = plt.figure(figsize=(2, 2))
    fig.gca().plot([0, 1], [1, 0])
    fig.savefig(tmp_path / "ok.png")
    plt.close(fig)
    f3 = go.Figure(go.Scatter3d(x=[0, 1], y=[0, 1], z=[0, 1], mode="lines"))
    div = f3.to_html(full_html=False, include_plotlyjs=False, div_id="trajectory-3d")
    imgs = "".join(f'<img src="{name}">' for name in images)
    page = tmp_path / "index.html"
    page.write_text(
        '<!doctype html><html><head><meta charset="utf-8"><script src="plotly.min.js"></script>'
        f"</head><body>{imgs}{div}</body></html>"
    )
    return page


def test_probe_sees_the_plot_and_the_figures(tmp_path, require_chromium, chromium_probe):
    page = _page(tmp_path, ["ok.png", "ok.png"])
    r = chromium_probe(require_chromium, page, tmp_path)
    assert r["images"] == ["ok.png", "ok.png"] and r["broken"] == []
    (plot,) = r["plots"]
    assert plot["id"] == "trajectory-3d" and plot["traces"] == 1
    assert plot["svg"] + plot["canvas"] > 0  # plotly drew something


def test_probe_reports_a_figure_that_does_not_load(tmp_path, require_chromium, chromium_probe):
    (tmp_path / "corrupt.png").write_bytes(b"not a png")
    page = _page(tmp_path, ["ok.png", "missing.png", "corrupt.png"])
    r = chromium_probe(require_chromium, page, tmp_path)
    assert sorted(r["broken"]) == ["corrupt.png", "missing.png"]
