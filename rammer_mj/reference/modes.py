"""The modes of every part, and the events that bound each mode.

A segment of the chain (:mod:`.chain`) has fixed :class:`Modes`; the events
returned by :func:`events` are the boundaries of those modes, each a smooth
function of (t, y) whose root solve_ivp locates on its dense output.

Modes (one per part):

- rammer: ``back`` (held on its back stop, x_r = 0), ``free``, ``front`` (held
  on its front stop, x_r = h).  Stops are hard and inelastic (MODEL.md §1).
- shell: ``stuck`` (at rest: held by friction, by the band, or by the
  retainer at x_s = 0), ``fwd`` / ``bwd`` (sliding, Coulomb friction opposing).
- band (§7a; s = x_s − L_ram): ``none`` (s ≤ 0: the band does not act),
  ``plastic`` (moving forward at s = s_p: swaging, F_b = k_e s, s_p follows s),
  ``swaged`` (in the cone with a fixed plastic set s_p).  ``s_p`` is the set.
- linkage: ``gap`` (c ≤ 0), ``on`` (pushes, F_link = k c + c_RAM ċ > 0), ``sep``
  (c > 0 but the damper would pull: F_link = 0; only with c_RAM > 0).
- p1, p2: ``free`` or ``held`` at the vapour pressure (§3c).
- valve: the distributor's state (:class:`~.valve.Valve`, one per ramp).
- ctl (§7b): ``off`` (ram mode), ``unarmed``, ``armed``, ``timing`` (the
  pressure switch's delay runs: p1 ≥ p_rev since ``t_up``), ``reversed``.
- rest: the cycle-complete window runs (home, both bodies below 1e-3 m/s).
"""

from __future__ import annotations

from dataclasses import dataclass

from .plant import P1, P2, QD, VS, XS, Q
from .supply import events as supply_events
from .valve import Valve

__all__ = ["Modes", "event", "events"]

# Hysteresis of the linkage's contact/release switches (m, and m/s for the
# damper), see _link_events.
LINK_BAND = 1e-13

# CYCLE.md's constants
STALL_PROGRESS = 1e-3   # m
STALL_WINDOW = 0.5      # s
REST_SPEED_CYCLE = 1e-3  # m/s
REST_TIME_CYCLE = 0.1    # s
HOME_LINEAR = 1e-3       # m: the linear rammer is home within this of its back stop


@dataclass(frozen=True)
class Modes:
    rammer: str = "back"
    shell: str = "stuck"
    band: str = "none"
    s_p: float = 0.0
    link: str = "gap"
    p1: str = "free"
    p2: str = "free"
    valve: Valve = Valve("extend")
    ctl: str = "off"
    rest: bool = False
    # §8, the supply node (source.kind = "pump"; "" without): compensator full / band / cut,
    # relief shut / open, accumulator empty / gas, p_s free / held at the vapour floor
    pump: str = ""
    relief: str = ""
    acc: str = ""
    ps: str = ""


def event(fn, direction: int, tag: str):
    """A terminal event that never fires on an exact zero at a restart.

    solve_ivp counts g = 0 as being on both sides.  A restart state lies on
    the boundary it has just crossed (and a held mode can make g identically
    0), so an exact zero is moved to the side the mode lives on: the event
    then fires only on a real crossing in ``direction``.
    """
    def g(t, y):
        v = fn(t, y)
        return v if v != 0.0 else -direction * 1e-300
    g.terminal = True
    g.direction = direction
    g.tag = tag
    return g


def events(run, m: Modes) -> list:
    """Every boundary of the modes ``m`` for the run ``run`` (a :class:`~.chain.Run`)."""
    P, st = run.P, run.st
    r = P.ratio
    ev = []
    if m.rammer == "back":   # leaves when the drive beats load and weight
        ev.append(event(lambda t, y: P.rammer_load(y, m.link), +1, "r_leave_back"))
    elif m.rammer == "front":
        ev.append(event(lambda t, y: P.rammer_load(y, m.link), -1, "r_leave_front"))
    else:
        ev.append(event(lambda t, y: r * y[Q], -1, "r_hit_back"))
        ev.append(event(lambda t, y: r * (y[Q] - P.q_front), +1, "r_hit_front"))
    if not st.offload:
        ev += _link_events(P, m)
        ev += _shell_events(run, m)
    for k, idx in ((1, P1), (2, P2)):
        if getattr(m, f"p{k}") == "free":
            ev.append(event(lambda t, y, i=idx: y[i] - P.p_vap, -1, f"p{k}_floor"))
        else:  # the cavity closes when the free derivative turns positive
            ev.append(event(lambda t, y, i=k - 1: P.flows(t, y, m.valve)[i], +1,
                            f"p{k}_release"))
    if m.valve.ramp:
        t_end = m.valve.t_end
        ev.append(event(lambda t, y: t - t_end, +1, "valve_ramp_end"))
    if P.supply is not None:
        ev += supply_events(run, m, event)
    ev += _control_events(run, m)
    ev += _rest_events(run, m)
    if run.stall_watched(m):
        t_stall = st.t_mark + STALL_WINDOW
        ev.append(event(lambda t, y: t - t_stall, +1, "stall"))
    return ev


