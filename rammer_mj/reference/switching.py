"""The mode switches: what each part does when an event fires (or a boundary is found crossed).

:func:`switch` is called at the end of every segment with the events that
fired there.  A fired event is trusted (its function is ~0 at y, its side is
known from its direction).  Every other part is checked against its own
boundaries at y, which catches simultaneous crossings; the mechanical parts
are visited until nothing changes, since e.g. an impact changes the linkage
damper force.  Control (§7b) and the distributor (§7c) act once per switch,
after the mechanics, and then the mechanics are settled again.
"""

from __future__ import annotations

from dataclasses import replace

from .modes import LINK_BAND, REST_SPEED_CYCLE, REST_TIME_CYCLE, Modes
from .plant import P1, P2, PS, QD, VS, XS, Q
from .supply import switch as switch_supply
from .valve import EXT1, EXT2, Valve, extend_full, retract_full

__all__ = ["switch", "ReferenceSolverError", "FALL_ARM"]

# "fell back" (ram mode) needs the shell to have left the retainer by this much
# first; a shell that barely stirred and slides back just settles there (MuJoCo's
# soft retainer lets a resting shell sink in by microns, so it cannot tell less).
FALL_ARM = 5e-5  # m

# Value checks of the pressure switch need this margin (Pa): right after its
# event p1 sits on p_rev within rounding, and a bare comparison could flip back.
P_SWITCH_BAND = 1e-3


class ReferenceSolverError(RuntimeError):
    """The reference could not be computed (solver failure or a Zeno loop of events)."""


def switch(run, t: float, y, m: Modes, fired: set[str]):
    """New modes after the events ``fired`` at (t, y); returns (modes, y, end reason)."""
    st = run.st
    y = y.copy()
    st.xs_max = max(st.xs_max, float(y[XS]))
    _restore_held(run, y, m)
    if "complete" in fired and m.rest:
        run.note(t, "cycle complete: rammer home, rammer and shell at rest")
        return m, y, "cycle complete"
    m, end = _settle(run, t, y, m, fired)
    if end:
        return m, y, end
    before = m
    if not run.ram:
        m = _switch_control(run, t, y, m, fired)
    m = _switch_valve(run, t, y, m, fired)
    if m != before:  # pressures held at the floor may be released by a new valve
        m, end = _settle(run, t, y, m, set())
        if end:
            return m, y, end
    if run.ram and st.hit_front and m.shell == "stuck" and not st.offload:
        # the rammer is on its front stop and the shell is at rest short of L_ram
        return m, y, "stroke stop"
    return _switch_rest(run, t, y, m, fired)


def _settle(run, t, y, m, fired):
    """The mechanical parts and the pressures, visited until their modes settle."""
    st = run.st
    link_trusted = bool(fired & {"l_contact", "l_gap", "l_release", "l_grip"})
    if "s_retainer" in fired or (m.shell == "bwd" and m.band == "none" and y[XS] < 0.0):
        y[XS], y[VS] = 0.0, 0.0
        if run.ram and st.xs_max > FALL_ARM:
            run.note(t, "shell falls back onto the retainer")
            return m, "fell back"
        run.note(t, "shell settles back onto the retainer" if run.ram
                 else "shell lands on the retainer")
        m = replace(m, shell="stuck")
        fired = fired - {"s_retainer", "s_stop"}
    for n_pass in range(8):
        before = m
        m, end = _switch_rammer(run, t, y, m, fired)
        if end:
            return m, end
        if n_pass == 0 or not link_trusted:
            m = _switch_link(run, t, y, m, fired, link_trusted)
        m, end = _switch_shell(run, t, y, m, fired)
        if end:
            return m, end
        m = _switch_pressures(run, t, y, m, fired)
        if run.P.supply is not None:
            m = switch_supply(run, t, y, m, fired)
        fired = set()  # later passes: consistency checks only
        if m == before:
            return m, None
    raise ReferenceSolverError(f"reference: modes do not settle at t = {t:.9g} s")


def _restore_held(run, y, m: Modes) -> None:
    """Put held parts back exactly where their mode holds them (no solver rounding)."""
    y0 = run.y_start
    if m.rammer != "free":
        y[Q], y[QD] = y0[Q], 0.0
    if m.shell == "stuck":
        y[XS], y[VS] = y0[XS], 0.0
    if m.p1 == "held":
        y[P1] = run.P.p_vap
    if m.p2 == "held":
        y[P2] = run.P.p_vap
    if m.ps == "held":
        y[PS] = run.P.supply.p_vap


