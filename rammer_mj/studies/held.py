"""The drive's held thrust against the shell, and where a small one matters (MODEL.md §7a, §7d).

When the rammer stalls against the shell in the cone, the drive holds it with
its held thrust F_held (the summary's ``f_held``: F_RAM, or M_T/i at the rack,
when the distributor reverses).  A shell that reaches the cone fast is seated
by its impact: s_p comes from the energy balance of §7a, whatever the thrust
behind it.  One that reaches it slowly (a low supply, a steep tray) is pushed
in by the held thrust alone, so, quasi-statically,

    k_e · s_p ≲ F_held                  (the band flows while the push exceeds k_e·s; the
                                         push is F_held less the rammer's and shell's
                                         weight and friction, the source's ripple aside)
    F_retention = η k_e s_p ≲ η F_held   (§7a)

and, at elevation j > 0, the retention margin of §7d is at most about

    (η F_held + f m_s g cos j) / (m_s g sin j).

Below 1 the shell would fall back: that is where the rotary motor's smaller
held thrust decides the outcome.  The bound is what :func:`slow_margin` gives.
(The seating map finds it: rotary, 30°, 2 MPa: held 0.43 kN, bound 0.86, the
shell falls back.)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..model import GRAVITY

__all__ = ["held_lines", "held_thrust", "slow_margin"]


def slow_margin(summary: Mapping[str, Any]) -> float | None:
    """The retention margin bound of a shell seated by the held thrust alone (module doc);
    None without a held thrust, or at j ≤ 0 (nothing pulls the shell out)."""
    f_held = summary.get("f_held")
    c = summary["config"]
    j = math.radians(c["mechanics"]["elevation_deg"])
    if f_held is None or j <= 0.0:
        return None
    m_s = c["ammunition"]["projectile_mass"]
    eta = c["seating"]["retention_ratio"]
    f = c["mechanics"]["tray_friction"]
    return (eta * max(f_held, 0.0) + f * m_s * GRAVITY * math.cos(j)) / \
        (m_s * GRAVITY * math.sin(j))


def held_thrust(linear: Mapping[str, Any], rotary: Mapping[str, Any]) -> dict[str, Any] | None:
    """The two held thrusts at one elevation, the rotary's as a fraction of the linear's, and
    each motor's :func:`slow_margin`; None where either did not reverse against the shell."""
    fl, fr = linear.get("f_held"), rotary.get("f_held")
    if fl is None or fr is None or fl <= 0.0:
        return None
    return {"f_held_linear": fl, "f_held_rotary": fr, "fraction": fr / fl,
            "slow_margin_linear": slow_margin(linear), "slow_margin_rotary": slow_margin(rotary)}


def held_lines(by_elevation: Mapping[float, dict[str, Any] | None]) -> list[str]:
    """The held thrust in words: its fraction, and the elevations where a slow shell held by
    the rotary's thrust alone would fall back (margin bound below 1)."""
    got = {j: h for j, h in by_elevation.items() if h is not None}
    if not got:
        return []
    fr = [h["fraction"] for h in got.values()]
    j0, h0 = next(iter(got.items()))
    frac = f"{min(fr):.0%}" if max(fr) - min(fr) < 0.005 else f"{min(fr):.0%}–{max(fr):.0%}"
    out = [f"Held thrust against the seated shell (when the distributor reverses): the rotary "
           f"motor's is {frac}",
           f"  of the linear's ({h0['f_held_rotary'] / 1e3:.2f} kN against "
           f"{h0['f_held_linear'] / 1e3:.2f} kN at {j0:g}°).  A shell that arrives fast is",
           "  seated by its impact (the depth follows the arrival speed); one that arrives slowly",
           "  is pushed in by the held thrust alone (retention ≲ η·F_held, MODEL.md §7a), and its",
           "  retention margin would be:"]
    for j, h in got.items():
        ml, mr = h["slow_margin_linear"], h["slow_margin_rotary"]
        if ml is None or mr is None:
            continue
        say = "the rotary's would let it fall back" if mr < 1.0 <= ml else \
            "neither would hold it" if mr < 1.0 and ml < 1.0 else "both would hold it"
        out.append(f"  {j:>6g}°  at most {ml:.2f} linear, {mr:.2f} rotary: {say}")
    if len(out) == 5:
        out[-1] = "  retention margin: none at 0°, where nothing pulls the shell out."
    return out
