#!/usr/bin/env python3
"""A small mutation tester: does the test suite notice when one line of physics changes?

    python tools/mutate.py                        # every group below, 40 mutants each
    python tools/mutate.py --group hydraulics --sample 0   # every mutant of a group
    python tools/mutate.py --group results --seed 2 --sample 60 --jobs 1
    python tools/mutate.py --rerun runs/mutants.jsonl      # the survivors of an earlier run
    python tools/mutate.py --list --group table1           # the mutants, nothing run
    python tools/mutate.py --group simulation --sample 0 --where rammer_mj/simulation.py:240

Not run in CI: a mutant costs one run of its group's tests (seconds to a minute).
Each mutant changes one node of a module's syntax tree (``ast``):

- arithmetic ``+ - * / ** //`` swapped (``+``↔``-``, ``*``↔``/``, ``**``→``*``, ``//``→``/``),
  a unary minus dropped;
- comparisons ``< <= > >= == !=`` moved to their neighbour (``<``→``<=``, ``<``→``>`` …),
  ``and``↔``or``, ``not`` dropped, ``True``↔``False``;
- a number constant ``c`` → ``c + 1`` for integers, ``c · 1.5`` (and 0 → 1) for floats.

Left alone: docstrings and every other string, numbers inside f-strings (they change a
message's digits, not a result), ``__all__``, and type annotations.  The mutated module
is written into a private copy of the project (``--workdir``, default a temporary
folder), bytecode caching off, so neither the worktree nor another mutant sees it.  A
mutant is *killed* when its tests fail or time out (3× the clean run + 20 s), *survived*
when they pass.  The clean run must pass first, else nothing is reported.

Before / after: each group's tests that predate issue 14 run first (``test_accuracy_old``
is the accuracy test at its old general bounds, written into the copy), then the tests
issue 14 added or tightened; pytest stops at the first failure, so a mutant whose first
failing test is a pre-existing one was caught before too.  A timeout counts as caught
by both.

Sampling (``--sample N``, a fixed ``--seed``): N mutants drawn uniformly from a group's
mutants; the score is reported with its 95 % Wilson interval, which is what a sample
can claim about the whole group.  Results go to ``--out`` (JSON lines, one a mutant,
appended as they finish), a summary per group to stdout.  Run it niced on a shared
machine: ``nice -n 10 python tools/mutate.py ...``.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# group → (modules, pre-existing tests, tests added by issue 14), each a few seconds to a
# minute a mutant.  The pre-existing ones run first: with -x the first failing test says
# whether the suite before issue 14 caught the mutant too (see "before / after" below).
_ACC = "tests/test_accuracy_old.py::test_mujoco_matches_the_reference"
_NEW_ACC = "tests/test_accuracy.py::test_mujoco_matches_the_reference"
_T_RAM = "tests/test_accuracy.py::test_time_to_ram_is_interpolated_inside_the_step"
_CYC = "tests/test_cycle.py::"
_SUM = "tests/test_reference_summary.py::test_summaries_agree_key_by_key"
_EDGE = "tests/test_verdict_edges.py::"
GROUPS: dict[str, tuple[list[str], list[str], list[str]]] = {
    "hydraulics": (sorted(str(p.relative_to(ROOT)) for p in (ROOT / "hydraulics").glob("*.py")
                          if p.name != "__init__.py"),
                   ["tests/test_hydraulics.py", "tests/test_hydraulics_cycle.py",
                    "tests/test_supply.py", f"{_ACC}[linear-default]", f"{_ACC}[rotary-default]",
                    f"{_ACC}[linear-losses]"],
                   [f"{_NEW_ACC}[linear-default]", f"{_NEW_ACC}[rotary-default]",
                    f"{_NEW_ACC}[linear-losses]", "tests/test_ported_pulsating.py"]),
    "results": (["rammer_mj/results.py", "rammer_mj/outcome.py"],
                ["tests/test_output.py", f"{_SUM}[linear-default]", f"{_SUM}[rotary-default]",
                 f"{_CYC}test_ram_mode_has_no_band_no_reversal_and_none_for_the_cycle_keys",
                 f"{_CYC}test_peak_above_table1_is_reported_even_when_the_end_velocity_is_inside",
                 f"{_CYC}test_duration_exceeded_says_where_and_what_to_raise",
                 f"{_CYC}test_a_cycle_up_to_the_end_position_is_the_ram_bit_for_bit"],
                [f"{_EDGE}test_not_rammed_says_the_rammer_reached_its_front_stop",
                 "tests/test_verdict_edges.py"]),
    "table1": (["rammer_mj/table1.py"],
               ["tests/test_config_keys.py",
                f"{_CYC}test_peak_above_table1_is_reported_even_when_the_end_velocity_is_inside"],
               ["tests/test_verdict_edges.py"]),
    "seating": (["rammer_mj/seating.py"],
                [f"{_CYC}test_a_free_shell_stops_at_the_energy_balance_depth",
                 f"{_CYC}test_the_default_calibration_at_75_degrees"],
                [f"{_EDGE}test_seated_or_fell_back_either_side_of_the_holding_condition",
                 "tests/test_band_readout.py"]),
    "simulation": (["rammer_mj/simulation.py"],
                   [f"{_ACC}[linear-default]", f"{_ACC}[rotary-default]",
                    f"{_ACC}[linear-damped-2000]", f"{_ACC}[linear-surging-source-30deg]",
                    "tests/test_model.py",
                    f"{_CYC}test_position_switch_reverses_at_the_flick_position"],
                   [f"{_EDGE}test_duration_warning_either_side_of_the_time_to_ram",
                    f"{_NEW_ACC}[linear-default]", f"{_NEW_ACC}[rotary-default]",
                    f"{_NEW_ACC}[linear-damped-2000]", f"{_T_RAM}[linear-very-stiff]",
                    "tests/test_linkage_release.py", "tests/test_band_readout.py"]),
    "config": (["rammer_mj/config.py"],
               ["tests/test_config_keys.py", "tests/test_cli_hints.py", "tests/test_cli.py"],
               ["tests/test_config_edges.py"]),
}

_SWAP_BIN = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
             ast.Pow: ast.Mult, ast.FloorDiv: ast.Div, ast.Mod: ast.FloorDiv}
_SWAP_CMP = {ast.Lt: (ast.LtE, ast.Gt), ast.LtE: (ast.Lt, ast.GtE), ast.Gt: (ast.GtE, ast.Lt),
             ast.GtE: (ast.Gt, ast.LtE), ast.Eq: (ast.NotEq,), ast.NotEq: (ast.Eq,),
             ast.Is: (ast.IsNot,), ast.IsNot: (ast.Is,), ast.In: (ast.NotIn,),
             ast.NotIn: (ast.In,)}


def _skipped(tree: ast.Module) -> set[int]:
    """ids of nodes never mutated: docstrings, f-strings, __all__, annotations."""
    skip: set[int] = set()

    def drop(node):
        for sub in ast.walk(node):
            skip.add(id(sub))

    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            drop(node)
        elif isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            drop(node)
        elif isinstance(node, ast.AnnAssign):
            drop(node.annotation)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for a in [*node.args.args, *node.args.kwonlyargs, *node.args.posonlyargs,
                      node.args.vararg, node.args.kwarg]:
                if a is not None and a.annotation is not None:
                    drop(a.annotation)
            if node.returns is not None:
                drop(node.returns)
    return skip


def mutations(source: str) -> list[dict]:
    """Every mutation of one module: (walk index, what, line, the change in words)."""
    tree = ast.parse(source)
    skip = _skipped(tree)
    out = []
    for i, node in enumerate(ast.walk(tree)):
        if id(node) in skip:
            continue
        line = getattr(node, "lineno", None)
        if isinstance(node, ast.BinOp) and type(node.op) in _SWAP_BIN:
            new = _SWAP_BIN[type(node.op)]
            out.append({"node": i, "kind": "binop", "to": new.__name__, "line": line,
                        "change": f"{type(node.op).__name__} -> {new.__name__}"})
        elif isinstance(node, ast.AugAssign) and type(node.op) in _SWAP_BIN:
            new = _SWAP_BIN[type(node.op)]
            out.append({"node": i, "kind": "augop", "to": new.__name__, "line": line,
                        "change": f"{type(node.op).__name__}= -> {new.__name__}="})
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.Not)):
            out.append({"node": i, "kind": "unary", "to": "", "line": line,
                        "change": f"drop {type(node.op).__name__}"})
        elif isinstance(node, ast.Compare):
            for j, op in enumerate(node.ops):
                for new in _SWAP_CMP.get(type(op), ()):
                    out.append({"node": i, "kind": "cmp", "index": j, "to": new.__name__,
                                "line": line,
                                "change": f"{type(op).__name__} -> {new.__name__}"})
        elif isinstance(node, ast.BoolOp):
            new = ast.Or if isinstance(node.op, ast.And) else ast.And
            out.append({"node": i, "kind": "boolop", "to": new.__name__, "line": line,
                        "change": f"{type(node.op).__name__} -> {new.__name__}"})
        elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
            out.append({"node": i, "kind": "bool", "to": str(not node.value), "line": line,
                        "change": f"{node.value} -> {not node.value}"})
        elif isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            v = node.value
            new = v + 1 if isinstance(v, int) else (1.0 if v == 0 else v * 1.5)
            out.append({"node": i, "kind": "const", "to": repr(new), "line": line,
                        "change": f"{v!r} -> {new!r}"})
    return out


def apply(source: str, m: dict) -> str:
    """The module's source with mutation ``m`` made (ast.unparse of the changed tree)."""
    tree = ast.parse(source)
    node = list(ast.walk(tree))[m["node"]]
    kind = m["kind"]
    if kind in ("binop", "augop"):
        node.op = getattr(ast, m["to"])()
    elif kind == "unary":
        parent = next(p for p in ast.walk(tree) for c in ast.iter_child_nodes(p) if c is node)
        for field, value in ast.iter_fields(parent):
            if value is node:
                setattr(parent, field, node.operand)
            elif isinstance(value, list):
                setattr(parent, field, [node.operand if v is node else v for v in value])
    elif kind == "cmp":
        node.ops[m["index"]] = getattr(ast, m["to"])()
    elif kind == "boolop":
        node.op = getattr(ast, m["to"])()
    elif kind == "bool":
        node.value = m["to"] == "True"
    elif kind == "const":
        node.value = ast.literal_eval(m["to"])
    ast.fix_missing_locations(tree)
    return ast.unparse(tree)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def _copy_project(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".venv", ".git", "runs",
                                    "rammer-runs", "test-artifacts", "*.egg-info", "build")
    for name in ("rammer_mj", "hydraulics", "viewer", "models", "tests", "examples", "bench",
                 "tools", "docs"):
        if (ROOT / name).exists():
            shutil.copytree(ROOT / name, dest / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, dest / name)
    # the accuracy tests at the general bounds, as they were before issue 14's per-case ones
    acc = dest / "tests" / "test_accuracy.py"
    if acc.exists():
        text = acc.read_text(encoding="utf-8")
        (dest / "tests" / "test_accuracy_old.py").write_text(
            text.replace("case_bounds(name).items()", "BOUNDS.items()"), encoding="utf-8")


