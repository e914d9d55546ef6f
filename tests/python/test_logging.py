"""Logging through the host's callback.

Status messages (errors, warnings, discarded steps) are always on; the debug categories
logCalls and logEvents follow loggingOn at instantiation and fmi2SetDebugLogging. Every
category used is declared in LogCategories. The logger is a printf-style C function: a
message must be passed already formatted, with '%' escaped as '%%', so that the host prints
exactly the text the FMU meant.
"""

import math
from ctypes import c_char_p

import pytest

from ieha_support import DEBUG_CATEGORIES, DISCARD, ERROR, OK, STATUS_CATEGORIES, printf

H = 1e-4


@pytest.fixture(scope="module")
def declared(model_description):
    return [c.name for c in model_description.logCategories]


def exercise(s, with_discard=True):
    """A run that touches most code paths: initialization, steps, FMU states, a refused call,
    a reset and (optionally) a discarded step."""
    s.initialize({"spool.position": -4.75e-4}, stop_time=0.5)
    for i in range(10):
        assert s.do_step(i * H, H) == OK
    state = s.fmu.getFMUstate()
    assert s.call("fmi2SetFMUstate", state) == OK
    s.fmu.freeFMUstate(state)
    assert s.set_value("load.mass", 1.0) == ERROR  # fixed parameter after initialization
    assert s.call("fmi2Reset") == OK
    if with_discard:
        # Explicit RK4 at 1e-4 s diverges within a few ms: a discarded step.
        s.initialize({"spool.position": -4.75e-4, "solver.method": 1})
        t, status = 0.0, OK
        while status == OK and t < 0.05:
            status = s.do_step(t, H)
            t += H
        assert status == DISCARD
        assert s.call("fmi2Terminate") == OK


def test_declared_categories(declared):
    for c in STATUS_CATEGORIES + DEBUG_CATEGORIES:
        assert c in declared, f"{c} is not declared in LogCategories"


def test_logging_off_only_status_messages_arrive(make_slave):
    s = make_slave(logging_on=False)
    exercise(s)
    categories = {r.category for r in s.log}
    assert categories <= set(STATUS_CATEGORIES), f"debug messages with loggingOn=false: {categories}"
    # ...and the status messages did arrive: the refused setReal and the discarded step.
    assert any(r.status == ERROR and "fmi2SetReal" in r.message for r in s.log), s.log_text()
    assert any(r.status == DISCARD and r.category == "logStatusDiscard" for r in s.log), s.log_text()


def test_logging_on_at_instantiation_turns_on_the_debug_categories(make_slave):
    s = make_slave("verbose", logging_on=True)
    exercise(s, with_discard=False)
    calls = s.records(category="logCalls")
    events = s.records(category="logEvents")
    assert any("fmi2Instantiate" in r.message and "verbose" in r.message for r in events), s.log_text()
    assert any("fmi2ExitInitializationMode" in r.message for r in events)
    assert any("fmi2Reset" in r.message for r in events)
    assert any(r.message.startswith("fmi2DoStep(") for r in calls)
    assert all(r.status == OK for r in calls + events)


def test_set_debug_logging_with_no_categories_switches_the_debug_categories(make_slave):
    s = make_slave(logging_on=False)
    s.initialize()
    assert s.do_step(0.0, H) == OK
    assert not s.log
    assert s.call("fmi2SetDebugLogging", 1, 0, None) == OK
    assert s.do_step(H, H) == OK
    calls = s.records(category="logCalls")
    assert len(calls) == 1 and "fmi2DoStep" in calls[0].message, s.log_text()
    assert "communicationStepSize=0.0001" in calls[0].message
    # Off again.
    s.fmu.setDebugLogging(False, [])
    n = len(s.log)
    assert s.do_step(2 * H, H) == OK
    assert len(s.log) == n
    # Status messages stay on whatever the debug setting.
    assert s.do_step(0.0, H) == ERROR
    assert s.log[-1].category == "logStatusError"


def test_set_debug_logging_with_a_category_switches_only_that_one(make_slave):
    s = make_slave(logging_on=False)
    s.fmu.setDebugLogging(True, ["logCalls"])
    s.initialize()  # would log logEvents messages, if that category were on
    assert s.do_step(0.0, H) == OK
    assert s.records(category="logCalls"), s.log_text()
    assert not s.records(category="logEvents"), s.log_text()
    s.fmu.setDebugLogging(True, ["logEvents"])
    assert s.call("fmi2Terminate") == OK
    assert any("fmi2Terminate" in r.message for r in s.records(category="logEvents")), s.log_text()


def test_unknown_category_is_an_error(make_slave, declared):
    s = make_slave()
    categories = (c_char_p * 2)(b"logCalls", b"logEverything")
    assert s.call("fmi2SetDebugLogging", 1, 2, categories) == ERROR
    message = s.errors()[-1].message
    assert "fmi2SetDebugLogging" in message and "logEverything" in message, message
    # The message lists the declared categories, and nothing was switched on.
    assert all(c in message for c in declared)
    assert s.call("fmi2Reset") == OK
    s.initialize()
    assert s.do_step(0.0, H) == OK
    assert not s.records(category="logCalls"), "logCalls was switched on by the refused call"


def test_only_declared_categories_are_used(make_slave, declared):
    s = make_slave(logging_on=True)
    exercise(s)
    s.set_value("spool.position", math.nan)  # Terminated: refused
    used = {r.category for r in s.log}
    assert used <= set(declared), f"undeclared categories: {used - set(declared)}"
    # Each status goes with its category.
    expected = {ERROR: "logStatusError", DISCARD: "logStatusDiscard"}
    for r in s.log:
        if r.status in expected:
            assert r.category == expected[r.status], r
        else:
            assert r.status == OK and r.category in DEBUG_CATEGORIES, r


def test_every_message_is_a_safe_printf_format(make_slave):
    """No message holds an unescaped conversion: a C host formatting it would read variadic
    arguments that were never passed."""
    s = make_slave(logging_on=True)
    exercise(s)
    for r in s.log:
        printf(r.message)  # raises on an unescaped '%s', '%d', ...


def test_percent_in_a_message_arrives_intact(make_slave):
    """The unknown category name is echoed in the error message: with '%' and printf
    conversions in it, the host must print exactly that name after formatting."""
    s = make_slave("pct")
    name = "100% wrong %s %d %n %%"
    categories = (c_char_p * 1)(name.encode())
    assert s.call("fmi2SetDebugLogging", 1, 1, categories) == ERROR
    raw = s.errors()[-1].message
    assert "%%" in raw, f"'%' is not escaped: {raw!r}"
    assert f"'{name}'" in printf(raw), printf(raw)


def test_percent_in_the_instance_name_and_guid(make_slave, model_description):
    """Text the host chose (instance name, GUID) is echoed in messages, escaped too; the
    instanceName argument itself is not a format and arrives as given."""
    name = "ieha %s 50%"
    s = make_slave(name, logging_on=True)
    first = s.log[0]
    assert first.instance == name
    assert name in printf(first.message), first.message

    wrong = "{%d-not-a-guid-100%}"
    bad = make_slave("bad %d", guid=wrong, instantiate=False)
    with pytest.raises(Exception):
        bad.fmu.instantiate(callbacks=bad.callbacks)
    message = bad.errors()[-1].message
    assert wrong in printf(message), message
    assert bad.errors()[-1].instance == "bad %d"
