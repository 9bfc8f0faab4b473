"""A study's folder: study.json, results.csv as trials finish, and the final files.

- ``study.json``: the study (base configuration and trials), written first.
- ``results.csv``: one line per finished trial, appended and fsynced as it
  finishes, so an interrupted study keeps every finished row and a power cut
  loses at most the row being written.
- at the end: ``results.csv`` rewritten in trial order, ``results.parquet``
  (with pyarrow) and the study's plot, each written atomically.

Resuming (:meth:`Store.open` with ``resume=True``) trusts nothing it reads:
study.json must be a valid study and the same one; without it (deleted, or
unreadable) the study given is written anew; every row of results.csv is
checked (:func:`.rows.read_results`) and a bad one dropped, named in one line
and run again.  One process at a time works in a folder (:class:`.lock.FolderLock`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..config import ConfigError
from ..output import fsync_dir, write_atomic
from .design import normalize
from .lock import FolderLock
from .rows import csv_line, parquet_bytes, read_results, row_cells, table_csv
from .study import Study, StudyFileError

__all__ = ["RESULTS_CSV", "RESULTS_PARQUET", "STUDY_JSON", "Store", "read_study"]

RESULTS_CSV = "results.csv"
RESULTS_PARQUET = "results.parquet"
STUDY_JSON = "study.json"


def _canon(trial: Mapping[str, Any]) -> str:
    return json.dumps(trial, sort_keys=True)


def read_study(out: str | os.PathLike) -> Study:
    """The study in ``out``/study.json; ConfigError (one line) if it is missing or bad."""
    path = Path(out) / STUDY_JSON
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"--resume: {path} does not exist; give the --out of an earlier "
                          "sweep, or repeat its --vary options with --resume") from None
    except OSError as err:
        raise ConfigError(f"--resume: cannot read {path} ({err.strerror or err}); "
                          "check the folder") from None
    try:
        doc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        raise StudyFileError(f"{path}: not valid JSON ({type(err).__name__}); repeat the "
                             "sweep's --vary options with --resume to rewrite it") from None
    try:
        return Study.from_json(doc, str(path))
    except StudyFileError as err:
        raise StudyFileError(f"{err}; repeat the sweep's --vary options with --resume to "
                             "rewrite it") from None


class Store:
    """The study folder ``out`` (see the module doc)."""

    def __init__(self, out: str | os.PathLike, study: Study):
        self.out = Path(out)
        self.study = study
        self.csv = self.out / RESULTS_CSV
        self.json = self.out / STUDY_JSON
        self.lock = FolderLock(self.out)
        self.notes: list[str] = []       # what was found and done, one line each
        self.rows: dict[int, dict[str, Any]] = {}   # the rows done, by trial index
        self._fh = None

    # -- opening ------------------------------------------------------------------------
    def open(self, resume: bool, grows: bool = False) -> dict[int, dict[str, Any]]:
        """Take the folder (lock), check what is there; return the rows already done.

        ``grows=True``: the study is one that :meth:`extend` adds to, so the folder may
        hold more trials than this study's, as long as this study's come first; the
        store then carries on with the folder's.
        """
        out = self.out
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out {out}: exists and is not a folder; give a folder path")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ConfigError(f"cannot create {out}: {err.strerror or err}; "
                              "choose another --out") from None
        if not os.access(out, os.W_OK | os.X_OK):
            raise ConfigError(f"--out {out}: cannot write in it; choose another folder")
        self.lock.acquire()
        try:
            return self._open(resume, grows)
        except BaseException:
            self.lock.release()
            raise

    def _open(self, resume: bool, grows: bool = False) -> dict[int, dict[str, Any]]:
        study, out = self.study, self.out
        has_json, has_csv = self.json.exists(), self.csv.exists()
        if not resume and (has_json or has_csv):
            raise ConfigError(f"{out} already holds a sweep; add --resume to complete it, "
                              "or choose another --out")
        write_json = not has_json
        if has_json:
            try:
                saved = read_study(out)
            except StudyFileError as err:
                self.notes.append(f"{STUDY_JSON} could not be trusted "
                                  f"({str(err).split(': ', 1)[-1].split(';')[0]}): written "
                                  "anew from this study")
                write_json = True
            else:
                if grows and saved.trials[:len(study.trials)] == study.trials and \
                        Study(study.base, saved.trials, study.mode, study.meta).same(saved):
                    study.trials[:] = saved.trials     # carry on where it stopped
                if not saved.same(study):
                    raise ConfigError(f"{out} holds a different study; resume with the same "
                                      f"arguments (or --resume --out {out} alone), or use a "
                                      "new --out")
        elif has_csv:
            self.notes.append(f"{STUDY_JSON} was missing: written anew from this study, and "
                              f"the rows of {RESULTS_CSV} checked against it")
        if write_json:
            write_atomic(self.json, json.dumps(study.to_json(), indent=1) + "\n")
        done: dict[int, dict[str, Any]] = {}
        if has_csv:
            got = read_results(self.csv, study.columns, study.trials, study.keys)
            done = got.rows
            note = got.note(RESULTS_CSV)
            if note:
                self.notes.append(note)
        # Only the good rows, in order, before appending (drops a torn line, duplicates).
        write_atomic(self.csv, self._table([done[i] for i in sorted(done)]))
        self.rows = done
        return done

    def _table(self, rows) -> str:
        return table_csv(rows, self.study.columns, self.study.trials, self.study.keys)

    # -- a study that grows ------------------------------------------------------------
    def extend(self, trials) -> list[int]:
        """The indexes of ``trials`` in the study, appending those it does not hold yet
        (study.json rewritten).  They must vary the keys the study varies."""
        study = self.study
        canon = {_canon(t): i for i, t in enumerate(study.trials)}
        keys = set(study.keys)
        out, new = [], []
        for t in trials:
            t = {k: normalize(k, v) for k, v in t.items()}
            if not set(t) <= keys:
                raise ConfigError(f"a trial varies {sorted(set(t) - keys)[0]}, which this "
                                  f"study does not ({', '.join(study.keys)})")
            c = _canon(t)
            if c not in canon:
                canon[c] = len(study.trials) + len(new)
                new.append(t)
            out.append(canon[c])
        if new:
            study.trials.extend(new)
            write_atomic(self.json, json.dumps(study.to_json(), indent=1) + "\n")
        return out

    # -- while trials run ---------------------------------------------------------------
    def append(self, row: Mapping[str, Any]) -> None:
        """Add a finished row to results.csv, durably."""
        if self._fh is None:
            self._fh = open(self.csv, "a", encoding="utf-8", newline="")
        s = self.study
        self._fh.write(csv_line(row_cells(row, s.trials[row["index"]], s.columns, s.keys)))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    # -- at the end ---------------------------------------------------------------------
    def finish(self, rows, plot: Callable[[], bytes] | None = None,
               plot_name: str = "sweep.png") -> list[str]:
        """The final files; returns their names."""
        self._close_csv()
        write_atomic(self.csv, self._table(rows))
        names = [RESULTS_CSV]
        pq = parquet_bytes(rows, self.study.columns)
        if pq is not None:
            write_atomic(self.out / RESULTS_PARQUET, pq)
            names.append(RESULTS_PARQUET)
        if plot is not None:
            write_atomic(self.out / plot_name, plot())
            names.append(plot_name)
        fsync_dir(self.out)
        return names

    def _close_csv(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def close(self) -> None:
        self._close_csv()
        self.lock.release()
