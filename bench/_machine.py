"""What every benchmark prints around its measurement: the machine's load, before and after.

A wall-clock figure means little without it: this machine's 2 cores are often shared, and a
load average above the core count says other jobs took part of the time measured.

    if __name__ == "__main__":
        from _machine import machine_load

        with machine_load():
            main()
"""

from __future__ import annotations

import contextlib
import os
import sys


def load_line(when: str) -> str:
    one, five, fifteen = os.getloadavg()
    return (f"machine load {when}: {one:.2f} / {five:.2f} / {fifteen:.2f} (1 / 5 / 15 min "
            f"averages) on {os.cpu_count()} CPUs")


@contextlib.contextmanager
def machine_load(stream=None):
    """Print the load average before the block and after it (also when it fails or exits)."""
    out = stream or sys.stdout
    print(load_line("before"), file=out, flush=True)
    try:
        yield
    finally:
        print(load_line("after"), file=out, flush=True)
