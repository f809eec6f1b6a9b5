"""Shared fixtures: paths to the project's shared data (the real Bennu shape models)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (reproducible CI; a failure found once stays
# found). ``pytest --hypothesis-profile=explore`` draws fresh ones to hunt for new failures.
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile("ci")

REPO = Path(__file__).resolve().parents[1]
SHARED_BENNU = Path(os.environ.get("EJECTA_SHARED_DATA", REPO.parent / "shared" / "data" / "bennu"))
V20_OBJ = SHARED_BENNU / "g_12580mm_spc_obj_0000n00000_v020_noComments.obj"
RADAR_OBJ = SHARED_BENNU / "bennu_radar_model_sbgat.obj"
PCK = SHARED_BENNU / "bennu_draft_v12.tpc"


@pytest.fixture(scope="session")
def v20_obj_path() -> Path:
    """The OSIRIS-REx SPC v20 Bennu shape (12,288 facets, km)."""
    if not V20_OBJ.is_file():
        pytest.skip(f"shared Bennu shape not found at {V20_OBJ}")
    return V20_OBJ


@pytest.fixture(scope="session")
def radar_obj_path() -> Path:
    """The pre-arrival radar shape of Bennu (2,692 facets, km)."""
    if not RADAR_OBJ.is_file():
        pytest.skip(f"shared Bennu radar shape not found at {RADAR_OBJ}")
    return RADAR_OBJ


# ----------------------------------------------------------------------------------------------
# Headless Chromium (the mission report's render check)

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
)


def in_ci() -> bool:
    """True when the environment variable ``CI`` says so (GitHub Actions, GitLab CI and
    ``.ci/run`` set ``CI=true``)."""
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes", "on")


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


def require_chromium() -> str:
    """The Chromium executable for a browser check: in CI a missing one FAILS the test (the check
    must not vanish unnoticed; ``.ci/run`` installs the Debian package), elsewhere it skips and
    says why."""
    exe = find_chromium()
    if exe is not None:
        return exe
    msg = "chromium not installed (apt-get install -y chromium)"
    if in_ci():
        pytest.fail(f"{msg}: the browser check is required in CI (CI={os.environ.get('CI')!r})")
    pytest.skip(f"{msg}: browser check skipped outside CI (it fails in CI, CI=true)")


@pytest.fixture(name="require_chromium")
def _require_chromium_fixture() -> str:
    """Fixture form of :func:`require_chromium`: the executable's path (skips outside CI, fails
    in CI, when there is none)."""
    return require_chromium()


@pytest.fixture(name="chromium_flags")
def _chromium_flags_fixture() -> tuple[str, ...]:
    """The command-line flags every headless Chromium check starts with."""
    return CHROMIUM_FLAGS


@pytest.fixture(name="chromium_probe")
def _chromium_probe_fixture():
    """:func:`chromium_probe` as a fixture (test modules cannot import from conftest reliably:
    several conftest modules share that name)."""
    return chromium_probe


_PAGE_PROBE = """<!doctype html><html><head><meta charset="utf-8"></head><body>
<iframe id="page" src="{src}" style="width:1000px;height:1400px"></iframe>
<script>
var f = document.getElementById("page");
f.addEventListener("load", function () {{
  var d = f.contentDocument, out = {{}};
  var imgs = Array.prototype.slice.call(d.images);
  out.images = imgs.map(function (i) {{ return i.getAttribute("src"); }});
  out.broken = imgs.filter(function (i) {{ return !(i.complete && i.naturalWidth > 0); }})
                   .map(function (i) {{ return i.getAttribute("src"); }});
  out.rendered = d.body.dataset.rendered || "";
  out.js_error = d.body.dataset.jsError || "";
  out.plots = Array.prototype.slice.call(d.querySelectorAll(".js-plotly-plot")).map(
    function (p) {{
      return {{id: p.id, svg: p.querySelectorAll("svg.main-svg").length,
               canvas: p.querySelectorAll("canvas").length,
               traces: (p.data || []).length}};
    }});
  var pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
}});
</script></body></html>
"""


def chromium_probe(exe: str, page: Path, workdir: Path, timeout_s: float = 180.0) -> dict:
    """Load ``page`` in headless Chromium and report what rendered.

    A probe page beside ``page`` frames it (``--allow-file-access-from-files`` makes the frame
    readable) and, once it has loaded, lists every ``<img>`` and whether it decoded
    (``broken``: those with no natural width), the page's ``data-rendered`` / ``data-js-error``
    marks, and each plotly plot's drawn SVG layers, canvases and traces.

    Returns
    -------
    dict
        ``images``, ``broken``, ``rendered``, ``js_error``, ``plots`` (list of dicts).
    """
    import json
    import subprocess

    page = Path(page).resolve()
    probe = page.parent / "_ejecta_probe.html"
    probe.write_text(_PAGE_PROBE.format(src=page.name))
    try:
        cmd = [
            exe,
            *CHROMIUM_FLAGS,
            "--allow-file-access-from-files",
            f"--user-data-dir={Path(workdir) / 'chromium-probe-profile'}",
            "--virtual-time-budget=15000",
            "--dump-dom",
            probe.as_uri(),
        ]
        dom = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s).stdout
    finally:
        probe.unlink(missing_ok=True)
    start = dom.find('<pre id="probe">')
    if start < 0:
        raise AssertionError(f"the probe page did not report (page never loaded?): {dom[-1500:]}")
    body = dom[start + len('<pre id="probe">') : dom.find("</pre>", start)]
    import html as _html

    return json.loads(_html.unescape(body))
