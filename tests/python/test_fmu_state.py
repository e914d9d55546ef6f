"""FMU states: fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate and their serialization.

A restored state must reproduce the continuation bit for bit (==, not approx): the FMU is
deterministic and a state holds everything the next steps depend on (model states, inputs,
parameters, time, internal grid). The serialized form is framed (magic, version, GUID, CRC-32
checksum); anything truncated, corrupted or foreign must be refused with fmi2Error and a log
message.
"""

import math
import struct
import zlib

import numpy as np
import pytest
from ctypes import byref, c_size_t, create_string_buffer
from fmpy.fmi2 import fmi2FMUstate, fmi2LastSuccessfulTime

from ieha_support import ERROR, OK

OUTPUTS = [
    "rod.position",
    "rod.velocity",
    "rod.force",
    "carriage.eccentricity",
    "carriage.velocity",
    "carriage.p_a",
    "carriage.p_b",
    "pump.flow",
    "cylinder.p_a",
    "cylinder.p_b",
    "distributor.position",
]
H = 1e-4
N = 500  # 50 ms of 0.1 ms steps
T_SAVE = N * H
X0 = -4.75e-4  # the Fig. 2.9 step, -0.95*Emax
X1 = 3.0e-4  # the command is reversed 10 ms after the save point, so the continuation
K_SWITCH = 100  # exercises an input change and a distributor switch


def start(s):
    s.initialize({"spool.position": X0})
    r = s.step_through([H] * N, OUTPUTS)
    return r["time"][-1]


def continuation(s, t0):
    """The 50 ms after the save point, with the input schedule applied on the way. Returns
    the outputs at every communication point (bit patterns, for exact comparison)."""
    assert s.set_value("spool.position", X0) == OK
    first = s.step_through([H] * K_SWITCH, OUTPUTS, t0=t0)
    assert s.set_value("spool.position", X1) == OK
    second = s.step_through([H] * (N - K_SWITCH), OUTPUTS, t0=first["time"][-1])
    data = np.vstack([np.column_stack([first[o] for o in OUTPUTS]),
                      np.column_stack([second[o] for o in OUTPUTS])])
    return data, second["time"][-1]


def assert_bit_identical(a, b):
    assert a.shape == b.shape
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), (
        f"{np.count_nonzero(a != b)} values differ; largest difference {np.max(np.abs(a - b))}"
    )


def serialize(s, state):
    """fmi2SerializedFMUstateSize + fmi2SerializeFMUstate, statuses checked."""
    size = c_size_t()
    assert s.call("fmi2SerializedFMUstateSize", state, byref(size)) == OK, s.log_text()
    buffer = create_string_buffer(size.value)
    assert s.call("fmi2SerializeFMUstate", state, buffer, size) == OK, s.log_text()
    return buffer.raw


def deserialize(s, data):
    """Status of fmi2DeSerializeFMUstate, and the new state."""
    state = fmi2FMUstate()
    buffer = create_string_buffer(data, size=len(data))
    status = s.call("fmi2DeSerializeFMUstate", buffer, len(data), byref(state))
    return status, state


@pytest.fixture(scope="module")
def saved(make_module_slave):
    """One run to 50 ms, its serialized state there, and the 50 ms that follow."""
    s = make_module_slave("origin")
    t = start(s)
    state = s.fmu.getFMUstate()
    at_save = s.get_reals(OUTPUTS)
    data = serialize(s, state)
    reference, t_end = continuation(s, t)
    return {"slave": s, "state": state, "bytes": data, "at_save": at_save,
            "reference": reference, "t": t, "t_end": t_end}


def test_set_fmu_state_replays_bit_identically(make_slave):
    s = make_slave()
    t = start(s)
    state = s.fmu.getFMUstate()
    at_save = s.get_reals(OUTPUTS)
    first, t_end = continuation(s, t)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == t_end
    assert s.call("fmi2SetFMUstate", state) == OK, s.log_text()
    # Time, inputs and outputs are those of the save point again.
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == t
    assert s.get_reals(["spool.position"]) == [X0]
    assert s.get_reals(OUTPUTS) == at_save
    second, _ = continuation(s, t)
    assert_bit_identical(first, second)
    # The state stays valid after use: a second replay is identical too.
    assert s.call("fmi2SetFMUstate", state) == OK
    third, _ = continuation(s, t)
    assert_bit_identical(first, third)
    s.fmu.freeFMUstate(state)
    assert not s.errors(), s.log_text()