def _switch_rammer(run, t, y, m, fired):
    P, st = run.P, run.st
    if m.rammer == "free":
        stop = None
        if "r_hit_back" in fired or y[Q] < 0.0:
            stop, y[Q] = "back", 0.0
        elif "r_hit_front" in fired or y[Q] > P.q_front:
            stop, y[Q] = "front", P.q_front
        if stop is None:
            return m, None
        run.note(t, f"rammer hits its {stop} stop")
        st.impacts.append((float(t), stop, float(abs(P.ratio * y[QD]))))
        y[QD] = 0.0  # inelastic stop
        st.hit_front |= stop == "front"
        if stop == "front" and st.offload:
            return m, "stroke stop"
        load = P.rammer_load(y, m.link)
        held = load <= 0.0 if stop == "back" else load >= 0.0
        return replace(m, rammer=stop if held else "free"), None
    load = P.rammer_load(y, m.link)
    leave = ("r_leave_back" in fired or load > 0.0) if m.rammer == "back" else \
        ("r_leave_front" in fired or load < 0.0)
    if leave:
        run.note(t, f"rammer leaves its {m.rammer} stop")
        return replace(m, rammer="free"), None
    return m, None


def _switch_link(run, t, y, m, fired, trusted):
    P, st = run.P, run.st
    if st.offload:
        return m
    c, _ = P.compression(y)
    F = P.link_trial(y)
    eps_c, eps_F = LINK_BAND, P.k * LINK_BAND + P.c_link * LINK_BAND
    new = m.link
    if trusted:
        if "l_contact" in fired or "l_grip" in fired:
            new = "on"
        elif "l_gap" in fired:
            new = "gap"
        elif "l_release" in fired:
            new = "sep" if c > 0.0 else "gap"
    elif m.link == "gap" and c > eps_c:
        new = "on" if F > 0.0 else "sep"
    elif m.link in ("sep", "on") and c < -eps_c:
        new = "gap"
    elif m.link == "sep" and F > eps_F:
        new = "on"
    elif m.link == "on" and F < -eps_F:
        new = "sep" if c > 0.0 else "gap"
    if new == m.link:
        return m
    if new == "on" and st.t_engage is None:
        st.t_engage = t
    run.note(t, {"on": "linkage engages", "gap": "linkage opens",
                 "sep": "linkage releases (damper would pull)"}[new])
    return replace(m, link=new)


def _switch_shell(run, t, y, m, fired):
    """Tray friction (§2) and the band in the cone (§7a, CYCLE.md's rule for every motion)."""
    P, st = run.P, run.st
    if st.offload:
        return m, None
    L = P.L_ram
    s = y[XS] - L
    if m.shell == "fwd":
        if m.band == "none" and ("s_end" in fired or s > 0.0):
            if st.t_ram is None:
                st.t_ram, st.y_ram = t, y.copy()
                run.note(t, "shell reaches the end position")
                if run.ram:
                    return m, "end position reached"
            # first entry: swaging from s_p = 0; later: the swaged band re-enters
            band = "plastic" if s >= m.s_p else "swaged"
            run.note(t, "band enters the cone" if band == "plastic" else "band re-enters the cone")
            m = replace(m, band=band)
        elif m.band == "swaged" and ("s_reach" in fired or s >= m.s_p):
            run.note(t, "band reaches its plastic set: swaging again")
            m = replace(m, band="plastic")
    elif m.shell == "bwd" and m.band != "none" and ("s_out" in fired or s <= 0.0):
        st.t_out = t
        run.note(t, "shell leaves the cone")
        m = replace(m, band="none")
    net = P.shell_load(y, m.link)
    hold, top = P.band_limits(m)
    if m.shell == "stuck":
        if "s_slip_fwd" in fired or net > P.F_mu + top:
            run.note(t, "shell starts sliding forward")
            return replace(m, shell="fwd", band=_forward_band(m, s)), None
        if y[XS] > 0.0 and ("s_slip_bwd" in fired or net < -P.F_mu - hold):
            run.note(t, "shell starts sliding backward")
            return replace(m, shell="bwd"), None
        return m, None
    moving_on = y[VS] > 0.0 if m.shell == "fwd" else y[VS] < 0.0
    if "s_stop" not in fired and (moving_on or y[VS] == 0.0):
        return m, None
    y[VS] = 0.0
    if m.band == "plastic":  # the swaging stops: the set is the depth reached
        m = replace(m, band="swaged", s_p=max(m.s_p, s))
    run.note(t, "shell stops")
    if run.ram and st.hit_front:
        return replace(m, shell="stuck"), "stroke stop"
    # at rest: held if friction and band can take the net force, else slides on
    net = P.shell_load(y, m.link)  # the damper term changes with v_s
    hold, top = P.band_limits(m)
    if net > P.F_mu + top:
        run.note(t, "shell starts sliding forward")
        return replace(m, shell="fwd", band=_forward_band(m, s)), None
    if net < -P.F_mu - hold and y[XS] > 0.0:
        run.note(t, "shell starts sliding backward")
        return replace(m, shell="bwd"), None
    return replace(m, shell="stuck"), None


def _forward_band(m: Modes, s: float) -> str:
    """The band of a shell that starts forward: swaging at its set, re-entering below it."""
    if m.band == "none":
        return "none"
    return "plastic" if s >= m.s_p else "swaged"


