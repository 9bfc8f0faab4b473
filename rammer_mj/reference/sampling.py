"""The solution on the sample grid, and the columns of a segment at any times.

:func:`state_at` evaluates a segment's dense output with its held parts put
exactly where their modes hold them; :func:`columns_at` turns states into the
series' columns (CYCLE.md "Time-series columns"); :func:`sample` lays the whole
chain on t_n = n Δt ≤ t_end.  The summary (:mod:`.summary`) uses the same
functions on the dense output between the samples.
"""

from __future__ import annotations

import math

import numpy as np

from .plant import P1, P2, PS, QD, VS, XS, Q

__all__ = ["state_at", "columns_at", "sample"]


def state_at(P, seg, tt: np.ndarray, p_tol: float) -> np.ndarray:
    """y (6 × n) of segment ``seg`` at the times ``tt`` (inside [t0, t1])."""
    tt = np.clip(np.asarray(tt, dtype=float), seg.t0, seg.t1)
    Y = np.array(np.atleast_2d(seg.sol(tt)), dtype=float).reshape(P.n_y, -1)
    m = seg.modes
    # held parts are exactly what the mode holds, not the solver's image of them
    if m.rammer != "free":
        Y[Q], Y[QD] = seg.y0[Q], 0.0
    if m.shell == "stuck":
        Y[XS], Y[VS] = seg.y0[XS], 0.0
    for mode, idx in ((m.p1, P1), (m.p2, P2)):
        if mode == "held":
            Y[idx] = P.p_vap
        else:
            # A free pressure ends its segment on the floor; the interpolant may dip
            # below it by rounding (~1e-8 Pa).  Only that is lifted: anything deeper
            # would be a fault and stays visible.
            p = Y[idx]
            p[(p < P.p_vap) & (p > P.p_vap - p_tol)] = P.p_vap
    if P.supply is not None and m.ps == "held":
        Y[PS] = P.supply.p_vap
    return Y


def columns_at(P, seg, tt: np.ndarray, Y: np.ndarray) -> dict[str, np.ndarray]:
    """The numeric series columns of one segment at times ``tt`` with states ``Y``."""
    m = seg.modes
    r = P.ratio
    n1, n2, supply, tank = P.flows(tt, Y, m.valve)
    f_link = P.link_force(Y, m.link) if m.link == "on" else np.zeros(tt.size)
    cols = {
        "x_rammer": r * Y[Q],
        "v_rammer": r * Y[QD],
        "x_shell": Y[XS],
        "v_shell": Y[VS],
        "p1": Y[P1],
        "p2": Y[P2],
        "force_ram": P.rack_force(Y),
        # an event root leaves c within rounding of 0: that is no pull
        "force_link": np.maximum(np.broadcast_to(f_link, tt.shape), 0.0),
        "q_supply": np.broadcast_to(supply, tt.shape) + 0.0,
        "force_band": np.broadcast_to(P.band_force(Y, m), tt.shape) + 0.0,
        "q_tank": np.broadcast_to(tank, tt.shape) + 0.0,
    }
    if P.rotary:
        cols["phi"] = Y[Q]
        cols["omega"] = Y[QD]
    if P.supply is not None:   # §8
        cols["p_s"] = Y[PS]
        cols["q_pump"] = np.broadcast_to(P.supply.q_pump(tt, Y[PS], m.pump), tt.shape) + 0.0
    return cols


def grid(t_end: float, dt: float) -> np.ndarray:
    """t_n = n Δt for every n with t_n ≤ t_end."""
    n_last = int(math.floor(t_end / dt + 1e-9))
    if n_last * dt > t_end + 1e-12:
        n_last -= 1
    return np.arange(n_last + 1) * dt


def sample(run, segments, dt: float) -> dict[str, np.ndarray]:
    """The solution on t_n = n Δt ≤ t_end, from each segment's dense output."""
    P = run.P
    t = grid(run.t_end, dt)
    names = ["x_rammer", "v_rammer", "x_shell", "v_shell", "p1", "p2", "force_ram",
             "force_link", "q_supply", "force_band"] + (["phi", "omega"] if P.rotary else []) \
        + (["p_s", "q_pump"] if P.supply is not None else [])
    out = {name: np.empty(t.size) for name in names}
    words = np.empty(t.size, dtype=object)
    lo = 0
    for k, seg in enumerate(segments):
        last = k == len(segments) - 1
        hi = t.size if last else int(np.searchsorted(t, seg.t1, side="left"))
        if hi <= lo:
            continue
        tt = t[lo:hi]
        Y = state_at(P, seg, tt, run.atol[P1])
        cols = columns_at(P, seg, np.minimum(tt, seg.t1), Y)
        for name in names:
            out[name][lo:hi] = cols[name]
        words[lo:hi] = seg.modes.valve.word
        lo = hi
    series = {"t": t}
    order = ["x_rammer", "v_rammer", "x_shell", "v_shell", "p1", "p2", "force_ram",
             "force_link", "q_supply", "force_band"]
    series.update({name: out[name] for name in order})
    series["distributor"] = words.astype(str)
    if P.rotary:
        series["phi"] = out["phi"]
        series["omega"] = out["omega"]
    if P.supply is not None:
        series["p_s"] = out["p_s"]
        series["q_pump"] = out["q_pump"]
    return series
