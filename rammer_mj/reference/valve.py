"""The distributor's schedule: four orifice paths whose conductances are linear in time.

MODEL.md §3b, §7c; CYCLE.md "Distributor".  Every distributor state is a set
of four conductances g = 1/√R, each ``g0 + dg·(t − t0)``: the opening ramp,
the switching ramp and the closing ramp are linear in the conductance, so
inside one state the right-hand side is smooth, and each ramp's end (a kink)
is the start of the next state, reached by an exact timer event.

The paths, by index (node names: G source, T tank, 1 and 2 the chambers):

======  =========================================  ======================================
index   linear motor (§3a, §7c)                     rotary motor (§3b, §7c)
======  =========================================  ======================================
EXT1    G → 1 through R1 (extend supply, Q_G)       G → 1 through R1(t) (extend inlet, Q_1)
EXT2    2 → 1 through R2 (regeneration, Q_2)        2 → T through R2(t) (extend outlet, Q_2)
RET1    1 → T through R1 (retract, Q_1out)          1 → T through R1 (ports swapped)
RET2    G → 2 through R2 (retract supply, Q_2in)    G → 2 through R2 (ports swapped)
======  =========================================  ======================================
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["EXT1", "EXT2", "RET1", "RET2", "Valve", "WORDS", "extend_full", "retract_full"]

EXT1, EXT2, RET1, RET2 = range(4)

# name of a state → the word of the time-series column ``distributor`` (CYCLE.md)
WORDS = {
    "opening": "extend",     # rotary: the opening ramp of §3b
    "extend": "extend",
    "switching": "switching",
    "retract": "retract",
    "closing": "neutral",    # rotary: the closing ramp to the closed centre
    "neutral": "neutral",
}

_ZERO = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Valve:
    """One distributor state: conductances ``g0 + dg (t − t0)``, until ``t_end`` (a ramp) or
    for good (``t_end`` None)."""

    name: str
    t0: float = 0.0
    g0: tuple[float, float, float, float] = _ZERO
    dg: tuple[float, float, float, float] = _ZERO
    t_end: float | None = None

    @property
    def word(self) -> str:
        return WORDS[self.name]

    @property
    def ramp(self) -> bool:
        return self.t_end is not None

    def at(self, t: float) -> tuple[float, float, float, float]:
        """The four conductances at time t (inside this state)."""
        s = t - self.t0
        return tuple(g + d * s for g, d in zip(self.g0, self.dg, strict=True))

    # -- the states ---------------------------------------------------------------------

    @staticmethod
    def steady(name: str, g: tuple[float, float, float, float], t0: float = 0.0) -> Valve:
        return Valve(name, t0, tuple(g))

    @staticmethod
    def ramp_to(name: str, t0: float, start, end, duration: float) -> Valve:
        """A linear ramp of every conductance from ``start`` to ``end`` over ``duration``."""
        dg = tuple((b - a) / duration for a, b in zip(start, end, strict=True))
        return Valve(name, t0, tuple(start), dg, t0 + duration)


def extend_full(g1: float, g2: float) -> tuple[float, float, float, float]:
    """Extend, fully open: the extend paths at g1 = 1/√R1, g2 = 1/√R2, the retract ones shut."""
    return (g1, g2, 0.0, 0.0)


def retract_full(g1: float, g2: float) -> tuple[float, float, float, float]:
    """Retract, fully open: RET1 through R1 and RET2 through R2, the extend paths shut."""
    return (0.0, 0.0, g1, g2)
