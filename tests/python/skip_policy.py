"""The skips the suite may take, in one place; any other skip fails the session.

A skipped test is a test that did not run, and pytest exits 0 on it. This plugin (loaded by
conftest.py) collects every skip, at collection and at run time, and turns a skip that is not
listed in EXPECTED_SKIPS, by test and by reason, into a failed session with a section naming
it. An xfail is not a skip (pytest.ini makes xfails strict).
"""

import pytest

# Test (a file, or file::function) -> the exact reason its skip gives. A skip of a listed test
# for another reason is unexpected too.
EXPECTED_SKIPS = {
    # cargo xtask memcheck runs the suite under valgrind, which cannot follow the sweep's
    # worker processes (valgrind sets GLIBCXX_FORCE_NEW and GLIBCPP_FORCE_NEW, the sign).
    "test_sweep.py": "under valgrind: the sweep's FMU runs are in untraced worker processes",
    # Only outside a checkout (an FMU tested without its sources): there is no source to hash.
    "test_validation.py::test_guid_is_the_content_hash_of_the_source_description":
        "modelDescription source not available",
}

_skipped = []


def skip_reason(report):
    """The reason a skip report gives, without pytest's "Skipped: " prefix."""
    longrepr = report.longrepr
    text = longrepr[2] if isinstance(longrepr, tuple) and len(longrepr) == 3 else str(longrepr)
    return text.removeprefix("Skipped: ")


def is_expected(nodeid, reason):
    """Whether EXPECTED_SKIPS lists the test of `nodeid` (its path's last part) with `reason`."""
    name = nodeid.rsplit("/", 1)[-1]
    return any((name == test or name.startswith(test + "::")) and reason == why
               for test, why in EXPECTED_SKIPS.items())


def unexpected_skips():
    return [(r.nodeid, skip_reason(r)) for r in _skipped if not is_expected(r.nodeid, skip_reason(r))]


def pytest_collectreport(report):
    if report.skipped:
        _skipped.append(report)


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _skipped.append(report)


def pytest_sessionfinish(session, exitstatus):
    if unexpected_skips() and session.exitstatus in (pytest.ExitCode.OK, pytest.ExitCode.NO_TESTS_COLLECTED):
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter):
    unexpected = unexpected_skips()
    if unexpected:
        terminalreporter.section("unexpected skips (not in tests/python/skip_policy.py)", red=True)
        for nodeid, reason in unexpected:
            terminalreporter.write_line(f"unexpected skip: {nodeid}: {reason}")
