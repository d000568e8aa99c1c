"""A batch manifest: a CSV file, a row per trial, read into the single-trial command each row
stands for (:class:`TrialSpec`).

Columns ``trial,model,coordinates,loads,reserves,start,end,lowpass,analysis,muscles``:
``trial``, ``model``, ``coordinates``, ``loads`` and ``analysis`` are required (columns and
cells); ``reserves``, ``start``, ``end``, ``lowpass`` and ``muscles`` may be left out or empty
and then take the single-trial command's defaults. ``analysis`` is ``static``,
``dynamic-inverse`` or ``report``; ``static`` and ``dynamic-inverse`` run with ``--contact`` (the
ground reactions of ``loads`` give the joint contact forces), ``dynamic-inverse`` with
``--quiet``. Relative paths are resolved from the manifest's folder.

Every row is checked before anything runs or is written: an unknown or missing column, an
unknown analysis, a file that does not exist, a value the command refuses (``--muscles``,
a number) is a :class:`ManifestError` naming the manifest, its line and the column. A file that
exists but does not read (or a solve that fails) is the trial's own failure, recorded by the
batch while the other trials go on.

Each spec carries a digest of what its outputs depend on (the command's options, the contents
of its input files, the staticdyn version): a batch skips a trial whose folder holds a
successful run of the same digest.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

from staticdyn.errors import DataError

#: The manifest's columns, in the documented order.
COLUMNS = ("trial", "model", "coordinates", "loads", "reserves", "start", "end", "lowpass",
           "analysis", "muscles")
#: Columns (and cells) a manifest must have.
REQUIRED = ("trial", "model", "coordinates", "loads", "analysis")
#: analysis → the ``staticdyn`` command and its fixed options.
ANALYSES = {"static": ("static", "--contact"),
            "dynamic-inverse": ("dynamic-inverse", "--contact", "--quiet"),
            "report": ("report",)}
#: Columns holding a file path, and the command option of each column.
PATH_COLUMNS = ("coordinates", "loads", "reserves")
OPTIONS = {"model": "--model", "coordinates": "--coordinates", "loads": "--loads",
           "reserves": "--reserves", "start": "--start", "end": "--end",
           "lowpass": "--lowpass", "muscles": "--muscles"}
#: Files a batch writes beside the trial folders (no trial may take their names).
BATCH_FILES = ("batch_summary.csv", "batch_results.csv")
TRIAL_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


class ManifestError(DataError):
    """A manifest the batch cannot run: the message names the file, the line and the column."""


@dataclass(frozen=True)
class TrialSpec:
    """One manifest row as the single-trial command it stands for.

    Attributes
    ----------
    trial : the row's name, and its output folder's.
    analysis : ``static``, ``dynamic-inverse`` or ``report``.
    line : the row's line in the manifest (the header is line 1).
    argv : the ``staticdyn`` arguments without ``--out`` (absolute paths).
    digest : sha256 of the options and the input files' contents (and the staticdyn version).
    """

    trial: str
    analysis: str
    line: int
    argv: tuple[str, ...]
    digest: str

    @property
    def model(self) -> str:
        """The ``--model`` value (a built-in name or a model file path)."""
        return self.argv[self.argv.index("--model") + 1]

    def command_line(self, out: str | Path) -> str:
        """The single-trial command writing what this trial writes into ``out``."""
        return shlex.join(["staticdyn", *self.argv, "--out", str(out)])


def _file_digest(path: Path, memo: dict[Path, str]) -> str:
    if path not in memo:
        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        memo[path] = digest.hexdigest()
    return memo[path]


def _loads_datafile(path: Path) -> Path | None:
    """The ``<datafile>`` an ExternalLoads file names, if it reads and exists (its contents
    enter the digest; a file that does not read fails the trial, not the manifest)."""
    import xml.etree.ElementTree as ET

    try:
        text = ET.parse(path).getroot().findtext(".//datafile")
    except (ET.ParseError, OSError, ValueError):
        return None
    if not text or not text.strip():
        return None
    datafile = Path(text.strip())
    datafile = datafile if datafile.is_absolute() else path.parent / datafile
    return datafile if datafile.is_file() else None


def _parse_error(argv: list[str]) -> str | None:
    """The command line parser's one-line complaint about ``argv``, or None."""
    from staticdyn.cli import build_parser

    captured = io.StringIO()
    try:
        with contextlib.redirect_stderr(captured):
            build_parser().parse_args(argv)
    except SystemExit:
        lines = [line for line in captured.getvalue().splitlines() if line.strip()]
        return lines[-1].split("error: ", 1)[-1] if lines else "refused"
    return None


