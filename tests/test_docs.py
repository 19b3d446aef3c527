"""The documentation site: built, linked, complete, and readable in a browser.

The tests read the site ``make docs`` builds (``docs/_build/html``); a session
fixture builds it first (warnings as errors, every gallery example run) unless the
last complete build is newer than every source under ``docs/``, ``examples/``,
``codesign/``, ``gripper_topologies/``, ``results/README.md`` and the studies.
``.ci/run`` runs ``make docs`` before ``make test``, so CI reuses its build.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SITE = DOCS / "_build" / "html"
STAMP = SITE / ".complete"  # written by `make docs` (and by the fixture) after a clean build
SOURCES = (DOCS, ROOT / "examples", ROOT / "codesign", ROOT / "gripper_topologies",
           ROOT / "studies", ROOT / "results" / "README.md", ROOT / "pyproject.toml")  # fmt: skip
GENERATED = (DOCS / "_build", DOCS / "auto_examples", DOCS / "reference" / "generated")


def _newest_source() -> float:
    newest = 0.0
    for source in SOURCES:
        files = [source] if source.is_file() else source.rglob("*")
        for f in files:
            if (
                f.is_file()
                and "__pycache__" not in f.parts
                and not any(f.is_relative_to(g) for g in GENERATED)
            ):
                newest = max(newest, f.stat().st_mtime)
    return newest


@pytest.fixture(scope="session")
def site() -> Path:
    """The built site, rebuilt when a source is newer than the last complete build."""
    if STAMP.is_file() and STAMP.stat().st_mtime > _newest_source():
        return SITE
    if importlib.util.find_spec("sphinx") is None:
        pytest.skip("sphinx is not installed (the 'docs' extra; `make` installs it)")
    STAMP.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q", "-b", "html",
           str(DOCS), str(SITE)]  # fmt: skip
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, f"the docs build failed:\n{done.stderr[-4000:]}"
    STAMP.touch()
    return SITE


def _text(page: Path) -> str:
    """The page's visible text, tags stripped and whitespace collapsed."""
    raw = re.sub(r"<(script|style)\b.*?</\1>", " ", page.read_text(), flags=re.S)
    return " ".join(re.sub(r"<[^>]+>", " ", raw).split()).replace("&quot;", '"')


# ---------------------------------------------------------------------------
# internal links
# ---------------------------------------------------------------------------


