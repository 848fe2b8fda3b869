"""The documentation a reader of the repository follows: every relative link of README.md and
docs/*.md reaches an existing file and heading, and nothing cites the design notes that live
outside the repository (PHYSICS.md, MODEL.md, VALIDATION.md) as if they were in it."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", ROOT / "benchmarks" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")
# a bare citation of a design note; "shared/design/NAME.md" (saying where it lives) is not one
BARE_NOTE = re.compile(r"(?<!shared/design/)\b(PHYSICS|MODEL|VALIDATION|ARCHITECTURE)\.md\b")


def heading_anchors(text: str) -> set[str]:
    """GitHub's anchors of the Markdown headings of ``text``."""
    out = set()
    for line in text.splitlines():
        m = re.match(r"^#+\s+(.*)", line)
        if m:
            title = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower())
            out.add(title.replace(" ", "-"))
    return out


def broken_links(path: Path) -> list[str]:
    bad = []
    for link in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+:", link):
            continue
        target, _, anchor = link.partition("#")
        dest = (path.parent / target) if target else path
        if not dest.exists():
            bad.append(f"{link}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in heading_anchors(dest.read_text()):
            bad.append(f"{link}: no such heading")
    return bad


def test_anchor_rule_on_known_headings():
    text = "## 3. Reference runs of LF_DEM\n## Fitting jamming points (`susp fit`)\n## The paper's claims\n"
    assert heading_anchors(text) == {"3-reference-runs-of-lf_dem", "fitting-jamming-points-susp-fit",
                                     "the-papers-claims"}


def test_broken_links_are_found(tmp_path):
    page = tmp_path / "a.md"
    (tmp_path / "b.md").write_text("# Units\n")
    page.write_text("[ok](b.md#units) [gone](c.md) [wrong](b.md#system) [web](https://example.org)\n")
    assert broken_links(page) == ["c.md: no such file", "b.md#system: no such heading"]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_reach_their_target(path):
    assert broken_links(path) == []


def test_physics_model_and_validation_targets_are_in_the_repository():
    for name in ("physics.md", "model.md", "validation_targets.md"):
        text = (ROOT / "docs" / name).read_text()
        assert "Where th" in text and "design notes" in text, name  # each says where it departs from them


def project_files() -> list[Path]:
    """Every file of the project, not of what lives beside it in the checkout: hidden folders
    (.git, .venv, caches), __pycache__, and build output are skipped without being walked."""
    skip = {"__pycache__", "build", "dist", "node_modules"}
    out = []
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames if not d.startswith(".") and d not in skip
                       and not d.endswith(".egg-info")]
        out.extend(Path(dirpath) / f for f in filenames)
    return out


def test_project_files_skip_the_environment_and_keep_the_sources():
    files = {p.relative_to(ROOT).as_posix() for p in project_files()}
    assert {"README.md", "susp_cli/cli.py", "tests/test_docs.py", "configs/quick.yaml"} <= files
    assert not any(f.startswith((".venv/", ".git/")) or "/__pycache__/" in f for f in files)


def test_no_bare_citation_of_the_design_notes():
    files = [p for p in project_files() if p.suffix in (".py", ".md", ".yaml", ".sh", ".toml")
             and "data" not in p.relative_to(ROOT).parts[:2]]
    hits = []
    for p in files:
        for k, line in enumerate(p.read_text(errors="replace").splitlines(), 1):
            if BARE_NOTE.search(line) and p.name != "test_docs.py":
                hits.append(f"{p.relative_to(ROOT)}:{k}: {line.strip()}")
    assert hits == []