class _Rows:
    """Checks of one manifest's rows, with the manifest's name in every message."""

    def __init__(self, path: Path) -> None:
        self.path, self.base = path, path.parent
        self.names: dict[str, int] = {}
        self.digests: dict[Path, str] = {}
        self._builtin: list[str] | None = None

    def fail(self, line: int, column: str | None, message: str, trial: str = "") -> None:
        where = f"{self.path} line {line}" + (f" (trial {trial!r})" if trial else "")
        raise ManifestError(f"{where}, column {column}: {message}" if column
                            else f"{where}: {message}")

    def file(self, line: int, trial: str, column: str, cell: str) -> Path:
        path = Path(cell).expanduser()
        path = (path if path.is_absolute() else self.base / path).resolve()
        if not path.is_file():
            self.fail(line, column, f"no such file {str(path)!r}", trial)
        return path

    def model(self, line: int, trial: str, cell: str) -> tuple[str, str]:
        """(``--model`` value, its identity in the digest)."""
        if Path(cell).suffix in (".osim", ".json") or "/" in cell:
            path = self.file(line, trial, "model", cell)
            return str(path), "sha256:" + _file_digest(path, self.digests)
        if self._builtin is None:
            from staticdyn.model.builtin import list_models

            self._builtin = list_models()
        if cell not in self._builtin:
            self.fail(line, "model", f"{cell!r} is neither a built-in model "
                      f"({', '.join(self._builtin)}) nor an .osim/.json file", trial)
        return cell, cell

    def spec(self, line: int, row: dict[str, str]) -> TrialSpec:
        trial = row["trial"]
        if not trial:
            self.fail(line, "trial", "empty (every row needs a trial name)")
        if not TRIAL_NAME.fullmatch(trial) or trial in BATCH_FILES:
            self.fail(line, "trial", f"{trial!r} is not a folder name the batch can use "
                      "(letters, digits, '.', '_', '-', not starting with '.' or '-', not "
                      f"{' or '.join(BATCH_FILES)})")
        if trial in self.names:
            self.fail(line, "trial", f"{trial!r} repeats line {self.names[trial]}", trial)
        self.names[trial] = line
        for column in REQUIRED[1:]:
            if not row[column]:
                self.fail(line, column, "empty (required)", trial)
        analysis = row["analysis"]
        if analysis not in ANALYSES:
            self.fail(line, "analysis", f"unknown analysis {analysis!r} (one of "
                      f"{', '.join(ANALYSES)})", trial)
        argv, identity = list(ANALYSES[analysis]), list(ANALYSES[analysis])
        for column, option in OPTIONS.items():
            cell = row.get(column, "")
            if not cell:
                continue
            if column == "model":
                value, known = self.model(line, trial, cell)
            elif column in PATH_COLUMNS:
                path = self.file(line, trial, column, cell)
                value, known = str(path), "sha256:" + _file_digest(path, self.digests)
                datafile = _loads_datafile(path) if column == "loads" else None
                if datafile is not None:
                    known += "+sha256:" + _file_digest(datafile, self.digests)
            else:
                value = known = cell
            argv += [option, value]
            identity += [option, known]
        problem = _parse_error([*argv, "--out", str(self.base / trial)])
        if problem:
            option = re.match(r"argument (--[\w-]+)", problem)
            column = next((c for c, o in OPTIONS.items() if option and o == option[1]), None)
            self.fail(line, column, problem[option.end() + 2:] if column else problem, trial)
        from staticdyn.cli import version

        digest = hashlib.sha256(json.dumps({"argv": identity, "staticdyn": version()})
                                .encode()).hexdigest()
        return TrialSpec(trial=trial, analysis=analysis, line=line, argv=tuple(argv),
                         digest=digest)


def read_manifest(manifest: str | Path) -> list[TrialSpec]:
    """The trials of a manifest CSV, every row checked (module docstring).

    Parameters
    ----------
    manifest : path of the CSV file (UTF-8, a header line, then a row per trial; blank lines
        are skipped).

    Returns
    -------
    list of TrialSpec
        In the manifest's order.

    Raises
    ------
    ManifestError
        The first problem found, naming the manifest, the line and the column.
    FileNotFoundError
        If the manifest does not exist.
    """
    path = Path(manifest).expanduser().resolve()
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such manifest file")
    rows = _Rows(path)
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.reader(handle)
        header = [cell.strip() for cell in next(reader, [])]
        if not any(header):
            rows.fail(1, None, f"empty manifest (expected a header line: {','.join(COLUMNS)})")
        unknown = [c for c in header if c not in COLUMNS]
        if unknown:
            rows.fail(1, unknown[0], f"unknown column (the columns: {','.join(COLUMNS)})")
        repeated = [c for c in header if header.count(c) > 1]
        if repeated:
            rows.fail(1, repeated[0], "repeated column")
        missing = [c for c in REQUIRED if c not in header]
        if missing:
            rows.fail(1, missing[0], f"missing column (required: {','.join(REQUIRED)})")
        specs = []
        for cells in reader:
            line = reader.line_num
            if not any(cell.strip() for cell in cells):
                continue
            if len(cells) > len(header):
                rows.fail(line, None, f"{len(cells)} cells for {len(header)} columns")
            row = dict.fromkeys(COLUMNS, "")
            row.update(zip(header, (cell.strip() for cell in cells), strict=False))
            specs.append(rows.spec(line, row))
    if not specs:
        rows.fail(2, None, "no trials (a header line and no rows)")
    return specs


__all__ = ["ANALYSES", "COLUMNS", "ManifestError", "REQUIRED", "TrialSpec", "read_manifest"]
