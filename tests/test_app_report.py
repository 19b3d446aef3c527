"""Tests of codesign.app.report: the HTML report, read as text and opened in a headless browser.

The browser is the system's Chromium, driven over the DevTools protocol on a
pipe (``--remote-debugging-pipe``: JSON messages separated by NUL bytes on file
descriptors 3 and 4), so no websocket client and no network port are needed.
Console messages of level error, uncaught exceptions and failed or blocked
loads are collected per page; the images are checked decoded in the DOM and
visibly painted in a screenshot. Without Chromium the browser tests are skipped.
"""

from __future__ import annotations

import base64
import fcntl
import html
import io
import itertools
import json
import os
import select
import shutil
import signal
import subprocess
import time
from html.parser import HTMLParser
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import h5py
import numpy as np
import pytest
from conftest import tiny_results_copy
from matplotlib.image import imread
from problems import RUBBER
from test_app_figures import _write as write_whole_arm
from test_seed000 import CELL_HI, CELL_LO, _whole_arm

import gripper_topologies
from codesign.app.report import write_report
from codesign.cli import EXIT_BAD_INPUT, EXIT_OK, main
from codesign.model import GraspModel
from codesign.nlp import NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.results import FeasibilityRow, ResultsWriter
from codesign.scenario import CombinationSet, ForceStage

TINY = Path(__file__).parent / "data" / "tiny_fixture.toml"
CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium is not installed (the system package; .ci/run installs it)"
)

HOSTILE_NAME = '<script>alert("name")</script>'
HOSTILE_OBJECT = "<img src=x onerror=alert(2)>"
HOSTILE_TOML = 'name = "x"\n# </pre><script>alert(1)</script> & "quotes" \'too\'\n'
HOSTILE_TIMING = "<b onmouseover=alert(3)>t"
HOSTILE_REASON = '<iframe src="javascript:alert(4)">'


# ---------------------------------------------------------------------------
# a headless Chromium over the DevTools protocol on a pipe
# ---------------------------------------------------------------------------


class Browser:
    """One headless Chromium; :meth:`load` opens a page in a new tab and inspects it."""

    def __init__(self, executable: str, profile: Path):
        to_browser, self._in = os.pipe()  # Chromium reads fd 3
        self._out, from_browser = os.pipe()  # Chromium writes fd 4

        def child_fds():  # in the child, before exec: the pipe ends become fds 3 and 4
            r = fcntl.fcntl(to_browser, fcntl.F_DUPFD, 10)
            w = fcntl.fcntl(from_browser, fcntl.F_DUPFD, 10)
            os.dup2(r, 3)
            os.dup2(w, 4)

        args = [executable, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--hide-scrollbars", "--mute-audio",
                f"--user-data-dir={profile}", "--remote-debugging-pipe", "about:blank"]  # fmt: skip
        self.log = profile.with_suffix(".log")
        with self.log.open("wb") as err:
            self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=err, stderr=err,
                                         preexec_fn=child_fds, close_fds=False,
                                         start_new_session=True)  # fmt: skip
        os.close(to_browser)
        os.close(from_browser)
        self._buf, self._id, self._events = b"", 0, []
        self.version = self.send("Browser.getVersion")["product"]

    # ---- the protocol ----

    def _receive(self, timeout: float) -> dict:
        end = time.monotonic() + timeout
        while b"\0" not in self._buf:
            left = end - time.monotonic()
            if left <= 0 or not select.select([self._out], [], [], left)[0]:
                raise TimeoutError(f"chromium: no message within {timeout} s")
            chunk = os.read(self._out, 1 << 20)
            if not chunk:
                raise EOFError(f"chromium exited; its log: {self.log}")
            self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def send(self, method: str, params=None, session: str | None = None, timeout=60.0) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._in, json.dumps(msg).encode() + b"\0")
        while True:
            m = self._receive(timeout)
            if m.get("id") == self._id:
                if "error" in m:
                    raise RuntimeError(f"chromium: {method}: {m['error']}")
                return m["result"]
            self._events.append(m)

    def _wait_for(self, method: str, session: str, timeout=60.0) -> None:
        while not any(e.get("method") == method and e.get("sessionId") == session
                      for e in self._events):  # fmt: skip
            self._events.append(self._receive(timeout))

    def _drain(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        try:
            while (left := end - time.monotonic()) > 0:
                self._events.append(self._receive(left))
        except TimeoutError:
            pass

    # ---- a page ----

    def load(self, page: Path, width: int = 1280) -> dict:
        """Open ``page``; its errors, images (DOM state and box) and a full-page screenshot."""
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        sid = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for method in ("Runtime.enable", "Log.enable", "Page.enable"):
            self.send(method, session=sid)
        self.send("Emulation.setDeviceMetricsOverride", {"width": width, "height": 900,
                  "deviceScaleFactor": 1, "mobile": False}, session=sid)  # fmt: skip
        self.send("Page.navigate", {"url": page.resolve().as_uri()}, session=sid)
        self._wait_for("Page.loadEventFired", sid)
        self._drain(0.3)  # late console messages
        probe = """JSON.stringify({
            title: document.title,
            scripts: document.scripts.length,
            images: Array.from(document.images).map(i => {
                const r = i.getBoundingClientRect();
                return {complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,
                        x: r.left + scrollX, y: r.top + scrollY, w: r.width, h: r.height};
            }),
            text: document.body.innerText,
        })"""
        reply = self.send("Runtime.evaluate", {"expression": probe, "returnByValue": True},
                          session=sid)  # fmt: skip
        dom = json.loads(reply["result"]["value"])
        size = self.send("Page.getLayoutMetrics", session=sid)["cssContentSize"]
        clip = {"x": 0, "y": 0, "width": width, "height": size["height"], "scale": 1}
        shot = self.send("Page.captureScreenshot", {"format": "png", "clip": clip,
                         "captureBeyondViewport": True}, session=sid)["data"]  # fmt: skip
        events = [e for e in self._events if e.get("sessionId") == sid]
        self._events = [e for e in self._events if e.get("sessionId") != sid]
        self.send("Target.closeTarget", {"targetId": target})
        return {**dom, "errors": _errors(events), "screenshot": base64.b64decode(shot)}

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=10)
            self.proc.wait(10)
        except (OSError, EOFError, TimeoutError, RuntimeError, subprocess.TimeoutExpired):
            pass
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)  # the group this fixture started
                self.proc.wait(10)
            os.close(self._in)
            os.close(self._out)


