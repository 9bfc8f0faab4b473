"""Reversal and return (MODEL.md §7c): the distributor positions and the moves between them.

Conductance sets in :data:`hydraulics.valve.PATHS` order
(source_1, source_2, 1_tank, 2_tank, 2_1):

- linear motor, two-position distributor:
  extend (§3a, regenerative): source → cap side through R1, rod side → cap side through R2;
  retract (§7c): source → rod side through R2, cap side → tank through R1.
- rotary motor, three-position distributor:
  extend (§3b): source → inlet port through R1(t), outlet port → tank through R2(t);
  retract (§7c, ports swapped): source → outlet port through R2, inlet port → tank
  through R1 (full-opening values);
  neutral (closed centre): every path shut.

The moves are linear ramps of the conductances (:class:`hydraulics.valve.ValveRamp`):
the switch extend → retract over ``control.switch_time`` from the values the
extend paths have at t_reverse, and (rotary) the closing to neutral over
``rotary.opening_time`` from the values at the home position.
"""

from __future__ import annotations

from collections.abc import Sequence

from .valve import CLOSED, ValveRamp, conductance

__all__ = ["linear_extend", "linear_retract", "rotary_extend", "rotary_retract",
           "switching", "neutral"]


def linear_extend(R1: float, R2: float) -> tuple[float, ...]:
    """§3a: source → cap (R1), rod → cap (R2)."""
    return (conductance(R1), 0.0, 0.0, 0.0, conductance(R2))


def linear_retract(R1: float, R2: float) -> tuple[float, ...]:
    """§7c: source → rod side (R2), cap side → tank (R1)."""
    return (0.0, conductance(R2), conductance(R1), 0.0, 0.0)


def rotary_extend(g1: float, g2: float) -> tuple[float, ...]:
    """§3b: source → inlet (g1 = 1/√R1(t)), outlet → tank (g2 = 1/√R2(t))."""
    return (g1, 0.0, 0.0, g2, 0.0)


def rotary_retract(R1: float, R2: float) -> tuple[float, ...]:
    """§7c, ports swapped: source → outlet port (R2), inlet port → tank (R1)."""
    return (0.0, conductance(R2), conductance(R1), 0.0, 0.0)


def switching(g_extend: Sequence[float], g_retract: Sequence[float], t_reverse: float,
              switch_time: float) -> ValveRamp:
    """§7c: extend paths fall linearly to 0 from their values at t_reverse while the
    retract paths rise linearly from 0 to full opening, over ``switch_time``."""
    return ValveRamp(g_extend, g_retract, t_reverse, switch_time, "switching")


def neutral(g_now: Sequence[float], t_home: float, closing_time: float) -> ValveRamp:
    """§7c, rotary: closed centre; every path falls linearly to 0 over ``closing_time``."""
    return ValveRamp(g_now, CLOSED, t_home, closing_time, "neutral")