def _switch_pressures(run, t, y, m, fired):
    P, st = run.P, run.st
    for k, idx in ((1, P1), (2, P2)):
        name = f"p{k}"
        mode = getattr(m, name)
        if mode == "free" and (f"{name}_floor" in fired or y[idx] < P.p_vap):
            y[idx] = P.p_vap
            st.cavitation = True
            if P.flows(t, y, m.valve)[k - 1] < 0.0:
                m = replace(m, **{name: "held"})
                run.note(t, f"{name} held at the vapour pressure")
        elif mode == "held" and (f"{name}_release" in fired
                                 or P.flows(t, y, m.valve)[k - 1] > 0.0):
            m = replace(m, **{name: "free"})
            run.note(t, f"{name} leaves the vapour pressure")
    return m


# -- control and distributor (§7b, §7c) --------------------------------------------------

def _switch_control(run, t, y, m, fired):
    """Arming, the pressure switch with its delay, the position switch, the timeout."""
    P, st, c = run.P, run.st, run.ctl
    x_r = P.ratio * y[Q]
    if m.ctl == "unarmed" and ("arm" in fired or x_r >= c.arm_position):
        st.t_arm = t
        run.note(t, "switch armed")
        m = replace(m, ctl="armed")
    if m.ctl not in ("armed", "timing"):
        return m
    cause = None
    if c.reverse_position is not None:
        if "flick" in fired or x_r >= c.reverse_position:
            cause = "position switch"
    else:
        p1, p_rev = y[P1], c.reverse_pressure
        if m.ctl == "armed" and ("p_up" in fired or
                                 ("p_down" not in fired and p1 >= p_rev + P_SWITCH_BAND)):
            st.t_up = t
            run.note(t, "p1 reaches the switch pressure: delay starts")
            m = replace(m, ctl="timing")
        elif m.ctl == "timing" and ("p_down" in fired or
                                    ("p_up" not in fired and
                                     p1 < p_rev - P_SWITCH_BAND)):
            run.note(t, "p1 falls below the switch pressure: delay cancelled")
            m = replace(m, ctl="armed")
        if m.ctl == "timing" and ("p_delay" in fired or t >= st.t_up + c.reverse_delay):
            cause = "pressure switch"
    if cause is None and ("timeout" in fired or t >= st.t_arm + c.hold_timeout):
        cause = "timeout"
    if cause is None:
        return m
    return _reverse(run, t, y, m, cause)


def _reverse(run, t, y, m, cause):
    """§7c: the distributor starts from extend to retract (once per trial)."""
    P, st, c = run.P, run.st, run.ctl
    st.t_reverse, st.reverse_cause = t, cause
    st.f_held = float(P.rack_force(y))
    run.note(t, f"reversal ({cause})")
    g = m.valve.at(t)
    full = retract_full(P.g1, P.g2)
    if c.switch_time > 0.0:
        start = (g[EXT1], g[EXT2], 0.0, 0.0)
        valve = Valve.ramp_to("switching", t, start, full, c.switch_time)
    else:
        valve = Valve.steady("retract", full, t)
    m = replace(m, ctl="reversed", valve=valve)
    return _home(run, t, y, m, set())


def _home(run, t, y, m, fired):
    """Rotary (§7c): to neutral from the first time the returning rammer is within home."""
    P, c = run.P, run.ctl
    if not (P.rotary and m.ctl == "reversed" and m.valve.name in ("switching", "retract")):
        return m
    if "home" not in fired and P.ratio * y[Q] > c.home_position:
        return m
    run.st.t_home = t
    run.note(t, "distributor to neutral")
    g = m.valve.at(t)
    zero = (0.0, 0.0, 0.0, 0.0)
    if P.t_open > 0.0:
        return replace(m, valve=Valve.ramp_to("closing", t, g, zero, P.t_open))
    return replace(m, valve=Valve.steady("neutral", zero, t))


def _switch_valve(run, t, y, m, fired):
    """The end of a ramp (a kink of the conductance law), and the rotary home position."""
    P, v = run.P, m.valve
    if v.ramp and ("valve_ramp_end" in fired or t >= v.t_end):
        if v.name == "opening":
            new = Valve.steady("extend", extend_full(P.g1, P.g2), t)
            run.note(t, "distributor fully open")
        elif v.name == "switching":
            new = Valve.steady("retract", retract_full(P.g1, P.g2), t)
            run.note(t, "distributor in retract")
        else:
            new = Valve.steady("neutral", (0.0, 0.0, 0.0, 0.0), t)
            run.note(t, "distributor closed (neutral)")
        m = replace(m, valve=new)
    return _home(run, t, y, m, fired)


def _switch_rest(run, t, y, m, fired):
    """CYCLE.md "cycle complete": home and both speeds below 1e-3 m/s for 0.1 s."""
    P, st = run.P, run.st
    rest = False
    if run.home_possible(m):
        if "rest_out" in fired:
            rest = False
        elif "rest_in" in fired:
            rest = True
        else:
            rest = (P.ratio * y[Q] <= run.home_limit()
                    and P.speed(y) < REST_SPEED_CYCLE)
    if rest and not m.rest:
        st.t_rest = t
        run.note(t, "rammer home, rammer and shell at rest")
    if rest and t >= st.t_rest + REST_TIME_CYCLE:
        run.note(t, "cycle complete: rammer home, rammer and shell at rest")
        return replace(m, rest=True), y, "cycle complete"
    return replace(m, rest=rest), y, None