def _errors(events: list[dict]) -> list[str]:
    """Console errors, uncaught exceptions and failed or blocked loads, one line each."""
    out = []
    for e in events:
        method, p = e.get("method"), e.get("params", {})
        if method == "Runtime.exceptionThrown":
            d = p["exceptionDetails"]
            out.append(f"uncaught: {d.get('exception', {}).get('description') or d['text']}")
        elif method == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
            words = [str(a.get("value", a.get("description"))) for a in p["args"]]
            out.append(f"console.{p['type']}: {' '.join(words)}")
        elif method == "Log.entryAdded" and p["entry"]["level"] == "error":
            entry = p["entry"]
            out.append(f"{entry['source']}: {entry['text']} {entry.get('url', '')}".strip())
    return out


def _pixels(png: bytes) -> np.ndarray:
    """Grey levels in [0, 1] of a PNG."""
    a = imread(io.BytesIO(png))
    return a[..., :3].mean(axis=-1) if a.ndim == 3 else a


def _painted(grey: np.ndarray) -> bool:
    """Not blank: some dark ink and real contrast."""
    return grey.size > 0 and float(np.mean(grey < 0.5)) > 0.002 and float(np.std(grey)) > 0.05


# ---------------------------------------------------------------------------
# results files
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_results(tiny_results_file, tmp_path_factory) -> Path:
    """The tiny study run end to end (one design, two dimension cells): the session's, copied."""
    return tiny_results_copy(tiny_results_file, tmp_path_factory.mktemp("report"))


@pytest.fixture(scope="module")
def tiny_report(tiny_results) -> Path:
    return write_report(tiny_results)


@pytest.fixture(scope="module")
def arm_report(tmp_path_factory) -> Path:
    """A whole-arm design with PD gains and a stored kps-kds map (tests/test_app_figures.py)."""
    model, problem, comb = _whole_arm()
    result = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0)).solve(
        comb, CELL_LO, CELL_HI
    )
    assert result.success, result.message
    path = write_whole_arm(tmp_path_factory.mktemp("arm") / "arm.h5", (model, comb, result))
    return write_report(path)


