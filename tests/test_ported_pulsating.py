"""The fused standing-valve steppers against the general one on a pulsating source.

tests/test_hydraulics_cycle.py holds the fused retract/closed steppers equal to the
five-path one with a steady source; there the source's frequency is never used, and a
mutant that ran the retract stepper's source at 1.5× its frequency survived.  Here the
source pulses (the default 0.2 MPa at 15 Hz) over two of its periods.
"""

import pytest

from hydraulics import CLOSED, LinearCircuit, RotaryCircuit, ValveRamp
from hydraulics.ported import _general_stepper, ported_stepper
from rammer_mj import load_config


@pytest.mark.parametrize("circuit", [LinearCircuit, RotaryCircuit])
@pytest.mark.parametrize("where", ["retract", "closed"])
def test_standing_valve_steppers_follow_the_pulsating_source(circuit, where):
    cfg = load_config()
    assert cfg["source.pressure_amplitude"] > 0 and cfg["source.pulsation_frequency"] > 0
    a, b = circuit.from_config(cfg), circuit.from_config(cfg)
    a.reset(1.0e6, 3.0e6)
    b.reset(1.0e6, 3.0e6)
    ramp = ValveRamp.steady(a.retract_conductances() if where == "retract" else CLOSED)
    fa, _ = ported_stepper(a, ramp)
    fb, _ = _general_stepper(b, ramp)
    dt = 1e-4
    v = -0.6 if circuit is LinearCircuit else -0.6 / cfg["rotary.pinion_radius"]
    for k in range(int(2 / cfg["source.pulsation_frequency"] / dt)):
        ra = fa(k * dt, dt, 1.5 + v * k * dt, v, 0.0)
        rb = fb(k * dt, dt, 1.5 + v * k * dt, v, 0.0)
        assert ra == pytest.approx(rb, rel=1e-11, abs=1e-12), k
