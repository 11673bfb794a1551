"""The documentation site builds under --strict, its marked examples run, README's links resolve."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from docs_examples import DOCS, MARK, REPO, all_runnable, runnable_blocks

pytest.importorskip("mkdocs", reason="the docs extra (in the test extra) is not installed")


def _build(config: Path, site: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)],
                          cwd=config.parent, capture_output=True, text=True, env=env, timeout=600)


def test_site_builds_strict(tmp_path):
    done = _build(REPO / "mkdocs.yml", tmp_path / "site")
    assert done.returncode == 0, done.stderr[-4000:]
    for page in ("index.html", "onboard/index.html", "api/spec/index.html"):
        assert (tmp_path / "site" / page).is_file(), page
    # The API reference is rendered from the docstrings, not left as ::: lines.
    api = (tmp_path / "site" / "api" / "spec" / "index.html").read_text(encoding="utf-8")
    assert 'id="arq_bench.spec.loader.load_spec"' in api and ":::" not in api


def test_a_broken_link_fails_the_strict_build(tmp_path):
    """The check above can fail: the same site with one link to a missing page does not build."""
    copy = tmp_path / "repo"
    copy.mkdir()
    shutil.copy(REPO / "mkdocs.yml", copy / "mkdocs.yml")
    shutil.copytree(DOCS, copy / "docs")
    shutil.copytree(REPO / "arq_bench", copy / "arq_bench", ignore=shutil.ignore_patterns("paper_arq", "__pycache__"))
    page = copy / "docs" / "workspace.md"
    page.write_text(page.read_text(encoding="utf-8") + "\nSee [nowhere](no_such_page.md).\n", encoding="utf-8")
    done = _build(copy / "mkdocs.yml", tmp_path / "site")
    assert done.returncode != 0
    assert "no_such_page.md" in done.stderr


def test_the_onboard_example_is_marked_runnable():
    blocks = runnable_blocks(DOCS / "onboard.md")
    assert blocks and "RecoverySupervisor" in blocks[0]


def test_every_python_block_of_the_docs_is_marked_or_said_not_to_run():
    """A ```python block is either run by the test below or says why not (<!-- test: skip ... -->)."""
    for page in sorted(DOCS.rglob("*.md")):
        text = page.read_text(encoding="utf-8")
        for m in re.finditer(r"^```python\n", text, re.M):
            before = text[:m.start()].rstrip().rsplit("\n", 1)[-1]
            shown = text[m.start():m.start() + 60]
            assert before == MARK or before.startswith("<!-- test: skip"), f"{page.name}: {shown!r}"


_RUNNABLE = all_runnable()


@pytest.mark.parametrize("where,index,code", _RUNNABLE, ids=[f"{w}#{i}" for w, i, _ in _RUNNABLE])
def test_docs_example_runs(where, index, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # whatever an example writes lands here; outside a workspace it flies the packaged ARQ
    exec(compile(code, f"{where} (python block {index})", "exec"), {"__name__": "__docs_example__"})


_LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")


def test_every_relative_link_in_the_readme_is_a_file():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    targets = [t for t in _LINK.findall(text) if not re.match(r"[a-z]+:", t) and not t.startswith("#")]
    assert targets, "README.md links to no page of docs/"
    missing = [t for t in targets if not (REPO / t.split("#", 1)[0]).is_file()]
    assert not missing, missing


def test_every_page_the_readme_table_links_is_in_the_site_nav():
    nav = (REPO / "mkdocs.yml").read_text(encoding="utf-8")
    for target in _LINK.findall((REPO / "README.md").read_text(encoding="utf-8")):
        if target.startswith("docs/") and target.endswith(".md"):
            assert target.removeprefix("docs/") in nav, target