def _write_by_hand(path: Path, name: str, toml: str, obj: str, timing: str, *,
                   rows: int | None = None, fail: str | None = None) -> Path:  # fmt: skip
    """A file without designs: one object, its combinations, two cells, ``rows`` work units.

    ``fail``: raise inside the writer with this message (status ``failed: ...``);
    otherwise the file is left ``running`` (no ``complete()``).
    """
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=0.01), RUBBER)
    pairs = np.array(list(itertools.permutations(range(6), 2)))
    m, k = pairs.shape
    zeros = np.zeros((m, k))
    stage = ForceStage(
        feasible=np.ones(m, bool), status=np.full(m, "optimal"), reason=np.full(m, "feasible"),
        f_n=zeros + 5.0, f_t=zeros, forces=np.zeros((m, k, 2)), objective=np.full(m, 50.0),
        dn=zeros + 1e-3, slopes=zeros, pad_centres=np.zeros((m, k, 2)),
        approach=np.zeros((m, k, 2)), mu_eff=0.6,
    )  # fmt: skip
    lower = np.array([[-0.2, -0.2, -0.2, -0.2], [0.0, -0.2, -0.2, -0.2]])
    upper = np.array([[0.0, 0.2, 0.2, 0.2], [0.2, 0.2, 0.2, 0.2]])
    units = [(j, c) for j in range(m) for c in range(2)][: (2 * m if rows is None else rows)]
    try:
        with ResultsWriter(path, toml, name) as out:
            out.write_object(obj, Ellipse(0.06, 0.04).sample(6), mass=0.2, inertia=1e-4,
                             pose=(0.0, 0.0, 0.0))  # fmt: skip
            out.write_combinations(obj, CombinationSet(pairs, np.ones(m, bool),
                                                       ("feasible",) * m), stage)  # fmt: skip
            out.start_feasibility(model, lower, upper, (2, 1, 1, 1))
            statuses = ("Solve_Succeeded", HOSTILE_REASON, HOSTILE_REASON)
            out.append_feasibility(
                FeasibilityRow(obj, j, c, j % 3 == 0, statuses[j % 3], solve_time=0.01)
                for j, c in units
            )
            out.write_timings({timing: 1.5})
            if fail is not None:
                raise RuntimeError(fail)
    except RuntimeError as exc:
        assert str(exc) == fail
    return path


@pytest.fixture(scope="module")
def hostile_report(tmp_path_factory) -> Path:
    path = _write_by_hand(tmp_path_factory.mktemp("hostile") / "hostile.h5", HOSTILE_NAME,
                          HOSTILE_TOML, HOSTILE_OBJECT, HOSTILE_TIMING,
                          fail=f"interrupted {HOSTILE_REASON}")  # fmt: skip
    return write_report(path)


# ---------------------------------------------------------------------------
# the page as text
# ---------------------------------------------------------------------------


class _Tags(HTMLParser):
    """Every start tag with its attributes."""

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def _tags(text: str) -> list[tuple[str, dict]]:
    parser = _Tags()
    parser.feed(text)
    return parser.tags


def test_the_report_goes_next_to_the_results_file_and_holds_study_designs_units_and_timings(
    tiny_results, tiny_report
):
    assert tiny_report == tiny_results.with_name("tiny_report.html")
    text = tiny_report.read_text(encoding="utf-8")
    assert "<title>tiny_fixture (complete) — codesign report</title>" in text
    assert "Incomplete results" not in text
    assert html.escape(TINY.read_text(), quote=True) in text  # the verbatim study TOML
    for header in ("decay rate <span class=unit>[1/s]</span>",
                   "pad1_x <span class=unit>[m]</span>", "pad2_y <span class=unit>[m]</span>",
                   "criterion margin <span class=unit>[-]</span>",
                   "wall time <span class=unit>[s]</span>"):  # fmt: skip
        assert header in text
    assert 'class="badge ok">verified</span>' in text and "design0" in text
    assert "56 × 2" in text and "112 / 112" in text  # combinations × cells, units stored
    assert "Solve_Succeeded × 38" in text
    for stage in ("nlp", "refine", "simulate", "total"):
        assert f"<td>{stage}</td>" in text


def test_the_report_is_self_contained_every_figure_a_decodable_png_data_uri(tiny_report):
    tags = _tags(tiny_report.read_text(encoding="utf-8"))
    urls = [a[k] for _, a in tags for k in ("src", "href", "srcset", "data") if k in a]
    assert urls and all(u.startswith(("data:image/png;base64,", "#")) for u in urls), urls
    assert not [t for t, _ in tags if t in ("script", "link", "iframe", "object", "embed")]
    images = [a["src"] for t, a in tags if t == "img"]
    assert len(images) == 4  # the grasp, its simulation, the coverage of the cells, the regions
    for uri in images:
        grey = _pixels(base64.b64decode(uri.split(",", 1)[1]))
        assert grey.shape[0] > 200 and grey.shape[1] > 200 and _painted(grey)


