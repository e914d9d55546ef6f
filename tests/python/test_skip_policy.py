"""skip_policy.py: a skip it does not list fails the session, with its name and reason; a
listed skip with its listed reason passes. Each case is a pytest run of its own on a file
written here (the plugin loaded with -p, nothing of this suite's conftest)."""

import os
import subprocess
import sys
from pathlib import Path

from skip_policy import EXPECTED_SKIPS

HERE = Path(__file__).resolve().parent


def run_pytest(directory, filename, body):
    (directory / filename).write_text("import pytest\n\n" + body)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "skip_policy", filename],
        cwd=directory, env=env, capture_output=True, text=True, timeout=120,
    )


def test_an_unlisted_skip_fails_the_session_and_is_named(tmp_path):
    r = run_pytest(tmp_path, "test_other.py", "def test_quiet():\n    pytest.skip('no tool here')\n")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "unexpected skip: test_other.py::test_quiet: no tool here" in r.stdout, r.stdout


def test_a_skip_at_collection_is_caught_too(tmp_path):
    r = run_pytest(tmp_path, "test_module.py", "pytest.importorskip('no_such_module_here')\n\ndef test_x():\n    pass\n")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "unexpected skip: test_module.py" in r.stdout, r.stdout


def test_a_listed_skip_passes_but_not_for_another_reason(tmp_path):
    reason = EXPECTED_SKIPS["test_sweep.py"]
    listed = run_pytest(tmp_path, "test_sweep.py", f"def test_a():\n    pytest.skip({reason!r})\n")
    assert listed.returncode == 0, listed.stdout + listed.stderr
    other = run_pytest(tmp_path, "test_sweep.py", "def test_a():\n    pytest.skip('something else')\n")
    assert other.returncode == 1, other.stdout + other.stderr


def test_an_xfail_is_not_a_skip(tmp_path):
    r = run_pytest(tmp_path, "test_x.py", "@pytest.mark.xfail(strict=True)\ndef test_a():\n    assert False\n")
    assert r.returncode == 0, r.stdout + r.stderr