def _run_tests(work: Path, tests: list[str], timeout: float) -> tuple[str, float, str]:
    env = dict(os.environ, PYTHONPATH=str(work), PYTHONDONTWRITEBYTECODE="1",
               MPLBACKEND="Agg")
    env.pop("PYTHONPYCACHEPREFIX", None)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-rfE", "--tb=no", "-p",
           "no:cacheprovider", *tests]
    t0 = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.monotonic() - t0, ""
    status = {0: "survived", 5: "no tests"}.get(proc.returncode, "killed")
    failed = next((line.split()[1] for line in proc.stdout.splitlines()
                   if line.startswith(("FAILED ", "ERROR "))), "")
    return status, time.monotonic() - t0, failed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--group", action="append", choices=list(GROUPS),
                    help="a group of modules and their tests (repeatable; default all)")
    ap.add_argument("--sample", type=int, default=40,
                    help="mutants drawn per group (0: every one)")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--tests", nargs="+", help="run these tests instead of the group's")
    ap.add_argument("--out", default="runs/mutants.jsonl")
    ap.add_argument("--rerun", help="a --out file of an earlier run: its survivors again")
    ap.add_argument("--where", action="append",
                    help="only the mutants on this line, e.g. rammer_mj/simulation.py:240")
    ap.add_argument("--list", action="store_true", help="list the mutants, run nothing")
    ap.add_argument("--workdir", help="the private copy of the project (default: a temp dir)")
    args = ap.parse_args(argv)

    todo: list[tuple[str, dict]] = []      # (group, mutant)
    if args.rerun:
        for line in Path(args.rerun).read_text(encoding="utf-8").splitlines():
            rec = json.loads(line)
            if rec["status"] == "survived" and (not args.group or rec["group"] in args.group):
                todo.append((rec["group"], rec["mutant"]))
    else:
        for g in args.group or list(GROUPS):
            pool = []
            for mod in GROUPS[g][0]:
                src = (ROOT / mod).read_text(encoding="utf-8")
                pool += [{**m, "module": mod} for m in mutations(src)
                         if not args.where or f"{mod}:{m['line']}" in args.where]
            rng = random.Random(f"{args.seed}:{g}")
            picked = pool if args.sample <= 0 or args.sample >= len(pool) else \
                rng.sample(pool, args.sample)
            print(f"{g}: {len(pool)} mutants, running {len(picked)}", flush=True)
            todo += [(g, m) for m in picked]
    if args.list:
        for g, m in todo:
            print(f"{g:11s} {m['module']}:{m['line']}  {m['change']}")
        return 0

    work = Path(args.workdir) if args.workdir else Path(tempfile.mkdtemp(prefix="mutate-"))
    if not (work / "rammer_mj").exists():
        _copy_project(work)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    clean: dict[str, float] = {}
    results: dict[str, list[str]] = {}
    for g, m in todo:
        tests = args.tests or [*GROUPS[g][1], *GROUPS[g][2]]
        # a test file added after the copy was made (a later run's new tests) is left out
        tests = [t for t in tests if ".py" not in t or (work / t.split("::")[0]).exists()]
        if g not in clean:
            status, secs, _ = _run_tests(work, tests, timeout=3600)
            if status != "survived":
                print(f"{g}: the clean tests do not pass ({status}); nothing to measure",
                      file=sys.stderr)
                return 1
            clean[g] = secs
            print(f"{g}: clean run {secs:.1f} s ({' '.join(tests)})", flush=True)
        path = work / m["module"]
        original = (ROOT / m["module"]).read_text(encoding="utf-8")
        path.write_text(apply(original, m), encoding="utf-8")
        try:
            status, secs, failed = _run_tests(work, tests, timeout=3 * clean[g] + 20)
        finally:
            path.write_text(original, encoding="utf-8")
        before = status == "timeout" or (status == "killed" and _pre_existing(g, failed))
        results.setdefault(g, []).append((status, before))
        rec = {"group": g, "status": status, "killed_before": before, "failed": failed,
               "seconds": round(secs, 1), "mutant": m}
        with out.open("a", encoding="utf-8") as f:
            f.write(json.dumps(rec) + "\n")
        print(f"{status:9s} {m['module']}:{m['line']}  {m['change']}  ({secs:.0f} s)",
              flush=True)
    print("\ngroup        before (pre-existing tests)       after (with issue 14's tests)")
    for g, st in results.items():
        n = len(st)
        cells = []
        for k in (sum(b for _, b in st), sum(s in ("killed", "timeout") for s, _ in st)):
            lo, hi = wilson(k, n)
            cells.append(f"{k:3d}/{n:<3d} {k / n:6.1%} ({lo:.0%}–{hi:.0%})")
        print(f"{g:11s}  {cells[0]:30s}  {cells[1]}")
    return 0


def _pre_existing(group: str, failed: str) -> bool:
    """Whether the test that killed a mutant was in the suite before issue 14."""
    return any(failed.startswith(t.split("[")[0]) for t in GROUPS[group][1])


if __name__ == "__main__":
    sys.exit(main())
