"""Writing results to disk: atomically, durably, and a folder as a whole.

Every command writes its files through here, so the rules are one thing:

- a file is written under a temporary name beside its final one, flushed to
  disk (fsync) and renamed into place, and the folder entry is made durable;
- a command's output folder is replaced as a whole: the new files are written
  into a fresh folder beside it, which then takes the old one's place in one
  step (Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere two renames, which
  never leave a mixed folder either).  So an interrupt leaves the old results
  or the new ones, never a 60° ``timeseries.csv`` beside a 0° ``summary.json``,
  and a ``--no-plot`` run leaves no old ``ram.png`` beside its data;
- a folder that holds anything but an earlier output of the same command is
  refused before any work (``--out .`` in a source tree replaces nothing), and
  so is an empty ``--out ''``.
"""

from __future__ import annotations

import ctypes
import errno
import fnmatch
import json
import math
import os
import shutil
import tempfile
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .config import ConfigError

if TYPE_CHECKING:  # results imports this module; only the type goes the other way
    from .results import TrialResult

__all__ = [
    "OUTPUTS",
    "check_out_dir",
    "fsync_dir",
    "out_arg",
    "out_path",
    "timeseries_csv",
    "write_atomic",
    "write_files",
    "write_trial",
]

# What each command writes into its --out folder.  A folder holding only these
# (of its own command) is an earlier output and may be replaced as a whole.
OUTPUTS: dict[str, tuple[str, ...]] = {
    "trial": ("timeseries.csv", "summary.json", "ram.png", "measured.csv"),
    "compare": ("compare.csv", "compare.json", "compare.png"),
    "static-force": ("static_force.csv", "static_force.png"),
    "inspect": ("inspection.json", "fitted.toml", "report.html", "verdict.png", "fit_*.png"),
}


def out_path(text: str | os.PathLike) -> Path:
    """``--out`` as a path; the empty string is an error, not the current folder."""
    if isinstance(text, str) and not text.strip():
        raise ConfigError(f"--out {text!r}: an empty folder name; give a folder, "
                          "e.g. --out rammer-runs/one (or leave --out out for the default)")
    return Path(text)


def out_arg(text: str) -> str:
    """argparse ``type=`` for ``--out``: refuses the empty string in words."""
    import argparse

    try:
        out_path(text)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix(f"--out {text!r}: ")) from None
    return text


def _foreign(out: Path, kind: str | None, names: tuple[str, ...] = ()) -> list[str]:
    """Entries of an existing folder that are not an earlier output of ``kind``."""
    allowed = set(names) | set(OUTPUTS.get(kind or "", ()))
    bad = []
    for entry in sorted(os.listdir(out)):
        path = out / entry
        if entry.startswith(".") and entry.endswith(".tmp"):
            continue  # a temporary file of an interrupted write: ours, replaced too
        known = any(fnmatch.fnmatchcase(entry, pattern) for pattern in allowed)
        if not known or path.is_symlink() or not path.is_file():
            bad.append(entry + ("/" if path.is_dir() else ""))
    return bad


def check_out_dir(out: str | os.PathLike, kind: str | None = "trial") -> Path:
    """Refuse, before any work, an output folder that cannot be made, written or replaced.

    ``kind`` names the command (a key of :data:`OUTPUTS`): an existing folder
    must be empty or hold only that command's earlier output, which the new
    output replaces as a whole.  ``kind=None`` only checks that the folder can
    be made and written.
    """
    out = out_path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder; give a folder path")
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(f"--out {out}: {probe} is not a folder; give a folder path")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {out}: cannot write in {probe}; choose another folder")
    if kind is not None and out.is_dir():
        bad = _foreign(out, kind)
        if bad:
            shown = ", ".join(bad[:3]) + (f" and {len(bad) - 3} more" if len(bad) > 3 else "")
            raise ConfigError(f"--out {out}: cannot write there: it holds {shown}, which is "
                              f"not an earlier {kind} output (that is replaced as a whole); "
                              "give a new or empty folder")
    return out


