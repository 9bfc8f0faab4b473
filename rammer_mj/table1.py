"""Table 1 of the paper: the recommended ramming velocities, and the verdict on a ram.

The paper's Table 1 (after its ref. [1]) gives, per kind of round, a recommended
minimum and maximum ramming velocity; for some kinds the sources differ and the
table gives a range for the limit itself (unitary cartridges: minimum 0.6–1 m/s,
maximum 4–6.5 m/s; charges: maximum 1–1.4 m/s).  A velocity inside every
source's limits is ``within``; one inside some sources' limits but not all is
``marginal``; beyond the most permissive limit it is ``below`` or ``above``.
The separate-loading projectile's band, 0.3–3 m/s, has no such range.

The verdict judges the shell velocity at the end position before engraving
(MODEL.md §1, §6 item 8); whether the shell then stays seated is the physical
``outcome`` of a cycle (MODEL.md §7d), reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["BANDS", "Band", "KINDS", "TABLE1_SEPARATE_PROJECTILE", "VERDICTS", "band", "verdict"]

VERDICTS = ("within", "marginal", "below", "above", "not rammed")


@dataclass(frozen=True)
class Band:
    """One row of Table 1: the recommended velocity limits of a kind of round [m/s].

    ``v_min = (a, b)``: the sources recommend a minimum between a and b;
    ``v_max = (c, d)``: a maximum between c and d (a == b, c == d where they agree).
    """

    kind: str
    label: str
    v_min: tuple[float, float]
    v_max: tuple[float, float]

    @property
    def safe(self) -> tuple[float, float]:
        """Inside every source's recommendation: (highest minimum, lowest maximum)."""
        return self.v_min[1], self.v_max[0]

    @property
    def outer(self) -> tuple[float, float]:
        """Inside at least one source's recommendation: (lowest minimum, highest maximum)."""
        return self.v_min[0], self.v_max[1]

    def text(self) -> str:
        """The band in words, e.g. '0.3–3 m/s' or 'min 0.6–1, max 4–6.5 m/s'."""
        def span(a: float, b: float) -> str:
            return f"{a:g}" if a == b else f"{a:g}–{b:g}"
        if self.v_min[0] == self.v_min[1] and self.v_max[0] == self.v_max[1]:
            return f"{self.v_min[0]:g}–{self.v_max[0]:g} m/s"
        return f"min {span(*self.v_min)}, max {span(*self.v_max)} m/s"


# Table 1 (paper): separated cartridge "more than 0.3" minimum, maximum "1 – 1.4 (charges)
# 3 (projectiles)"; unitary cartridge minimum "0.6 – 1", maximum "4 – 6.5".
BANDS: dict[str, Band] = {
    "projectile": Band("projectile", "separate-loading projectile", (0.3, 0.3), (3.0, 3.0)),
    "charge": Band("charge", "separate-loading charge", (0.3, 0.3), (1.0, 1.4)),
    "unitary": Band("unitary", "unitary cartridge", (0.6, 1.0), (4.0, 6.5)),
}
KINDS = tuple(BANDS)

# The band of the paper's own example, kept under its old name for the public API.
TABLE1_SEPARATE_PROJECTILE = BANDS["projectile"].safe


def band(kind: str = "projectile") -> Band:
    try:
        return BANDS[kind]
    except KeyError:
        raise ValueError(f"no Table 1 band for {kind!r}; use one of {', '.join(KINDS)}") from None


def verdict(v_shell_end: float | None, rammed: bool, kind: str = "projectile") -> str:
    """Table 1 verdict on the velocity at the end position (see the module docstring)."""
    if not rammed or v_shell_end is None:
        return "not rammed"
    b = band(kind)
    lo_out, hi_out = b.outer
    lo_safe, hi_safe = b.safe
    if v_shell_end < lo_out:
        return "below"
    if v_shell_end > hi_out:
        return "above"
    if v_shell_end < lo_safe or v_shell_end > hi_safe:
        return "marginal"
    return "within"
