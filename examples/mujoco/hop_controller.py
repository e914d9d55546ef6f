"""The monopod FMU's hop controller (fmus/monopod/src/lib.rs, `Controller`), line for line in
Python: the controller is compiled into that FMU and reads the FMU's own body state, so a
MuJoCo host cannot call it; this copy reads what MuJoCo senses instead. Its parameters are
the monopod FMU's (`parameters()` reads their start values from its model description).

Phases, as `controller.phase` numbers them: 0 flight, 1 stance going down, 2 push, 3 hold,
4 spool over (held), 5 retract, 6 idle, 7 charge (storage strategy). Every spool command is
a smootherstep ramp of `controller.ramp`.
"""

from dataclasses import dataclass

FLIGHT, STANCE_DOWN, PUSH, HOLD, SPOOL_OVER, RETRACT, IDLE, CHARGE = range(8)
PASSIVE, NORMAL, STORAGE = range(3)

# The monopod FMU's parameters the controller uses, by their names there.
NAMES = {"mode": "controller.mode", "spool": "controller.spool", "hold_spool": "controller.hold_spool",
         "push": "controller.push", "ramp": "controller.ramp", "charge_pressure": "controller.charge_pressure"}


def parameters(monopod_fmu, mode):
    """The controller's parameters: the start values of the monopod FMU's, with `mode`."""
    from fmpy import read_model_description

    start = {v.name: v.start for v in read_model_description(str(monopod_fmu)).modelVariables}
    par = {key: float(start[name]) for key, name in NAMES.items()}
    par["mode"] = int(mode)
    return par


@dataclass
class Ramp:
    """A smootherstep command 6s^5 - 15s^4 + 10s^3 from `start_value` to `to`."""

    start: float = 0.0
    duration: float = 0.0
    start_value: float = 0.0
    to: float = 0.0

    def value(self, t):
        s = 1.0 if self.duration <= 0.0 else min(max((t - self.start) / self.duration, 0.0), 1.0)
        return self.start_value + (self.to - self.start_value) * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)

    def done(self, t):
        return t >= self.start + self.duration - 1e-12


@dataclass
class Sensed:
    """What the controller sees: the contact (and whether it ended just now), the rod [m, m/s],
    the body's velocity [m/s], Rp's pressure [Pa]."""

    time: float
    contact: bool
    takeoff: bool
    rod_position: float
    rod_velocity: float
    body_velocity: float
    accumulator_pressure: float


class HopController:
    """Drives the IEHA's spool.position and storage.active through the phases above."""

    def __init__(self, par, contact, rod_position):
        self.par = par
        self.phase = STANCE_DOWN if contact else FLIGHT
        self.spool = Ramp()
        self.storage = par["mode"] == PASSIVE
        self.push_origin = rod_position
        self.charged = False
        self.hops = 0
        self.contact = contact

    def command(self, t, target, duration):
        self.spool = Ramp(t, duration, self.spool.value(t), target)

    def update(self, t, contact, rod_position, rod_velocity, body_velocity, accumulator_pressure):
        """The controller after a step ending at `t` (the monopod FMU's `control`)."""
        touchdown, takeoff = contact and not self.contact, not contact and self.contact
        self.contact = contact
        if touchdown:
            self.hops += 1
        ramp = self.par["ramp"]
        if self.par["mode"] == PASSIVE:
            self.storage, self.spool = True, Ramp()
            self.phase = STANCE_DOWN if contact else FLIGHT
        elif touchdown and self.phase not in (STANCE_DOWN, PUSH, HOLD):
            self.phase = STANCE_DOWN
            self.command(t, 0.0, ramp)
            self.charged = False
        else:
            self.advance(Sensed(t, contact, takeoff, rod_position, rod_velocity, body_velocity, accumulator_pressure))

    def advance(self, now):
        """The next phase where the current one's end condition holds, and its spool command."""
        t, par, ramp = now.time, self.par, self.par["ramp"]
        if self.phase in (FLIGHT, IDLE):
            if par["mode"] == STORAGE and not now.contact and self.spool.done(t):
                self.storage = True
                if not self.charged and now.accumulator_pressure < par["charge_pressure"]:
                    self.phase = CHARGE
                    self.command(t, par["spool"], ramp)
        elif self.phase == CHARGE:
            if now.accumulator_pressure >= par["charge_pressure"]:
                self.phase, self.charged = IDLE, True
                self.command(t, 0.0, ramp)
        elif self.phase == STANCE_DOWN:
            if self.storage and self.spool.done(t) and self.spool.to == 0.0:
                self.storage = False
            if not now.contact:
                self.phase = FLIGHT
            elif not self.storage and now.body_velocity >= 0.0:
                self.phase, self.push_origin = PUSH, now.rod_position
                self.command(t, -par["spool"], ramp)
        elif self.phase == PUSH:
            # The stopping ramp still runs about ydot * ramp / 2.
            travelled = now.rod_position - self.push_origin
            if now.takeoff or travelled >= par["push"] - 0.5 * max(now.rod_velocity, 0.0) * ramp:
                self.phase = HOLD
                self.command(t, -par["hold_spool"], ramp)
        elif self.phase == HOLD:
            if not now.contact:
                self.phase, self.storage = SPOOL_OVER, True
                self.command(t, 0.02 * par["spool"], ramp)
        elif self.phase == SPOOL_OVER:
            if self.spool.done(t):
                self.phase, self.storage = RETRACT, False
                self.command(t, par["spool"], ramp)
        elif self.phase == RETRACT:
            # A stopping ramp of two ramps runs about |ydot| * ramp.
            if now.rod_position - self.push_origin <= max(-now.rod_velocity, 0.0) * ramp and self.spool.done(t):
                self.phase = IDLE
                self.command(t, 0.0, 2.0 * ramp)
