"""The sweep's table on disk: ``results.csv`` appended as runs finish, finalised in run order, Parquet.

While a sweep runs, each finished row is appended to ``results.csv`` and flushed, so an interrupted
sweep keeps every finished row. A row that brings a column the header lacks (a controller with ζ after
one without) rewrites the file once with the wider header. When the sweep ends (or stops),
:meth:`ResultsTable.finalise` rewrites it sorted by run with the canonical column order
(:func:`fuzzy_mujoco.study.worker.order_columns`), so the final file depends neither on the workers nor
on the completion order, and writes ``results.parquet`` when pyarrow is installed.
Whole-file writes go through :func:`fuzzy_mujoco.io.safe_write.atomic_write_bytes`.
"""

from __future__ import annotations

import csv
import io
import os
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study.worker import FINISHED, order_columns

CSV_NAME, PARQUET_NAME, SPEC_NAME = "results.csv", "results.parquet", "sweep.yaml"
DAMAGED_SUFFIX = ".damaged"


def _warn(text: str) -> None:
    warnings.warn(text, stacklevel=3)


def _ends_a_line(path: Path) -> bool:
    """Whether ``path`` is missing, empty or ends with a newline (else a torn row is there to drop)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() == 0:
                return True
            f.seek(-1, os.SEEK_END)
            return f.read(1) == b"\n"
    except OSError:
        return True


def _csv_text(columns: list[str], rows: Iterable[dict[str, str]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n", extrasaction="raise")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


def read_rows(path: str | Path) -> tuple[list[str], list[dict[str, str]]]:
    """(header, rows as dicts of cells) of a results CSV; a missing file is ([], [])."""
    path = Path(path)
    if not path.is_file():
        return [], []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = [r for r in reader if r.get("run", "").isdigit()]  # a torn last line has no valid run
            return list(reader.fieldnames or []), rows
    except (UnicodeDecodeError, csv.Error) as exc:
        raise FuzzyMujocoError(f"{path}: not a results table this package wrote ({exc})") from None


class ResultsTable:
    """``results.csv`` of one sweep folder: what is done, appending rows, finalising.

    Parameters
    ----------
    folder
        The sweep folder (exists).
    swept
        The swept keys (their columns follow ``run``).
    """

    def __init__(
        self,
        folder: str | Path,
        swept: list[str],
        plan: Any = None,
        known: set[str] | None = None,
        notice: Callable[[str], None] | None = None,
    ):
        self.folder = Path(folder)
        self.path = self.folder / CSV_NAME
        self.swept = list(swept)
        if self.path.is_symlink():
            raise FuzzyMujocoError(f"{self.path}: is a symlink; refusing to read or write through it")
        damaged = False
        if plan is None:  # reading a finished table back (the summary)
            header, rows = read_rows(self.path)
        else:  # --resume: the file is untrusted input (see fuzzy_mujoco.study.resume)
            header, rows, damaged = self._trusted(plan, known or set(), notice)
        # Only the indices of finished runs are held; rows live in the file and are re-read when it is
        # rewritten (a wider header, finalising), so memory does not grow with the rows' width.
        self.done: set[int] = set()
        keep = []
        for r in rows:
            if r.get("status") in FINISHED and int(r["run"]) not in self.done:  # duplicates keep the first
                self.done.add(int(r["run"]))
                keep.append(r)
        self.header = order_columns(set(header), self.swept) if header else []
        self._file: Any = None
        self._writer: Any = None  # the csv writer of the open file
        # whether the file is what finalise would write (its header canonical, its finished rows by run, each
        # once): true of a new table while rows come in run order (one worker); finalise then keeps it as it is
        self._sorted = not rows and (not header or header == self.header)
        self._last_run = -1
        # --resume rewrites a kept file in the canonical order (check_table has dropped every other row);
        # reading a finished table back (the CLI's summary, with no swept keys) never writes
        if plan is not None and header and (damaged or header != self.header):
            self._rewrite(keep)

    @property
    def header(self) -> list[str]:
        """The file's columns (canonical order)."""
        return self._header

    @header.setter
    def header(self, columns: list[str]) -> None:
        self._header = columns
        self._columns = frozenset(columns)  # what append asks of every row: no column beyond these

    def _trusted(
        self, plan: Any, known: set[str], notice: Callable[[str], None] | None
    ) -> tuple[list[str], list[dict[str, str]], bool]:
        """The rows of the file that pass every check; the file kept as ``results.csv.damaged`` if any fails."""
        from fuzzy_mujoco.study.resume import check_table

        header, rows, problems = check_table(self.path, plan, self.swept, known)
        if problems:
            damaged = self.path.with_name(CSV_NAME + DAMAGED_SUFFIX)
            os.replace(self.path, damaged)  # a rename: never follows a symlink planted as the target
            text = (
                f"{self.path}: {problems[0]}"
                + (f" (and {len(problems) - 1} more problems)" if len(problems) > 1 else "")
                + f"; those runs will run again, the file as it was is kept as {damaged.name}"
            )
            (notice or _warn)(text)
        return header, rows, bool(problems) or not _ends_a_line(self.path)

    def rows(self) -> list[dict[str, str]]:
        """The finished rows now in the file, sorted by run (the first of any duplicate)."""
        _, rows = read_rows(self.path)
        seen: dict[int, dict[str, str]] = {}
        for r in rows:
            if r.get("status") in FINISHED:
                seen.setdefault(int(r["run"]), r)
        return [seen[k] for k in sorted(seen)]

    def _rewrite(self, rows: list[dict[str, str]]) -> None:
        self.close()
        text = _csv_text(self.header, ({c: r.get(c) or "" for c in self.header} for r in rows))
        atomic_write_bytes(self.path, text.encode("utf-8"))

    def _open(self) -> Any:
        if self._file is None:
            if self.path.is_symlink():
                raise FuzzyMujocoError(f"{self.path}: is a symlink; refusing to write through it")
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
            self._file = os.fdopen(fd, "a", newline="", encoding="utf-8")
            self._writer = csv.writer(self._file, lineterminator="\n")
        return self._file

    def append(self, row: dict[str, str]) -> None:
        """Append one finished row (flushed at once); widen the header first if the row needs it."""
        run = int(row["run"])
        if run in self.done:
            return
        if not self.header or not row.keys() <= self._columns:
            self.header = order_columns(set(self.header) | set(row), self.swept)
            self._rewrite(self.rows())
        f = self._open()
        self._writer.writerow([row.get(c, "") for c in self.header])  # what csv.DictWriter writes of the row
        f.flush()
        self.done.add(run)
        if run < self._last_run or row.get("status") not in FINISHED:
            self._sorted = False
        self._last_run = max(self._last_run, run)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
            self._writer = None

    def finalise(self) -> Path:
        """Rewrite ``results.csv`` sorted by run (canonical columns); Parquet too when pyarrow is there."""
        self.close()
        if self.path.is_file():
            if not self._sorted:
                self._rewrite(self.rows())
        else:
            atomic_write_bytes(self.path, (",".join(order_columns(set(), self.swept)) + "\n").encode())
        write_parquet(self.folder)
        return self.path


