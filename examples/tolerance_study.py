"""Tolerance study: how often does a ram leave Table 1 when friction and R1 scatter?

Run it as is from the repository (or anywhere rammer-mj is installed)::

    python examples/tolerance_study.py            # results in rammer-runs/tolerance-study
    python examples/tolerance_study.py OUT_DIR

Both motors at 60° elevation; the tray friction within 0.10–0.20 (a normal law
cut at ±2 standard deviations) and the linear motor's input resistance R1
lognormal around the paper's 2.2e11 (5 % scatter).  256 scrambled Sobol
points spread the two tolerances evenly, so the shares settle with fewer
trials than random draws need.  It prints, per motor, the share of rams
outside Table 1 with its 95 % Wilson interval, and writes OUT_DIR/results.csv,
study.json and sweep.png.  The same study from the shell::

    rammer-mj sweep --samples 256 --seed 1 --sampling sobol \\
        --vary 'mechanics.tray_friction=truncnorm(-2,2,loc=0.15,scale=0.025)' \\
        --vary 'linear.R1=lognorm(0.05,scale=2.2e11)' --vary 'motor=choice(linear,rotary)' \\
        --set mechanics.elevation_deg=60
"""

import sys
from pathlib import Path

import rammer_mj
from rammer_mj.studies import monte_carlo, sweep
from rammer_mj.studies.stats import OUTSIDE, share


def main(out: Path) -> int:
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": 60.0})
    samples = monte_carlo({
        "mechanics.tray_friction": "truncnorm(-2,2,loc=0.15,scale=0.025)",
        "linear.R1": "lognorm(0.05,scale=2.2e11)",
        "motor": "choice(linear,rotary)",
    }, 256, seed=1, sampling="sobol")
    rows = sweep(cfg, samples, out=out, resume=True)
    for motor in ("linear", "rotary"):
        mine = [r for r in rows if r["motor"] == motor]
        s = share(mine, lambda r: r["verdict"] in OUTSIDE)
        v = [r["v_shell_end"] for r in mine if r["rammed"]]
        print(f"{motor:6s} motor: {len(mine)} trials, end velocity {min(v):.2f}–{max(v):.2f} m/s; "
              f"outside Table 1: {s.text()}")
    print(f"written {out}/results.csv and {out}/sweep.png")
    return 0


if __name__ == "__main__":  # the guard lets the worker processes import this file safely
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("rammer-runs/tolerance-study")))
