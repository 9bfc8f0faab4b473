"""The MuJoCo trial against the reference on every validation case, as a Markdown table.

    python bench/accuracy_table.py

Columns: max |Δv_shell| and max |Δv_rammer| as a share of the peak shell
velocity, max |Δp| as a share of the peak pressure, |Δt_ram|, |Δv_shell_end|;
bounds 1 %, 2 %, 2 %, 2 ms, 1 % (rammer_mj.validation.BOUNDS).
"""

from rammer_mj import load_config, run_trial
from rammer_mj.validation import CASES, engine_errors, within_bounds


def main() -> None:
    print("| case | Δv_shell | Δv_rammer | Δp | Δt_ram | Δv_end | t_ram [s] | v_end [m/s] |")
    print("|---|---|---|---|---|---|---|---|")
    for name, over in CASES.items():
        cfg = load_config(overrides={"control.mode": "ram", **over})   # the paper's ram
        a, b = run_trial(cfg), run_trial(cfg, engine="reference")
        e = engine_errors(a, b)
        flag = "" if within_bounds(e) else " **over**"
        print(f"| {name}{flag} | {e['v_shell']:.3%} | {e['v_rammer']:.3%} | {e['p']:.3%} | "
              f"{e['t_ram'] * 1e3:.4f} ms | {e['v_end']:.4%} | {b.summary['t_ram']:.4f} | "
              f"{b.summary['v_shell_end']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