def write_parquet(folder: Path) -> Path | None:
    """``results.parquet`` from ``results.csv`` (types inferred by pyarrow); None without pyarrow."""
    try:
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq
    except ImportError:
        return None
    import pyarrow as pa

    table = pacsv.read_csv(folder / CSV_NAME)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return atomic_write_bytes(folder / PARQUET_NAME, sink.getvalue().to_pybytes())


def parse_cell(text: str) -> Any:
    """A cell back to a value: int, float, bool, None (empty) or the text itself."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def read_table(folder: str | Path) -> list[dict[str, Any]]:
    """``results.csv`` of a sweep folder as a list of rows (dicts of parsed values), in file order."""
    folder = Path(folder)
    if not (folder / CSV_NAME).is_file():
        raise FuzzyMujocoError(f"{folder}: no {CSV_NAME}; not a sweep folder")
    _, rows = read_rows(folder / CSV_NAME)
    return [{k: parse_cell(v) for k, v in r.items()} for r in rows]


def load_sweep(folder: str | Path) -> Any:
    """The table of a sweep folder as a pandas DataFrame (one row per run, sorted by run).

    Raises
    ------
    FuzzyMujocoError
        If pandas is not installed (``pip install "fuzzy-mujoco[studies]"``) or ``folder`` is not a sweep.
    """
    try:
        import pandas as pd
    except ImportError:
        raise FuzzyMujocoError('load_sweep needs pandas: pip install "fuzzy-mujoco[studies]"') from None
    folder = Path(folder)
    if not (folder / CSV_NAME).is_file():
        raise FuzzyMujocoError(f"{folder}: no {CSV_NAME}; not a sweep folder")
    df = pd.read_csv(folder / CSV_NAME, keep_default_na=False, na_values=[""])
    return df.sort_values("run", kind="stable").reset_index(drop=True)