def fsync_dir(folder: str | os.PathLike) -> None:
    """Make the folder's entries (a rename, a new file) durable."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on a folder: nothing more to do
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _write_temp(path: Path, content: str | bytes) -> Path:
    """Write ``content`` to a fresh temporary file beside ``path``, on disk; return its name."""
    data = content.encode("utf-8") if isinstance(content, str) else content
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    # os.open applies the umask to 0o666: the file gets the user's usual mode
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def write_atomic(path: str | os.PathLike, content: str | bytes) -> None:
    """Write via a temporary file in the same folder, fsync it and rename it into place."""
    path = Path(path)
    tmp = _write_temp(path, content)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one step (Linux renameat2); False where that is not available."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):  # old kernel, or the file system
        return False
    raise OSError(err, os.strerror(err), str(b))


def _fill(folder: Path, files: dict[str, str | bytes]) -> None:
    for name, content in files.items():
        write_atomic(folder / name, content)
    fsync_dir(folder)


def write_files(out: str | os.PathLike, files: dict[str, str | bytes], *,
                kind: str | None = None) -> Path:
    """Write rendered files as the whole content of folder ``out``: all or nothing.

    A new folder is filled under a temporary name beside it and renamed into
    place; an empty one is filled in place.  An existing folder that holds an earlier output (of
    ``kind``, or of these file names) is replaced as a whole, never mixed:
    files of the old output that this one does not write are gone with it.
    """
    out = out_path(out)
    if out.is_dir() and not os.listdir(out):
        # empty (perhaps the current folder): nothing to mix with, so fill it in place;
        # a failure leaves only whole files
        _fill(out, files)
        return out
    replacing = out.is_dir()
    if replacing:
        out = Path(os.path.realpath(out))  # a symlinked folder: replace what it points to
        bad = _foreign(out, kind, tuple(files))
        if bad:
            raise ConfigError(f"--out {out}: cannot write there: it holds "
                              f"{', '.join(bad[:3])}, which is not an earlier output; give a "
                              "new or empty folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        mode = (out.stat().st_mode & 0o7777) if replacing else (0o777 & ~_umask())
        os.chmod(tmp, mode)
        _fill(tmp, files)
        if not replacing:
            os.rename(tmp, out)
        elif _exchange(tmp, out):
            shutil.rmtree(tmp, ignore_errors=True)   # tmp now holds the old output
        else:
            old = tmp.with_name(tmp.name[:-4] + ".old.tmp")
            os.rename(out, old)
            os.rename(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    fsync_dir(out.parent)
    return out


def timeseries_csv(series: dict[str, np.ndarray], every: int = 1) -> str:
    """CSV text of the series, every ``every``-th row and always the last one.

    Numbers as ``%.9g``; a string column (``distributor``) as its words.
    """
    names = list(series)
    n = len(series["t"])
    rows = np.arange(0, n, every)
    if n and rows[-1] != n - 1:
        rows = np.append(rows, n - 1)
    cols = []
    for name in names:
        col = np.asarray(series[name])[rows]
        cols.append(col.tolist() if col.dtype.kind in "USO" else
                    [f"{v:.9g}" for v in col.astype(float)])
    header = ",".join(names)
    lines = [header]
    lines.extend(",".join(row) for row in zip(*cols, strict=True))
    return "\n".join(lines) + "\n"


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars as Python values and non-finite floats as None (JSON null)."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


_jsonable = jsonable  # the name results.py had


def write_trial(result: TrialResult, out: str | os.PathLike, *, every: int = 1,
                plot: bool = True, extra: dict[str, str | bytes] | None = None) -> Path:
    """A trial's folder: timeseries.csv, summary.json, (``plot``) ram.png and ``extra``
    (e.g. ``trial --measure``'s measured.csv), as a whole."""
    files: dict[str, str | bytes] = {
        "timeseries.csv": timeseries_csv(result.series, every),
        "summary.json": json.dumps(jsonable(result.summary), indent=2) + "\n",
    }
    if plot:
        from .plots import plot_ram  # matplotlib only when asked for

        files["ram.png"] = plot_ram(result)
    files.update(extra or {})
    return write_files(out, files, kind="trial")
