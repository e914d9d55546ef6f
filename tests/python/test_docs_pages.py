"""The README and docs/ against the code: the quick-start snippets run and print what they say,
the interface tables name real variables with their units and defaults, the numbers the model
page quotes from the step demo are what the demo prints, links resolve, and no page carries
history (dates, issue numbers)."""

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, re.S)


@pytest.mark.parametrize("index", range(len(python_blocks(README))))
def test_each_readme_python_snippet_prints_what_its_comment_says(index, fmu_path):
    block = python_blocks(README)[index]
    expected = [c.strip() for c in re.findall(r"print\(.*\)\s*#\s*(.+)", block)]
    assert expected, "a snippet shows its output in a comment after its print"
    code = block.replace("target/fmu/ieha.fmu", str(fmu_path))
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == expected


def glance_rows():
    """(variable, unit, default) of the README's interface tables; a cell may name several
    variables, with as many units."""
    section = README.split("## The interface at a glance", 1)[1].split("\n## ", 1)[0]
    rows = []
    for header, body in re.findall(r"\| variable \|(.*?)\n\|---.*?\n((?:\|.*\n)+)", section):
        columns = [c.strip() for c in header.strip(" |").split("|")]
        for line in body.splitlines():
            cells = dict(zip(["variable", *columns], [c.strip() for c in line.strip(" |").split("|")]))
            names = re.findall(r"`([^`]+)`", cells["variable"])
            units = [u.strip() for u in cells["unit"].split(",")] if "unit" in cells else [None] * len(names)
            for name, unit in zip(names, units, strict=True):
                rows.append((name, unit, cells.get("default")))
    return rows


def test_the_interface_tables_are_the_model_description(variables):
    rows = glance_rows()
    assert len(rows) >= 25, rows
    for name, unit, default in rows:
        assert name in variables, f"README names {name}, which is not a variable"
        v = variables[name]
        if unit is not None:
            declared = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
            if v.type == "Boolean":
                assert unit == "Boolean", name
            else:
                assert unit == (declared or "1"), f"{name}: README says {unit}, the XML {declared}"
        if default is not None:
            assert v.causality == "parameter", name
            assert math.isclose(float(default), float(v.start), rel_tol=0, abs_tol=0), f"{name}: {default} vs {v.start}"


def test_every_option_is_in_the_options_table(variables):
    options = {n for n, v in variables.items() if v.causality == "parameter" and v.type == "Integer"}
    assert options <= {name for name, _, _ in glance_rows()}


def test_the_model_page_quotes_what_the_step_demo_prints(fmu_path, tmp_path):
    run = subprocess.run(
        [sys.executable, "examples/step_demo.py", str(fmu_path), "--out", str(tmp_path / "step.png")],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert run.returncode == 0, run.stderr
    printed = re.findall(r"(\d+\.\d+ (?:ms|cm/s|bar))", run.stdout)
    assert len(printed) >= 8, run.stdout
    model = (ROOT / "docs/model.md").read_text()
    quoted = {"0.80 ms", "3.97 cm/s", "1.701 bar", "1.98 cm/s", "0.443 bar"}
    assert quoted <= set(printed), f"the demo printed {printed}"
    for number in quoted:
        assert number in model, f"docs/model.md does not quote {number}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_resolve(page):
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
        if "://" not in target:
            assert (page.parent / target).exists(), f"{page.name} links {target}, which does not exist"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_no_page_carries_history(page):
    text = page.read_text()
    assert not re.search(r"\bissue \d+", text, re.I), "issue numbers mean nothing to a reader"
    assert not re.search(r"\b20\d\d-[01]\d-[0-3]\d\b", text), "dates belong in CHANGELOG.md"
    if page.name != "performance.md":  # which says the commit its figures come from
        assert not re.search(r"\bcommit [0-9a-f]{7,}\b", text), "commit hashes belong in CHANGELOG.md"


def test_the_readme_stays_a_guide():
    assert len(README.encode()) <= 15 * 1024