def test_get_fmu_state_into_an_existing_state_overwrites_it(make_slave):
    s = make_slave()
    t = start(s)
    state = s.fmu.getFMUstate()
    reference, t_end = continuation(s, t)
    # Reuse the same fmi2FMUstate: it now holds the end of the run.
    assert s.call("fmi2GetFMUstate", byref(state)) == OK
    at_end = s.get_reals(OUTPUTS)
    assert s.call("fmi2Reset") == OK
    assert s.call("fmi2SetFMUstate", state) == OK
    assert s.get_reals(OUTPUTS) == at_end
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == t_end
    assert s.do_step(t_end, H) == OK


def test_serialized_state_replays_in_the_same_instance(saved):
    s = saved["slave"]
    status, state = deserialize(s, saved["bytes"])
    assert status == OK, s.log_text()
    assert s.call("fmi2SetFMUstate", state) == OK
    assert s.get_reals(OUTPUTS) == saved["at_save"]
    again, _ = continuation(s, saved["t"])
    assert_bit_identical(saved["reference"], again)
    # Serializing a deserialized state gives the same bytes (no hidden, unsaved part).
    assert serialize(s, state) == saved["bytes"]
    assert serialize(s, saved["state"]) == saved["bytes"]


def test_serialized_state_replays_in_a_second_instance(make_slave, saved):
    """Into a fresh instance (only instantiated, never initialized): the state carries the
    parameters, the time and the instance's place in the state machine."""
    other = make_slave("second")
    status, state = deserialize(other, saved["bytes"])
    assert status == OK, other.log_text()
    assert other.call("fmi2SetFMUstate", state) == OK, other.log_text()
    assert other.fmu.getRealStatus(fmi2LastSuccessfulTime) == saved["t"]
    assert other.get_reals(OUTPUTS) == saved["at_save"]
    again, _ = continuation(other, saved["t"])
    assert_bit_identical(saved["reference"], again)
    assert not other.errors(), other.log_text()


def test_state_carries_parameters(make_slave):
    """A state taken with non-default parameters restores them in an instance that has the
    defaults."""
    a = make_slave("a")
    a.initialize({"spool.position": X0, "load.mass": 2.5, "pump.pistons": 10})
    for i in range(10):
        assert a.do_step(i * H, H) == OK
    data = serialize(a, a.fmu.getFMUstate())
    b = make_slave("b")
    status, state = deserialize(b, data)
    assert status == OK and b.call("fmi2SetFMUstate", state) == OK
    assert b.get_reals(["load.mass"]) == [2.5]
    assert b.fmu.getInteger(b.vrs(["pump.pistons"])) == [10]
    for i in range(10, 20):
        assert a.do_step(i * H, H) == OK and b.do_step(i * H, H) == OK
    assert a.get_reals(OUTPUTS) == b.get_reals(OUTPUTS)


def test_restoring_a_state_recovers_from_the_error_state(make_slave):
    """FMI 2.0: after fmi2Error the simulation may be restarted from a stored FMU state."""
    s = make_slave()
    t = start(s)
    state = s.fmu.getFMUstate()
    reference, _ = continuation(s, t)
    assert s.set_value("spool.position", math.nan) == ERROR
    assert s.do_step(reference.shape[0] * H + t, H) == ERROR  # Error state: no stepping
    assert s.call("fmi2SetFMUstate", state) == OK, s.log_text()
    again, _ = continuation(s, t)
    assert_bit_identical(reference, again)


