"""tests/README.md's table of the numbers the docs quote: each phrase is in its page, each
constant in its test, and the phrase's number is the constant's (a "%" phrase the constant
times 100, a "ms" phrase times 1000), to the phrase's precision. So a doc that changes a
number, or a test that changes its constant, fails here until the other follows."""

import ast
import re

import pytest

from ieha_support import REPOSITORY

README = REPOSITORY / "tests" / "README.md"
NUMBER = re.compile(r"(\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?)\s*(%|ms\b|J\b)?")
SCALE = {"%": 100.0, "ms": 1e3}


def rows():
    """(page, phrase, test file, constant) of each row of the table."""
    out = []
    for line in README.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0].startswith("`docs/"):
            phrase = re.fullmatch(r'"(.+)"', cells[1])
            assert phrase, f"tests/README.md: the phrase is not quoted: {line}"
            out.append((cells[0].strip("`"), phrase.group(1), cells[2].strip("`"), cells[3].strip("`")))
    return out


ROWS = rows()


def constant(path, name):
    """The literal value of `const NAME: T = ...;` (Rust) or `NAME = ...` (Python) in `path`."""
    text = (REPOSITORY / path).read_text(encoding="utf-8")
    if path.endswith(".rs"):
        found = re.findall(rf"\bconst {name}: [^=]+= ([^;]+);", text)
    else:
        found = re.findall(rf"^{name} = (.+?)\s*(?:#.*)?$", text, flags=re.MULTILINE)
    assert len(found) == 1, f"{path}: {name} is defined {len(found)} times"
    literal = found[0].replace("_", "")
    return float(ast.literal_eval(literal))


def quoted(phrase):
    """The number of `phrase`, its unit and its decimals."""
    m = NUMBER.search(phrase)
    assert m, f"no number in {phrase!r}"
    text, unit = m.group(1).replace(",", ""), m.group(2) or ""
    mantissa = text.split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return float(text), unit, decimals, "e" in text


def test_the_table_has_rows():
    assert len(ROWS) >= 5, ROWS


@pytest.mark.parametrize("page, phrase, test, name", ROWS, ids=[r[3] for r in ROWS])
def test_each_quoted_number_is_its_tests_constant(page, phrase, test, name):
    text = " ".join((REPOSITORY / page).read_text(encoding="utf-8").split())
    assert phrase in text, f"{page} no longer says {phrase!r}"
    value = constant(test, name)
    number, unit, decimals, exponent = quoted(phrase)
    expected = value * SCALE.get(unit, 1.0)
    if exponent:
        assert expected == pytest.approx(number, rel=1e-12), f"{page}: {phrase!r}, {test}: {name} = {value}"
    else:
        assert round(expected, decimals) == pytest.approx(number, abs=1e-9), (
            f"{page} says {phrase!r}, {test} has {name} = {value}")