@pytest.mark.slow
def test_gains_and_maps_are_reported_with_their_units(arm_report):
    text = arm_report.read_text(encoding="utf-8")
    for header in ("kps <span class=unit>[N·m/rad]</span>",
                   "kdas <span class=unit>[N·m·s/rad]</span>",
                   "link1_length <span class=unit>[m]</span>"):  # fmt: skip
        assert header in text
    assert "<td>best_kps_kds</td><td>best</td><td>kps [N·m/rad], kds [N·m·s/rad]</td>" in text
    assert 'class="badge ok">verified</span>' in text
    alts = [a["alt"] for t, a in _tags(text) if t == "img"]
    assert alts[0].startswith("design best: kpas = ") and "N·m/rad" in alts[0]
    assert alts[1].startswith("design best: criterion margin m = ")
    assert alts[2:] == ["design best: criterion and exact decay rate along kpas",
                        "ellipse: feasible grasps in the best cell; link1_length ∈ [0.45, 0.625] m",
                        "coverage: ellipse"]  # fmt: skip


def _plot_titles(results: Path, out: Path, monkeypatch) -> dict[str, list[str]]:
    """The texts each figure of ``codesign plot`` shows as a title, read off the figure."""
    from matplotlib.figure import Figure

    from codesign.app import write_figures

    titles: dict[str, list[str]] = {}
    save = Figure.savefig

    def recording(fig, fname, *args, **kwargs):
        texts = [fig._suptitle.get_text()] if fig._suptitle is not None else []
        texts += [ax.get_title() for ax in fig.axes]
        titles[Path(fname).stem] = ["; ".join(t.splitlines()) for t in texts if t]
        return save(fig, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", recording)
    write_figures(results, out, formats=("png",))
    return titles


@pytest.mark.slow
@pytest.mark.parametrize("report", ["tiny_report", "arm_report"])
def test_the_reports_figures_are_codesign_plots_figures_captioned_with_their_titles(
    report, request, tmp_path, monkeypatch
):
    page = request.getfixturevalue(report)
    (results,) = [p for p in page.parent.glob("*.h5")]
    titles = _plot_titles(results, tmp_path, monkeypatch)
    alts = [a["alt"] for t, a in _tags(page.read_text(encoding="utf-8")) if t == "img"]
    groups = ("map", "design", "regions", "coverage")  # the report's sections, in order
    stems = [s for g in groups for s in titles if s.split("_", 1)[0] == g]
    assert len(alts) == len(stems) == len(titles) > 0
    for alt, stem in zip(alts, stems, strict=True):
        assert alt in titles[stem], (stem, alt, titles[stem])


@needs_chromium
@pytest.mark.parametrize("report", ["tiny_report", "arm_report"])
def test_the_page_loads_in_chromium_without_console_errors_and_shows_its_figures(
    browser, report, request, tmp_path
):
    path = request.getfixturevalue(report)
    page = browser.load(path)
    assert page["errors"] == []
    assert page["title"].endswith("(complete) — codesign report")
    assert page["scripts"] == 0
    assert len(page["images"]) == path.read_text(encoding="utf-8").count("<img ") >= 3
    shot = _pixels(page["screenshot"])
    (tmp_path / "report.png").write_bytes(page["screenshot"])  # to look at when it fails
    for img in page["images"]:
        assert img["complete"] and img["width"] > 200 and img["height"] > 200, img
        assert img["w"] > 200 and img["h"] > 150, img  # laid out at a readable size
        y, x = round(img["y"]), round(img["x"])
        box = shot[y : y + round(img["h"]), x : x + round(img["w"])]
        assert box.shape[0] > 150 and _painted(box), img  # painted, not an empty frame
    for words in ("Designs", "Verification of each design", "Feasibility", "Timings",
                  "Study file"):  # fmt: skip
        assert words in page["text"]


@needs_chromium
def test_the_browser_check_sees_console_errors_failed_images_and_blocked_content(
    browser, tiny_report, tmp_path
):
    """The negative control of the test above, on the report's own Content-Security-Policy."""
    bad = tmp_path / "bad.html"
    bad.write_text('<!DOCTYPE html><title>bad</title><img src="missing.png">'
                   '<script>console.error("boom"); undefinedFunction();</script>')  # fmt: skip
    page = browser.load(bad)
    assert any("console.error: boom" in e for e in page["errors"]), page["errors"]
    assert any(e.startswith("uncaught:") and "undefinedFunction" in e for e in page["errors"])
    assert any("missing.png" in e for e in page["errors"])
    assert page["images"][0]["width"] == 0
    injected = tmp_path / "injected.html"
    text = tiny_report.read_text(encoding="utf-8")
    injected.write_text(text.replace("<main>", '<main><script>document.title = "ran"</script>'
                                     '<img src="http://127.0.0.1:9/x.png">'))  # fmt: skip
    page = browser.load(injected)
    assert page["title"] != "ran"  # the page's policy runs no script ...
    blocked = [e for e in page["errors"] if "Content Security Policy" in e]
    assert len(blocked) >= 2, page["errors"]  # ... and loads nothing from outside


def test_strings_from_the_file_are_html_escaped(hostile_report):
    text = hostile_report.read_text(encoding="utf-8")
    for raw in (HOSTILE_NAME, HOSTILE_OBJECT, HOSTILE_TOML.splitlines()[1], HOSTILE_TIMING,
                HOSTILE_REASON):  # fmt: skip
        assert raw not in text
        assert html.escape(raw, quote=True) in text
    tags = _tags(text)
    assert not [t for t, _ in tags if t in ("script", "iframe", "b")]
    assert not [(t, a) for t, a in tags for k in a if k.startswith("on")]
    assert all(a["src"].startswith("data:image/png;base64,") for t, a in tags if t == "img")


def test_an_incomplete_file_says_so_at_the_top_and_a_file_without_designs_says_so(
    tmp_path, hostile_report
):
    path = _write_by_hand(tmp_path / "running.h5", "half", 'name = "half"\n', "ellipse", "nlp",
                          rows=13)  # fmt: skip
    page = write_report(path, tmp_path / "out" / "half.html")
    assert page == tmp_path / "out" / "half.html"
    text = page.read_text(encoding="utf-8")
    banner = text.index("<div class=banner role=alert>Incomplete results")
    assert banner < text.index('<section id="designs">')
    assert "“running” — the run is still running or was interrupted" in text
    assert "No designs are stored (yet: the run is incomplete)." in text
    assert "13 / 60" in text and "13 of 60 stored" in text
    failed = hostile_report.read_text(encoding="utf-8")
    assert "Incomplete results" in failed and "the run failed" in failed
    assert "No designs are stored" in failed


@needs_chromium
def test_the_hostile_and_the_incomplete_pages_load_without_errors(browser, hostile_report):
    page = browser.load(hostile_report)
    assert page["errors"] == []
    assert page["scripts"] == 0
    assert page["title"].startswith(HOSTILE_NAME)  # shown as text, not run
    assert HOSTILE_OBJECT in page["text"] and "Incomplete results" in page["text"]
    assert page["images"] and all(i["complete"] and i["width"] > 0 for i in page["images"])


def test_a_design_that_no_longer_rebuilds_is_reported_failed_and_the_other_figures_remain(
    tiny_results, tmp_path
):
    path = tmp_path / "changed.h5"
    shutil.copy(tiny_results, path)
    with h5py.File(path, "r+") as f:  # the study as edited after the run: another G
        f.attrs["study_toml"] = f.attrs["study_toml"].replace("G = 0.5e6", "G = 0.6e6")
    text = write_report(path).read_text(encoding="utf-8")
    assert 'class="badge bad">failed</span>' in text
    assert "Kp rebuilt from the file differs from the stored Kp" in text
    assert "The figures of the designs could not be drawn" in text
    alts = [a["alt"] for t, a in _tags(text) if t == "img"]
    assert [a.split(";")[0] for a in alts] == ["ellipse: feasible grasps in the best cell",
                                               "coverage: ellipse"]  # fmt: skip
    assert "decay rate from the stored D, Kp, Kd" in text  # still recomputed from the matrices


# ---------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------


def test_cli_report_writes_the_page_and_prints_its_path(hostile_report, tmp_path, capsys):
    results = hostile_report.with_name("hostile.h5")
    out = tmp_path / "page.html"
    assert main(["report", str(results), "--out", str(out)]) == EXIT_OK
    assert capsys.readouterr().out.strip() == str(out)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


@pytest.mark.parametrize("kind", ["missing", "not hdf5", "foreign hdf5"])
def test_cli_report_of_a_missing_or_foreign_file_exits_2_with_one_line(kind, tmp_path, capsys):
    path = tmp_path / "x.h5"
    if kind == "not hdf5":
        path.write_text("not a results file\n")
    elif kind == "foreign hdf5":
        with h5py.File(path, "w") as f:
            f["data"] = [1.0, 2.0]
    assert main(["report", str(path)]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1
    assert err.startswith("codesign report: error: ")
    assert not path.with_name("x_report.html").exists()
