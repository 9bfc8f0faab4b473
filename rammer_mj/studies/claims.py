"""The paper's claims about the rotary motor against the linear one (MODEL.md §6 items 5, 6).

"The rotary motor reaches the end position after a similar time, with the
same velocities and lower pressures than the linear motor"; the supply flow
is about 3e-3 m³/s against 0.5e-3 m³/s.  Each claim is judged on two trial
summaries at one elevation, with the threshold it is judged by in its text.
"Lower pressures" is judged twice: on the steady means and on the peaks,
because they disagree (at the defaults the rotary motor's peak p1, while its
distributor opens, is above the linear motor's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["PAPER_SUPPLY", "SAME_VELOCITY", "SIMILAR_TIME", "Claim", "claims", "claims_lines"]

# The paper's figures (MODEL.md §6): supply 3e-3 against 0.5e-3 m³/s.
PAPER_SUPPLY = {"linear": 3e-3, "rotary": 0.5e-3}
SIMILAR_TIME = 0.15      # "after a similar time interval": within 15 %
SAME_VELOCITY = 0.10     # "the velocities are same": within 10 %
SUPPLY_NEAR = 0.25       # each supply flow within 25 % of the paper's figure


@dataclass
class Claim:
    item: str      # "§6.5"
    claim: str     # the claim in words
    holds: bool
    detail: str    # the figures and the threshold
    short: str = ""   # the one-word name on a claims line ("time", "velocity", ...)
    figure: str = ""  # the figure on a claims line ("+8.1 %")

    def line(self) -> str:
        mark = "yes" if self.holds else "NO "
        return f"  [{mark}] {self.item}: {self.claim} — {self.detail}"


def _rel(a: float, b: float) -> float:
    return (a - b) / b if b else float("inf")


def _pressures(rotary: dict[str, Any], linear: dict[str, Any], kind: str) -> Claim:
    k1, k2 = (f"p1_{kind}", f"p2_{kind}")
    d1, d2 = _rel(rotary[k1], linear[k1]), _rel(rotary[k2], linear[k2])
    word = "steady" if kind == "mean_steady" else "peak"
    return Claim("§6.5", f"lower {word} pressures with the rotary motor", d1 < 0 and d2 < 0,
                 f"{word} p1 {rotary[k1] / 1e6:.2f} vs {linear[k1] / 1e6:.2f} MPa ({d1:+.0%}), "
                 f"p2 {rotary[k2] / 1e6:.2f} vs {linear[k2] / 1e6:.2f} MPa ({d2:+.0%})",
                 f"{word} p1/p2", f"{d1:+.0%}/{d2:+.0%}")


_NAMES = (("§6.5", "similar time to the end position", "time"),
          ("§6.5", "the same shell velocities", "velocity"),
          ("§6.5", "lower steady pressures with the rotary motor", "steady p1/p2"),
          ("§6.5", "lower peak pressures with the rotary motor", "peak p1/p2"),
          ("§6.6", "supply about 3e-3 against 0.5e-3 m³/s (a sixth of the oil)", "oil"))


def claims(linear: dict[str, Any], rotary: dict[str, Any]) -> list[Claim]:
    """Whether two summaries (same elevation) bear out the paper's claims."""
    if not (linear["rammed"] and rotary["rammed"]):
        who = [m for m, s in (("linear", linear), ("rotary", rotary)) if not s["rammed"]]
        detail = f"not rammed: {', '.join(who)}"
        return [Claim(item, text, False, detail, short, "not rammed")
                for item, text, short in _NAMES]
    out: list[Claim] = []
    dt = _rel(rotary["t_ram"], linear["t_ram"])
    out.append(Claim("§6.5", _NAMES[0][1], abs(dt) <= SIMILAR_TIME,
                     f"rotary {rotary['t_ram']:.3f} s vs linear {linear['t_ram']:.3f} s "
                     f"({dt:+.1%}; within ±{SIMILAR_TIME:.0%} counts as similar)",
                     "time", f"{dt:+.1%}"))
    dv = _rel(rotary["v_shell_end"], linear["v_shell_end"])
    out.append(Claim("§6.5", _NAMES[1][1], abs(dv) <= SAME_VELOCITY,
                     f"rotary {rotary['v_shell_end']:.3f} m/s vs linear "
                     f"{linear['v_shell_end']:.3f} m/s ({dv:+.1%}; ±{SAME_VELOCITY:.0%})",
                     "velocity", f"{dv:+.1%}"))
    out.append(_pressures(rotary, linear, "mean_steady"))
    out.append(_pressures(rotary, linear, "max"))
    ql, qr = linear["q_supply_mean"], rotary["q_supply_mean"]
    ratio = ql / qr if qr > 0 else float("inf")
    paper_ratio = PAPER_SUPPLY["linear"] / PAPER_SUPPLY["rotary"]
    near = all(abs(_rel(q, PAPER_SUPPLY[m])) <= SUPPLY_NEAR
               for m, q in (("linear", ql), ("rotary", qr)))
    out.append(Claim("§6.6", _NAMES[4][1], near and ratio > 3,
                     f"{ql:.2e} vs {qr:.2e} m³/s, the rotary needs 1/{ratio:.1f} of the "
                     f"linear's oil (paper 1/{paper_ratio:.0f}; each within ±{SUPPLY_NEAR:.0%} "
                     "of the paper's figure counts)", "oil", f"1/{ratio:.1f}"))
    return out


def claims_lines(by_elevation: dict[float, list[Claim]]) -> list[str]:
    """One aligned line per elevation: how many claims hold, then each claim's word and figure.

    ``elevation  holds  time        velocity   steady p1/p2    peak p1/p2     oil``
    ``       0°   4/5   yes +8.1%   yes +0.8%  yes -39%/-85%   NO +17%/-84%   yes 1/5.6``
    """
    if not by_elevation:
        return []
    first = next(iter(by_elevation.values()))
    cells = {j: [f"{'yes' if c.holds else 'NO'} {c.figure}".rstrip() for c in cl]
             for j, cl in by_elevation.items()}
    widths = [max(len(first[k].short), *(len(v[k]) for v in cells.values()))
              for k in range(len(first))]
    head = "  elevation  holds  " + "  ".join(f"{c.short:<{w}s}"
                                              for c, w in zip(first, widths, strict=True))
    out = [head.rstrip()]
    for j, cl in by_elevation.items():
        n = sum(c.holds for c in cl)
        out.append(f"  {j:>8g}°  {n:>2d}/{len(cl)}   " + "  ".join(
            f"{v:<{w}s}" for v, w in zip(cells[j], widths, strict=True)).rstrip())
    return out
