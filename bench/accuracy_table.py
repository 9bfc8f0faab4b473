"""The MuJoCo trial against the reference on every validation case, as Markdown tables.

    python bench/accuracy_table.py            # ram-mode cases, then the cycle cases
    python bench/accuracy_table.py --cycle    # the cycle cases only

Ram mode (rammer_mj.validation.CASES): max |Δv_shell| and max |Δv_rammer| as
a share of the peak shell velocity, max |Δp| as a share of the peak pressure,
|Δt_ram|, |Δv_shell_end|; each case is held to about twice its published figures
(rammer_mj.validation.case_bounds; "**over**" marks a case beyond them).

Cycle mode (CYCLE_CASES): max |Δv_shell|, max |Δv_rammer| as a share of each
one's peak, max |Δp| as a share of the peak pressure (all but the impact
windows), |Δs_max| relative, the outcomes, |Δcycle_time|; bounds 1 %, 1 %,
2 %, 2 %, same, 5 ms (CYCLE_BOUNDS), each case at about twice its published
figures (cycle_case_bounds); then the reference's own figures and
both engines' wall times, measured in this run.  Where the MuJoCo engine has
no cycle yet (a cycle configuration ends at the end position), the row says
so and gives the reference's figures alone.

After each table: the rows for rammer_mj.validation.PUBLISHED / PUBLISHED_CYCLE, to paste
there (and into the README) when a case is added or a figure improves.
"""

import sys
import time

from rammer_mj import load_config, run_trial
from rammer_mj.validation import (
    CASES,
    CYCLE_CASES,
    cycle_errors,
    engine_errors,
    within_bounds,
    within_cycle_bounds,
)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def ram_table() -> None:
    rows = []
    print("| case | Δv_shell | Δv_rammer | Δp | Δt_ram | Δv_end | t_ram [s] | v_end [m/s] |")
    print("|---|---|---|---|---|---|---|---|")
    for name, over in CASES.items():
        cfg = load_config(overrides={"control.mode": "ram", **over})   # the paper's ram
        a, b = run_trial(cfg), run_trial(cfg, engine="reference")
        e = engine_errors(a, b)
        flag = "" if within_bounds(e, name) else " **over**"
        rows.append(f'    "{name}": ({e["v_shell"] * 100:.3f}, {e["v_rammer"] * 100:.3f}, '
                    f'{e["p"] * 100:.3f}, {e["t_ram"] * 1e3:.4f}, {e["v_end"] * 100:.4f}),')
        print(f"| {name}{flag} | {e['v_shell']:.3%} | {e['v_rammer']:.3%} | {e['p']:.3%} | "
              f"{e['t_ram'] * 1e3:.4f} ms | {e['v_end']:.4%} | {b.summary['t_ram']:.4f} | "
              f"{b.summary['v_shell_end']:.3f} |", flush=True)
    print("\nrammer_mj.validation.PUBLISHED rows:\n" + "\n".join(rows))


def _ref_figures(s) -> str:
    def f(v, fmt):
        return "–" if v is None else format(v, fmt)
    return (f"{f(s['t_ram'], '.3f')} | {f(s['v_shell_end'], '.3f')} | "
            f"{f(None if s['s_max'] is None else s['s_max'] * 1e3, '.2f')} | {s['outcome']} | "
            f"{f(s['t_reverse'], '.3f')} {s['reverse_cause'] or ''} | "
            f"{f(s['cycle_time'], '.3f')} | {f(s['oil_cycle'] * 1e3, '.3f')}")


def cycle_table() -> None:
    rows = []
    print("| case | Δv_shell | Δv_rammer | Δp | Δs_max | outcome MuJoCo | Δcycle | "
          "t_ram [s] | v_end [m/s] | s_max [mm] | outcome | t_reverse [s] | cycle [s] | "
          "oil [L] | wall ref / MuJoCo [s] |")
    print("|" + "---|" * 15)
    for name, over in CYCLE_CASES.items():
        cfg = load_config(overrides=over)
        b, w_b = timed(lambda cfg=cfg: run_trial(cfg, engine="reference"))
        a, w_a = timed(lambda cfg=cfg: run_trial(cfg))
        ref = _ref_figures(b.summary)
        if a.summary["reason"] == "end position reached" or "outcome" not in a.summary:
            print(f"| {name} | MuJoCo: no cycle yet | | | | | | {ref} | {w_b:.2f} / – |",
                  flush=True)
            continue
        e = cycle_errors(a, b)
        flag = "" if within_cycle_bounds(e, name) else " **over**"
        rows.append(f'    "{name}": ({e["v_shell"] * 100:.3f}, {e["v_rammer"] * 100:.3f}, '
                    f'{e["p"] * 100:.3f}, {e["s_max"] * 100:.3f}, '
                    f'{e["cycle_time"] * 1e3:.2f}),')
        print(f"| {name}{flag} | {e['v_shell']:.3%} | {e['v_rammer']:.3%} | {e['p']:.3%} | "
              f"{e['s_max']:.3%} | {a.summary['outcome']} | {e['cycle_time'] * 1e3:.2f} ms | "
              f"{ref} | {w_b:.2f} / {w_a:.2f} |", flush=True)
    print("\nrammer_mj.validation.PUBLISHED_CYCLE rows:\n" + "\n".join(rows))


def main() -> None:
    if "--cycle" not in sys.argv[1:]:
        ram_table()
        print()
    cycle_table()


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        main()
