"""b/a of bench_core.py in instructions, not seconds: repeatable on a noisy machine.

    python bench/bench_instructions.py [--motor linear rotary]

Runs the same program four times under ``valgrind --tool=callgrind``: set up
only (imports, model, circuit), then set up + bare ``mj_step`` with a constant
control for the ram's number of steps, set up + bare ``mj_step`` replaying the
trial's own drive sequence (a', the same trajectory, as in bench_core.py), then
set up + the coupled trial.  Subtracting the set-up count leaves (a), (a') and (b)
in instructions; their ratios do not depend on what else the machine is doing.
The paper's ram (``control.mode = "ram"``).  Needs valgrind (Debian's package of
that name); takes about a minute per motor.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

PROGRAM = r'''
import sys, mujoco, numpy
from rammer_mj import load_config
from rammer_mj.simulation import Simulation
mode, motor, steps, ctrl = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
sim = Simulation(load_config(overrides={"motor": motor, "control.mode": "ram"}))
model, data = sim.model, mujoco.MjData(sim.model)
drive = numpy.load(sys.argv[5]).tolist()
if mode == "bare":
    data.ctrl[0] = ctrl
    for _ in range(steps):
        mujoco.mj_step(model, data)
elif mode == "replay":
    c = data.ctrl
    for u in drive:
        c[0] = u
        mujoco.mj_step(model, data)
elif mode == "trial":
    sim.run()
'''


def instructions(script: Path, *args: str) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out",
             sys.executable, str(script), *args],
            capture_output=True, text=True, check=True).stderr
    return int(re.search(r"Collected : (\d+)", out).group(1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motor", nargs="+", default=["linear", "rotary"],
                    choices=["linear", "rotary"])
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        sys.exit("bench_instructions: valgrind is not installed (apt-get install valgrind)")
    import numpy as np

    from rammer_mj import load_config, run_trial

    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "program.py"
        script.write_text(PROGRAM)
        for motor in args.motor:
            cfg = load_config(overrides={"motor": motor, "control.mode": "ram"})
            r = run_trial(cfg)
            i = cfg["rotary.pinion_radius"] if motor == "rotary" else 1.0
            drive = r["force_ram"] * i
            seq = Path(tmp) / f"drive-{motor}.npy"
            np.save(seq, drive)
            steps, ctrl = r.summary["steps"], float(drive.mean())
            common = (motor, str(steps), str(ctrl), str(seq))
            base = instructions(script, "none", *common)
            bare = instructions(script, "bare", *common) - base
            replay = instructions(script, "replay", *common) - base
            trial = instructions(script, "trial", *common) - base
            print(f"{motor:7s} steps {steps}: (a) bare mj_step "
                  f"{bare / steps / 1e3:7.1f} k instr/step, (a') replayed "
                  f"{replay / steps / 1e3:7.1f} k instr/step, (b) coupled trial "
                  f"{trial / steps / 1e3:7.1f} k instr/step, "
                  f"b/a = {trial / bare:.3f} (target ≤ 1.5), b/a' = {trial / replay:.3f}",
                  flush=True)


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        main()
