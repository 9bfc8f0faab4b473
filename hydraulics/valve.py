"""The distributor's paths as conductances that move linearly in time (MODEL.md §7c).

A drive has two chambers.  Its distributor connects each of them to the
source or to the tank, and (the linear motor's regenerative position, §3a) the
rod side to the cap side.  Each connection is an orifice whose conductance
1/√R is proportional to the opened area; a spool that moves at constant speed
changes every area linearly in time, so a change of distributor position is a
linear ramp of the conductances from one set of values to another.

The paths, in this order everywhere (:data:`PATHS`):

- ``source_1``: source → chamber 1 (cap side / motor inlet port)
- ``source_2``: source → chamber 2 (rod side / motor outlet port)
- ``1_tank``: chamber 1 → tank
- ``2_tank``: chamber 2 → tank
- ``2_1``: chamber 2 → chamber 1 (regeneration)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["PATHS", "CLOSED", "ValveRamp", "conductance"]

PATHS = ("source_1", "source_2", "1_tank", "2_tank", "2_1")
CLOSED = (0.0, 0.0, 0.0, 0.0, 0.0)


def conductance(R: float) -> float:
    """1/√R [m³/(s·Pa^½)] of an open path of resistance R [Pa·s²/m⁶]."""
    return 1.0 / math.sqrt(R)


class ValveRamp:
    """Conductances that go linearly from ``g_from`` at ``t0`` to ``g_to`` at ``t0 + duration``.

    Before ``t0`` they are ``g_from``, after the end ``g_to``; ``duration = 0``
    switches at once.  MODEL.md §7c: the switch extend → retract is the ramp
    from the extend values at t_reverse to the retract values over
    ``control.switch_time``; neutral is the ramp from the values at the home
    position to :data:`CLOSED` over ``rotary.opening_time``.
    """

    __slots__ = ("g_from", "g_to", "t0", "duration", "t_end", "label")

    def __init__(self, g_from: Sequence[float], g_to: Sequence[float], t0: float = 0.0,
                 duration: float = 0.0, label: str = ""):
        if len(g_from) != len(PATHS) or len(g_to) != len(PATHS):
            raise ValueError(f"a valve has {len(PATHS)} paths: {', '.join(PATHS)}")
        if min(*g_from, *g_to) < 0 or duration < 0:
            raise ValueError("valve conductances and duration must be ≥ 0")
        self.g_from = tuple(float(g) for g in g_from)
        self.g_to = tuple(float(g) for g in g_to)
        self.t0 = float(t0)
        self.duration = float(duration)
        self.t_end = self.t0 + self.duration
        self.label = label

    @classmethod
    def steady(cls, g: Sequence[float], label: str = "") -> ValveRamp:
        """A distributor that stays where it is."""
        return cls(g, g, 0.0, 0.0, label)

    def fraction(self, t: float) -> float:
        """How far the spool has moved, 0…1 (1 at once for duration 0, from t0 on)."""
        if t >= self.t_end:
            return 1.0
        if t <= self.t0:
            return 0.0
        return (t - self.t0) / self.duration

    def conductances(self, t: float) -> tuple[float, ...]:
        """The five path conductances at time t, in :data:`PATHS` order."""
        u = self.fraction(t)
        return tuple(a + (b - a) * u for a, b in zip(self.g_from, self.g_to, strict=True))

    def settled(self, t: float) -> bool:
        """The spool has reached its end position."""
        return t >= self.t_end
