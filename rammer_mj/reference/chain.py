"""The chain of smooth segments: Radau between exact events, a restart in the new modes.

Inside a segment the mode of every part is fixed and the right-hand side is
smooth; ``solve_ivp(method="Radau")`` integrates it with terminal events on
the boundaries of the mode (:mod:`.modes`), the event is located by root
finding on the dense output, and the integration restarts from the event
state in the modes :mod:`.switching` decides.

The stalled rule (CYCLE.md) is kept without an event per millimetre: the
progress marks are updated from each segment's own solution (the first
passage of x_r, x_s through the next whole millimetre above the mark), and
a timer event at t_mark + 0.5 s ends the segment where a stall could start;
if the segment's solution moved the mark, the chain just restarts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..config import Config
from .modes import HOME_LINEAR, STALL_PROGRESS, STALL_WINDOW, Modes, events
from .plant import P1, P2, PS, QD, VS, XS, Plant, Q
from .switching import ReferenceSolverError, switch
from .valve import Valve, extend_full

__all__ = ["Run", "Segment", "MAX_EVENTS"]

MAX_EVENTS = 20000          # Zeno guard: total mode switches in one run
ZENO_COUNT, ZENO_SPAN = 50, 1e-9  # Zeno guard: that many switches within that time (s)

# Absolute tolerances at rtol = 1e-9; they scale with rtol so that tightening
# rtol tightens the whole solution (convergence studies).
ATOL_X = 1e-12   # m
ATOL_V = 1e-10   # m/s
ATOL_P = 1e-3    # Pa
RTOL_REF = 1e-9

# Longest step, so that no event function can cross zero twice unseen in one step.
MAX_STEP = 2e-3  # s


@dataclass
class Segment:
    t0: float
    t1: float
    sol: object          # scipy OdeSolution (dense output)
    modes: Modes
    y0: np.ndarray
    ts: np.ndarray       # the solver's step points, t0 … t1


@dataclass(frozen=True)
class Control:
    """MODEL.md §7b–§7c's control keys."""

    arm_position: float
    reverse_pressure: float
    reverse_delay: float
    reverse_position: float | None
    hold_timeout: float
    switch_time: float
    home_position: float

    @staticmethod
    def from_config(cfg: Config) -> Control:
        return Control(cfg["control.arm_position"], cfg["control.reverse_pressure"],
                       cfg["control.reverse_delay"], cfg["control.reverse_position"],
                       cfg["control.hold_timeout"], cfg["control.switch_time"],
                       cfg["control.home_position"])


@dataclass
class State:
    """What the run remembers across segments."""

    offload: bool
    hit_front: bool = False
    xs_max: float = 0.0  # the farthest the shell has been (at switches: x_s peaks at v_s = 0)
    t_engage: float | None = None
    cavitation: bool = False
    log: list = field(default_factory=list)
    # the stalled rule's progress marks (CYCLE.md)
    m_r: float = 0.0
    m_s: float = 0.0
    t_mark: float = 0.0
    # §7: the end position, the cone, the control
    t_ram: float | None = None
    y_ram: np.ndarray | None = None
    t_out: float | None = None       # the last time the shell left the cone
    t_arm: float | None = None
    t_up: float | None = None        # the pressure switch's delay started
    t_reverse: float | None = None
    reverse_cause: str | None = None
    f_held: float | None = None
    t_home: float | None = None      # rotary: the distributor starts to neutral
    t_rest: float | None = None      # the cycle-complete window started
    impacts: list = field(default_factory=list)  # (t, "back"/"front", speed [m/s]) at the stops