class _Links(HTMLParser):
    """The ids a page defines and the local links (href, src) it makes."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key):
                self.ids.add(a[key])
        for key in ("href", "src"):
            value = a.get(key)
            if value and not urlsplit(value).scheme and not value.startswith("//"):
                self.links.append(value)


def broken_links(root: Path) -> list[str]:
    """Every link between the pages under ``root`` whose file or anchor does not exist."""
    pages: dict[Path, _Links] = {}
    for page in root.rglob("*.html"):
        if "_static" in page.relative_to(root).parts:  # the theme's templates, not pages
            continue
        parser = _Links()
        parser.feed(page.read_text(errors="replace"))
        pages[page.resolve()] = parser
    broken = []
    for page, parser in pages.items():
        for link in parser.links:
            parts = urlsplit(link)
            target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{page.relative_to(root.resolve())}: {link} (no such file)")
            elif (
                parts.fragment
                and target in pages
                and unquote(parts.fragment) not in pages[target].ids
            ):
                broken.append(f"{page.relative_to(root.resolve())}: {link} (no such anchor)")
    return broken


def test_link_checker_finds_a_missing_page_and_a_missing_anchor(tmp_path):
    a = '<a href="b.html#here">ok</a><a href="b.html#gone">x</a><img src="pic.png">'
    (tmp_path / "a.html").write_text(a + '<a href="https://example.org/">external</a>')
    (tmp_path / "b.html").write_text('<h1 id="here">b</h1><a href="c.html">c</a>')
    assert sorted(broken_links(tmp_path)) == [
        "a.html: b.html#gone (no such anchor)",
        "a.html: pic.png (no such file)",
        "b.html: c.html (no such file)",
    ]


@pytest.mark.slow
def test_built_site_has_no_broken_internal_link(site):
    assert broken_links(site) == []


# ---------------------------------------------------------------------------
# the references are complete
# ---------------------------------------------------------------------------


def _study_tables() -> dict[str, tuple[str, ...]]:
    """Every table of a study file and the keys the loader accepts in it, from the specs."""
    from codesign import study

    def keys(cls, drop=()):
        init = [f.name for f in dataclasses.fields(cls) if f.init and f.name not in drop]
        initvars = [n for n, t in cls.__annotations__.items() if "InitVar" in str(t)]
        return tuple(init + initvars)

    return {
        "object": keys(study.ObjectSpec),
        "contact": keys(study.ContactSpec),
        "gripper": keys(study.GripperSpec, drop=("dimensions",)),
        "gripper.dimensions.<name>": keys(study.DimensionSpec, drop=("name",)),
        "control": keys(study.ControlSpec),
        "loads": keys(study.LoadsSpec),
        "search": keys(study.SearchSpec),
        "solver": keys(study.SolverSpec, drop=("options",)),
        "maps": keys(study.MapsSpec),
        "output": keys(study.OutputSpec),
    }


def _sections(page: Path) -> dict[str, str]:
    """The text of each ``<section>`` of a page by its first heading."""
    html = page.read_text()
    out = {}
    for m in re.finditer(r"<h[1-3][^>]*>(.*?)</h[1-3]>(.*?)(?=<h[1-3]|\Z)", html, re.S):
        title = " ".join(re.sub(r"<[^>]+>", " ", m.group(1)).split()).rstrip("#").strip()
        out[title] = m.group(2)
    return out


def test_every_study_key_appears_in_its_table_of_the_schema_page(site):
    sections = _sections(site / "reference" / "study.html")
    for table, keys in _study_tables().items():
        title = f"[{table}]".replace("<", "&lt;").replace(">", "&gt;")
        assert title in sections, f"no section {title} in the schema page"
        for key in keys:
            assert f'<span class="pre">{key}</span>' in sections[title], f"{table}.{key}"
    top = sections["Top-level keys"]
    assert '<span class="pre">name</span>' in top and '<span class="pre">description</span>' in top


def _toml_keys(table: dict, prefix: str = ""):
    """The dotted keys of a parsed study, without the free-form tables' own keys."""
    for key, value in table.items():
        where = f"{prefix}.{key}" if prefix else key
        if isinstance(value, list) and value and isinstance(value[0], dict):
            value = value[0]  # [[object]]
        if isinstance(value, dict) and where not in ("gripper.options", "gripper.fixed"):
            yield from _toml_keys(value, where)
        elif not key.startswith("ipopt."):  # IPOPT's own options are passed verbatim
            yield prefix, key


def test_every_key_of_the_shipped_studies_is_in_the_schema_page(site):
    import tomllib

    text = (site / "reference" / "study.html").read_text()
    for path in sorted((ROOT / "studies").glob("*.toml")):
        for prefix, key in _toml_keys(tomllib.loads(path.read_text())):
            if prefix.startswith("gripper.dimensions"):
                prefix = "gripper.dimensions.<name>"
            assert f'<span class="pre">{key}</span>' in text, f"{path.name}: {prefix}.{key}"


def test_every_cli_verb_and_option_appears_in_the_cli_reference(site):
    from codesign.cli import build_parser

    page = site / "reference" / "cli.html"
    html, text = page.read_text(), _text(page)
    parser = build_parser()
    verbs = next(a for a in parser._actions if hasattr(a, "choices") and a.choices).choices
    assert {"run", "show", "plot", "report", "export", "map", "plan", "check"} <= set(verbs)
    for verb, sub in verbs.items():
        assert f'id="cli-{verb}"' in html, verb
        assert f"codesign {verb}" in text, verb
        for action in sub._actions:
            for option in action.option_strings:
                assert option in text, f"{verb} {option}"