def _link_events(P, m: Modes) -> list:
    """Contact and release of the linkage, with a hysteresis of LINK_BAND.

    c = x_r − x_s − δx is a difference of two ~1 m numbers, so right after a
    restart on c = 0 its rounding (~1e-15 m) can cross zero the wrong way
    and fire the event back (a numerical Zeno loop).  Contact therefore
    fires at c = +band and the gap opens at c = −band (likewise for the
    damper force): 1e-13 m, far below the position tolerance.
    """
    eps_c = LINK_BAND
    eps_F = P.k * LINK_BAND + P.c_link * LINK_BAND
    if m.link == "gap":
        return [event(lambda t, y: P.compression(y)[0] - eps_c, +1, "l_contact")]
    gap = event(lambda t, y: P.compression(y)[0] + eps_c, -1, "l_gap")
    if m.link == "sep":
        return [gap, event(lambda t, y: P.link_trial(y) - eps_F, +1, "l_grip")]
    if P.c_link > 0.0:  # with c_RAM = 0, F = k c vanishes with c: one event
        return [gap, event(lambda t, y: P.link_trial(y) + eps_F, -1, "l_release")]
    return [gap]


def _shell_events(run, m: Modes) -> list:
    """The shell's slip, stop, cone and retainer boundaries (MODEL.md §1, §2, §7a)."""
    P = run.P
    L = P.L_ram
    net = lambda t, y: P.shell_load(y, m.link)  # noqa: E731
    if m.shell == "stuck":
        hold, top = P.band_limits(m)
        ev = [event(lambda t, y: net(t, y) - P.F_mu - top, +1, "s_slip_fwd")]
        if run.y_start[XS] > 0.0:  # on the retainer it cannot go back
            ev.append(event(lambda t, y: net(t, y) + P.F_mu + hold, -1, "s_slip_bwd"))
        return ev
    if m.shell == "fwd":
        ev = [event(lambda t, y: y[VS], -1, "s_stop")]
        if m.band == "none":      # reaches the end position: the cone, or the end of a ram
            ev.append(event(lambda t, y: y[XS] - L, +1, "s_end"))
        elif m.band == "swaged":  # a re-entering band reaches its old depth: swaging again
            s_p = m.s_p
            ev.append(event(lambda t, y: y[XS] - L - s_p, +1, "s_reach"))
        return ev
    ev = [event(lambda t, y: y[VS], +1, "s_stop")]
    if m.band == "none":
        ev.append(event(lambda t, y: y[XS], -1, "s_retainer"))
    else:                          # pulled out of the cone
        ev.append(event(lambda t, y: y[XS] - L, -1, "s_out"))
    return ev


def _control_events(run, m: Modes) -> list:
    """§7b: arming, the pressure switch and its delay, the position switch, the timeout;
    §7c: the rotary distributor's home position."""
    P, st, c = run.P, run.st, run.ctl
    r = P.ratio
    if m.ctl == "unarmed":
        x_arm = c.arm_position
        return [event(lambda t, y: r * y[Q] - x_arm, +1, "arm")]
    if m.ctl in ("armed", "timing"):
        t_out = st.t_arm + c.hold_timeout
        ev = [event(lambda t, y: t - t_out, +1, "timeout")]
        if c.reverse_position is not None:
            x_flick = c.reverse_position
            ev.append(event(lambda t, y: r * y[Q] - x_flick, +1, "flick"))
        elif m.ctl == "armed":
            p_rev = c.reverse_pressure
            ev.append(event(lambda t, y: y[P1] - p_rev, +1, "p_up"))
        else:
            p_rev = c.reverse_pressure
            t_fire = st.t_up + c.reverse_delay
            ev.append(event(lambda t, y: y[P1] - p_rev, -1, "p_down"))
            ev.append(event(lambda t, y: t - t_fire, +1, "p_delay"))
        return ev
    if m.ctl == "reversed" and P.rotary and m.valve.name in ("switching", "retract"):
        x_home = c.home_position
        return [event(lambda t, y: r * y[Q] - x_home, -1, "home")]
    return []


def _rest_events(run, m: Modes) -> list:
    """CYCLE.md "cycle complete": home, both speeds below REST_SPEED_CYCLE for REST_TIME_CYCLE.

    The way out is watched on the faces of the box, each linear in y:
    max(|v|) − tol is V-shaped at v = 0, and a velocity that passes through
    zero right after a restart on the face would dip under and come back
    inside one step, unseen.  The way in may use max(): a box crossed within
    one step is left as fast as it was entered.
    """
    if not run.home_possible(m):
        return []
    P, st = run.P, run.st
    r = P.ratio
    lim = run.home_limit()
    tol = REST_SPEED_CYCLE
    if not m.rest:
        return [event(lambda t, y: max(P.speed(y) - tol, r * y[Q] - lim), -1, "rest_in")]
    t_done = st.t_rest + REST_TIME_CYCLE
    return [event(lambda t, y: tol - r * y[QD], -1, "rest_out"),
            event(lambda t, y: tol + r * y[QD], -1, "rest_out"),
            event(lambda t, y: tol - y[VS], -1, "rest_out"),
            event(lambda t, y: tol + y[VS], -1, "rest_out"),
            event(lambda t, y: lim - r * y[Q], -1, "rest_out"),
            event(lambda t, y: t - t_done, +1, "complete")]