def corruptions(data, guid):
    """(name, buffer, a word the refusal should mention)."""
    out = [
        ("empty", b"", "truncated"),
        ("header only", data[:12], "truncated"),
        ("half", data[: len(data) // 2], "truncated"),
        ("last byte missing", data[:-1], "truncated"),
        ("one byte too many", data + b"\0", "trailing"),
        ("foreign bytes", b"this is not an FMU state of any kind" * 4, "magic"),
    ]
    for name, i in [("magic", 0), ("format version", 8), ("GUID", 14), ("middle", len(data) // 2),
                    ("payload end", len(data) - 5), ("checksum", len(data) - 1)]:
        b = bytearray(data)
        b[i] ^= 0x10
        out.append((f"bit flip in {name}", bytes(b), None))
    # A well-formed state of another model: the GUID replaced, the checksum recomputed (the
    # frame ends with the CRC-32 of everything before it, zlib's, see snapshot.rs).
    g = guid.encode()
    assert data.count(g) == 1
    # One hex digit of the GUID changed: the same length, another model.
    forged_guid = g[:1] + (b"0" if g[1:2] != b"0" else b"1") + g[2:]
    other = data.replace(g, forged_guid)
    other = other[:-4] + struct.pack("<I", zlib.crc32(other[:-4]))
    out.append(("state of another model (valid checksum)", other, "GUID"))
    return out


def test_corrupted_buffers_are_refused(make_slave, saved, model_description):
    cases = corruptions(saved["bytes"], model_description.guid)
    problems = []
    for name, data, word in cases:
        s = make_slave("corrupt")
        status, state = deserialize(s, data)
        errors = s.errors()
        if status != ERROR:
            problems.append(f"{name}: status {status}")
        elif not errors or "fmi2DeSerializeFMUstate" not in errors[-1].message:
            problems.append(f"{name}: no log message naming fmi2DeSerializeFMUstate:\n{s.log_text()}")
        elif word and word not in errors[-1].message:
            problems.append(f"{name}: message does not say '{word}': {errors[-1].message}")
        elif state.value is not None:
            problems.append(f"{name}: a state was returned")
        s.free()
    assert not problems, "\n".join(problems)


def test_every_single_bit_flip_is_refused(make_slave, saved):
    """Cheap to do exhaustively on the first 64 bytes (magic, version, GUID) and a stride of
    the rest: each must be refused, never silently accepted."""
    data = saved["bytes"]
    s = make_slave("flips")
    accepted = []
    positions = list(range(min(64, len(data)))) + list(range(64, len(data), 7))
    for i in positions:
        for bit in range(8):
            b = bytearray(data)
            b[i] ^= 1 << bit
            status, state = deserialize(s, bytes(b))
            if status != ERROR:
                accepted.append((i, bit))
            assert s.call("fmi2Reset") == OK  # leave the Error state for the next attempt
    assert not accepted, f"accepted corrupted buffers (byte, bit): {accepted[:10]}"


def test_freeing_a_state_twice_is_refused(make_slave):
    s = make_slave()
    start(s)
    state = s.fmu.getFMUstate()
    stale = fmi2FMUstate(state.value)  # the same pointer, kept by a careless master
    assert s.call("fmi2FreeFMUstate", byref(state)) == OK
    assert state.value is None, "fmi2FreeFMUstate sets *FMUstate to NULL"
    # A NULL state is ignored (FMI 2.0: "If a null pointer is provided, the call is ignored").
    assert s.call("fmi2FreeFMUstate", byref(state)) == OK
    assert not s.errors()
    # The freed pointer itself is refused, without a crash, with a message.
    assert s.call("fmi2FreeFMUstate", byref(stale)) == ERROR
    assert "fmi2FreeFMUstate" in s.errors()[-1].message
    # And it cannot be restored either.
    assert s.call("fmi2SetFMUstate", stale) == ERROR
    assert "fmi2SetFMUstate" in s.errors()[-1].message


def test_state_of_another_instance_is_refused(make_slave):
    a, b = make_slave("a"), make_slave("b")
    start(a)
    b.initialize()
    state = a.fmu.getFMUstate()
    assert b.call("fmi2SetFMUstate", state) == ERROR
    assert "fmi2SetFMUstate" in b.errors()[-1].message
    assert not a.errors()
    # The portable way between instances is serialization.
    status, mine = deserialize(b, serialize(a, state))
    assert status == OK
    assert b.call("fmi2SetFMUstate", mine) == OK
    assert b.get_reals(OUTPUTS) == a.get_reals(OUTPUTS)


# The model's first 6 states, in the order of src/model/ieha.rs (state::*), readable as
# outputs; the last two, the cylinder chambers' liquid contents, follow them.
STATE_OUTPUTS = [
    "carriage.eccentricity",
    "carriage.velocity",
    "carriage.p_a",
    "carriage.p_b",
    "rod.position",
    "rod.velocity",
]
STATES = 8


class LayoutChanged(LookupError):
    """The forged-state test cannot find the state vector: the serialized layout changed."""


def state_vector(s, data):
    """Where the state vector is in a serialized state, and its values. It is found by its
    content: postcard writes a Vec<f64> as a varint length and the little-endian doubles,
    and its first six states are readable as outputs."""
    prefix = bytes([STATES]) + struct.pack("<6d", *s.get_reals(STATE_OUTPUTS))
    if data.count(prefix) != 1:
        raise LayoutChanged("state vector not found once in the serialized state")
    i = data.index(prefix)
    return i, list(struct.unpack_from(f"<{STATES}d", data, i + 1))


def forge_state_vector(s, data, values):
    """A well-framed buffer (right GUID, lengths and checksum) whose state vector is replaced
    by `values`."""
    i, current = state_vector(s, data)
    blob = bytes([len(current)]) + struct.pack(f"<{len(current)}d", *current)
    new = bytes([len(values)]) + struct.pack(f"<{len(values)}d", *values)
    (guid_len,) = struct.unpack_from("<H", data, 10)
    at = 12 + guid_len + 4  # magic, format, GUID length, GUID, state version, payload length
    (payload_len,) = struct.unpack_from("<Q", data, at)
    if at + 8 + payload_len + 4 != len(data):
        raise LayoutChanged("frame layout changed")
    body = data[:i] + new + data[i + len(blob):-4]
    body = body[:at] + struct.pack("<Q", payload_len + len(new) - len(blob)) + body[at + 8:]
    return body + struct.pack("<I", zlib.crc32(body))


def test_forged_state_with_a_valid_vector_is_accepted(make_slave):
    """Control for the next test, so that its refusals come from the content, not from the
    framing: re-framing the unchanged vector gives the very bytes, and a vector with the rod
    1 mm further on, re-framed, is deserialized and set by another instance, which then
    reports that rod position."""
    s = make_slave()
    start(s)
    data = serialize(s, s.fmu.getFMUstate())
    vector = state_vector(s, data)[1]
    assert forge_state_vector(s, data, vector) == data
    moved = list(vector)
    moved[STATE_OUTPUTS.index("rod.position")] += 1e-3
    other = make_slave("receiver")
    other.initialize()
    status, state = deserialize(other, forge_state_vector(s, data, moved))
    assert status == OK, other.log_text()
    assert other.call("fmi2SetFMUstate", state) == OK, other.log_text()
    assert other.get_reals(["rod.position"]) == [moved[STATE_OUTPUTS.index("rod.position")]]


@pytest.mark.parametrize(
    "forge",
    [
        pytest.param(lambda v: v[:7], id="seven-states"),
        pytest.param(lambda v: [float("nan")] + list(v[1:]), id="nan-state"),
        # Chamber A's liquid content: 2e9 m3 in a chamber of cubic centimetres.
        pytest.param(lambda v: list(v[:6]) + [2e9] + list(v[7:]), id="pressure-beyond-physics"),
    ],
)
def test_state_with_a_wrong_dimension_is_refused(make_slave, forge):
    """A well-framed (right GUID, valid checksum) but inconsistent payload must be refused (by
    fmi2DeSerializeFMUstate or at the latest by fmi2SetFMUstate) with fmi2Error and a message,
    never reach the model and panic there."""
    s = make_slave()
    start(s)
    data = serialize(s, s.fmu.getFMUstate())
    forged = forge_state_vector(s, data, forge(state_vector(s, data)[1]))
    other = make_slave("receiver")
    other.initialize()
    status, state = deserialize(other, forged)
    if status == OK:
        status = other.call("fmi2SetFMUstate", state)
    assert status == ERROR, "an inconsistent state was accepted"
    assert other.errors() and "FMUstate" in other.errors()[-1].message
    other.call("fmi2GetReal", *_one_real(other, "rod.position"))
    internal = [r.message for r in other.log if "internal error" in r.message]
    assert not internal, internal


def _one_real(s, name):
    from ctypes import c_double, c_uint

    return (c_uint * 1)(s.variables[name].valueReference), 1, (c_double * 1)()