def test_every_object_shape_and_its_keys_are_in_the_objects_tutorial(site):
    from codesign.study import SHAPES
    from codesign.study._tables import _SHAPE_KEYS  # the table ObjectSpec checks against

    rows = re.findall(r"<tr[^>]*>(.*?)</tr>", (site / "guide" / "objects.html").read_text(), re.S)
    for shape in SHAPES:
        row = next((r for r in rows if f"&quot;{shape}&quot;" in r or f'"{shape}"' in r), None)
        assert row is not None, f"no row for shape {shape!r}"
        for key in _SHAPE_KEYS[shape]:
            assert f'<span class="pre">{key}</span>' in row, f"{shape}: {key}"


def test_every_gallery_example_ran_and_its_figures_are_on_its_page(site):
    examples = sorted((ROOT / "examples").glob("plot_*.py"))
    assert len(examples) >= 6
    for example in examples:
        page = site / "auto_examples" / f"{example.stem}.html"
        assert page.is_file(), example.name
        images = re.findall(rf'src="[^"]*sphx_glr_{example.stem}_\d+\.png"', page.read_text())
        assert images, f"{example.name}: no figure on its page"


def test_every_public_module_has_an_api_page(site):
    from codesign import SUBPACKAGES

    for name in SUBPACKAGES:
        assert (site / "reference" / "generated" / f"codesign.{name}.html").is_file(), name
    assert (site / "reference" / "generated" / "gripper_topologies.html").is_file()


def test_no_page_cites_a_paper_by_number_or_the_private_notes(site):
    bad = re.compile(r"\bseeds? 0\d\d\b|MODEL\.md|model notes", re.I)
    for page in site.rglob("*.html"):
        if "_modules" in page.parts:  # highlighted source; the docstrings are checked below
            continue
        found = bad.findall(_text(page))
        assert not found, f"{page.relative_to(site)}: {found}"
    for path in (ROOT / "README.md", ROOT / "results" / "README.md",
                 *sorted((ROOT / "studies").glob("*.toml"))):  # fmt: skip
        assert not bad.findall(path.read_text()), path.name


def test_the_bibliography_gives_the_titles_and_authors_of_the_texts(site):
    text = _text(site / "bibliography.html")
    for title in ("On the Mechanics of Natural Compliance in Frictional Contacts",
                  "Grasp planning for a reconfigurable parallel robot",
                  "Model-Based Automatic Generation of Grasping Regions"):  # fmt: skip
        assert title in text
    for author in ("M. Riedel", "M. Nefzi", "B. Corves", "D. A. Bloss"):
        assert author in text


def test_readme_hello_world_is_the_gallery_example_the_build_runs():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Hello world\n.*?```python\n(.*?)```", readme, re.S).group(1)
    example = (ROOT / "examples" / "plot_hello_world.py").read_text()
    code = example[example.index("import gripper_topologies") : example.index("# %%")]
    assert block.strip() == code.strip()
    assert len(block.strip().splitlines()) < 40


# ---------------------------------------------------------------------------
# in a browser
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("page", ["index.html", "guide/results.html"])
def test_page_renders_in_chromium_without_console_errors(site, browser, page):
    import io

    import numpy as np
    from matplotlib.image import imread

    shown = browser.load(site / page)
    assert shown["errors"] == []
    assert "codesign" in shown["title"]
    assert len(shown["text"]) > 500
    for image in shown["images"]:
        assert image["complete"] and image["width"] > 0, image
    pixels = imread(io.BytesIO(shown["screenshot"]))
    assert pixels.shape[0] > 500 and np.std(pixels[..., :3]) > 0.05  # text on a background