class Run:
    """One reference trial: the plant, the control keys, the state, and the chain."""

    def __init__(self, cfg: Config, offload: bool, rtol: float):
        self.cfg = cfg
        self.P = Plant(cfg)
        self.ctl = Control.from_config(cfg)
        self.ram = offload or cfg["control.mode"] == "ram"
        self.st = State(offload=offload)
        self.rtol = rtol
        scale = rtol / RTOL_REF
        r = self.P.ratio
        self.atol = np.array([ATOL_X / r, ATOL_V / r, ATOL_X, ATOL_V, ATOL_P, ATOL_P]
                             + [ATOL_P] * (self.P.n_y - 6)) * scale
        self.t_max = cfg["solver.duration"]
        self.y_start = np.zeros(self.P.n_y)

    # -- questions the modes ask ---------------------------------------------------------

    def stall_watched(self, m: Modes) -> bool:
        """CYCLE.md: stalled in ram mode always, in cycle mode only while not armed."""
        if self.st.offload:
            return False
        return self.ram or m.ctl == "unarmed"

    def home_possible(self, m: Modes) -> bool:
        """Can the cycle complete in these modes (after the reversal, rotary: in neutral)?"""
        if m.ctl != "reversed":
            return False
        return m.valve.name == "neutral" if self.P.rotary else True

    def home_limit(self) -> float:
        """x_r at or below which the rammer is home (linear: its back stop; rotary: neutral)."""
        return self.ctl.home_position if self.P.rotary else HOME_LINEAR

    def note(self, t: float, text: str) -> None:
        self.st.log.append((float(t), text))

    # -- the chain -----------------------------------------------------------------------

    def initial(self) -> tuple[Modes, np.ndarray]:
        """MODEL.md §3c: all at rest, p1 = p2 = 0, rammer on its back stop, shell stuck;
        the distributor opens at t = 0."""
        P = self.P
        y = np.zeros(P.n_y)
        supply = {}
        if P.supply is not None:   # §8: the node at rest, in the modes of its pressure
            y[PS] = P.supply.rest_pressure()
            supply = {**P.supply.regions(y[PS]), "ps": "free"}
        full = extend_full(P.g1, P.g2)
        if P.rotary and P.t_open > 0.0:
            valve = Valve.ramp_to("opening", 0.0, (P.g1_start, P.g2_start, 0.0, 0.0), full,
                                  P.t_open)
        else:
            valve = Valve.steady("extend", full)
        m = Modes(valve=valve, ctl="off" if self.ram else "unarmed", **supply)
        self.y_start = y
        m, y, _ = switch(self, 0.0, y, m, set())
        return m, y

    def solve(self) -> tuple[list[Segment], str]:
        P, st = self.P, self.st
        m, y = self.initial()
        t = 0.0
        segments: list[Segment] = []
        end = None
        recent: list[float] = []
        while end is None:
            self.y_start = y
            evs = events(self, m)
            sol = solve_ivp(lambda tt, yy, m=m: P.rhs(tt, yy, m), (t, self.t_max), y,
                            method="Radau", rtol=self.rtol, atol=self.atol,
                            jac=lambda tt, yy, m=m: P.jac(tt, yy, m), events=evs,
                            dense_output=True, max_step=MAX_STEP)
            if sol.status < 0:
                raise ReferenceSolverError(f"reference: solve_ivp failed at t = {sol.t[-1]:.9g} s "
                                           f"in modes {m}: {sol.message}")
            t1 = float(sol.t[-1])
            seg = Segment(t, t1, sol.sol, m, y.copy(), np.asarray(sol.t))
            segments.append(seg)
            self._progress(seg, sol.y)
            y = np.array(sol.y[:, -1], dtype=float)
            if sol.status == 0:
                self._hold(y, m)
                t, end = t1, "duration exceeded"
                break
            fired = {e.tag for e, te in zip(evs, sol.t_events, strict=True)
                     if len(te) and te[-1] == t1}
            recent = (recent + [t1])[-ZENO_COUNT:]
            zeno = len(recent) == ZENO_COUNT and recent[-1] - recent[0] < ZENO_SPAN
            if zeno or len(segments) > MAX_EVENTS:
                raise ReferenceSolverError(
                    f"reference: Zeno loop of mode switches at t = {t1:.9g} s "
                    f"({len(segments)} segments; last events {sorted(fired)}, modes {m})")
            t = t1
            if "stall" in fired:
                fired.discard("stall")
                if self.stall_watched(m) and t1 >= st.t_mark + STALL_WINDOW - 1e-12:
                    self._hold(y, m)
                    self.note(t, f"no progress of {STALL_PROGRESS * 1e3:g} mm for "
                                 f"{STALL_WINDOW:g} s: stalled")
                    end = "stalled"
                    break
            m, y, end = switch(self, t, y, m, fired)
            if end is None and t >= self.t_max:
                end = "duration exceeded"
        self.t_end, self.y_end, self.m_end = t, y, m
        return segments, end

    def _hold(self, y, m: Modes) -> None:
        """Held parts at the end of the chain are exactly what their mode holds."""
        if m.rammer != "free":
            y[Q], y[QD] = self.y_start[Q], 0.0
        if m.shell == "stuck":
            y[XS], y[VS] = self.y_start[XS], 0.0
        if m.p1 == "held":
            y[P1] = self.P.p_vap
        if m.p2 == "held":
            y[P2] = self.P.p_vap
        if m.ps == "held":
            y[PS] = self.P.supply.p_vap

    def _progress(self, seg: Segment, ys: np.ndarray) -> None:
        """Advance the stalled rule's marks over one segment (CYCLE.md).

        Whenever x_r > m_r + 1 mm (or x_s > m_s + 1 mm) the mark becomes the
        current position and t_mark = t: in continuous time the marks step by
        exactly 1 mm, at the first passages of x through them.
        """
        st, m = self.st, seg.modes
        found = []
        for idx, scale, name, held in ((Q, self.P.ratio, "m_r", m.rammer != "free"),
                                       (XS, 1.0, "m_s", m.shell == "stuck")):
            if held:
                continue
            x = scale * ys[idx]
            mark = getattr(st, name)
            top = float(x.max())
            if not top > mark + STALL_PROGRESS:
                continue
            k = math.floor((top - mark) / STALL_PROGRESS)
            level = mark + k * STALL_PROGRESS
            if not top > level:       # rounding: the level is not passed yet
                k -= 1
                level = mark + k * STALL_PROGRESS
                if k < 1:
                    continue
            i = int(np.argmax(x > level))
            if i == 0:
                found.append(seg.t0)
                setattr(st, name, level)
                continue
            a, b = seg.ts[i - 1], seg.ts[i]

            def gap(tt, idx=idx, scale=scale, level=level):
                return scale * seg.sol(tt)[idx] - level

            t_pass = brentq(gap, a, b, xtol=1e-14) if gap(a) < 0.0 < gap(b) else b
            setattr(st, name, level)
            found.append(t_pass)
        if found:
            st.t_mark = max(st.t_mark, *found)
