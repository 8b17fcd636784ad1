"""Reading measured logs: CSV and MATLAB ``.mat`` files with a column mapping.

A log is a time base plus named signals of equal length, checked on the way
in: a missing column, NaN or infinity, time that does not increase or is not
evenly sampled, and signals of different lengths are refused with a
``ValueError`` that says what and where.

Sources (the values of ``columns`` and ``time``):

- a string: a CSV header name, or a MATLAB variable holding a vector or a
  single number (a single number goes to :attr:`Log.scalars`);
- ``"name:k"`` or ``("name", k)``: column ``k`` (from 0) of a 2-D MATLAB
  variable, e.g. ``"data:3"``;
- an integer: a CSV column by position (from 0).

Several files with their own time bases (a drive's trace at 1.5 kHz, a load
cell at 2 kHz) make one log: give :func:`load_log` a list of :class:`File`,
each with its columns, time, time offset and unit scales; the signals are
linearly interpolated onto one time base (``resample``) inside the span every
file covers, never extrapolated.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._config import real_number

__all__ = ["Log", "File", "load_log", "check_time", "check_signal"]

Source = Union[str, int, Tuple[str, int]]

_TEXT = (".csv", ".txt", ".tsv", ".dat")


@dataclass(frozen=True, eq=False)
class Log:
    """A measured run: time and named signals, all 1-D float64 of one length.

    Attributes
    ----------
    t : ndarray
        Time, s (after ``time_scale``), evenly spaced and increasing.
    signals : mapping of str to ndarray
        The mapped columns, one value per sample, in the file's units.
    scalars : mapping of str to float
        Mapped MATLAB variables that hold a single number (e.g. a gain).
    path : Path
        The file read (the first, for several).
    paths : tuple of Path
        Every file read.
    """

    t: np.ndarray
    signals: Mapping[str, np.ndarray]
    scalars: Mapping[str, float]
    path: Path
    paths: Tuple[Path, ...] = ()

    @property
    def ts(self) -> float:
        """Sample period, s (mean spacing of ``t``)."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))

    def __getitem__(self, name: str) -> Union[np.ndarray, float]:
        if name in self.signals:
            return self.signals[name]
        if name in self.scalars:
            return self.scalars[name]
        raise KeyError(f"{name!r} is not in this log: it has {sorted({**self.signals, **self.scalars})}")

    def __len__(self) -> int:
        return len(self.t)


def check_time(t: "npt.ArrayLike", *, name: str = "t", tolerance: float = 1e-3) -> np.ndarray:
    """Check that ``t`` is a finite, increasing, evenly spaced 1-D time base; return it as float64.

    Parameters
    ----------
    t : array_like
        Time, s.
    name : str
        What to call it in error messages.
    tolerance : float
        Largest allowed deviation of a step from the mean step, relative to
        it: finite and >= 0 (a NaN would let every step pass).

    Raises
    ------
    ValueError
        Naming ``name`` and the first offending sample.
    """
    _tolerance(tolerance)
    t = check_signal(name, t)
    if len(t) < 2:
        raise ValueError(f"{name} must have at least 2 samples, got {len(t)}")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise ValueError(f"{name} must increase: {name}[{k}] = {float(t[k])!r} <= "
                         f"{name}[{k - 1}] = {float(t[k - 1])!r}")
    mean = (t[-1] - t[0]) / (len(t) - 1)
    worst = int(np.argmax(np.abs(dt - mean)))
    if abs(dt[worst] - mean) > tolerance * mean:
        raise ValueError(
            f"{name} is not evenly sampled: step {float(dt[worst]):.6g} s at sample {worst + 1} differs from the mean "
            f"step {float(mean):.6g} s by more than tolerance = {tolerance} (relative); resample the log first"
        )
    return t


def _tolerance(tolerance: object) -> float:
    """A NaN tolerance would pass every step (comparisons with NaN are false): refuse it by name."""
    number = real_number("tolerance", tolerance)
    if not (math.isfinite(number) and number >= 0):
        raise ValueError(f"tolerance = {tolerance!r} is out of range: must be finite and >= 0 (relative step error)")
    return number


def check_signal(name: str, value: "npt.ArrayLike") -> np.ndarray:
    """``value`` as a finite 1-D float64 array (an (n, 1) or (1, n) one is flattened), or an error naming ``name``."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be an array of real numbers, got dtype {array.dtype}")
    array = np.squeeze(array) if array.ndim > 1 and min(array.shape) == 1 else array
    if array.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {array.shape}")
    array = np.asarray(array, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ValueError(f"{name} must be finite: {name}[{bad[0]}] = {float(array[bad[0]])} ({bad.size} such samples)")
    return array


def _positive(name: str, value: object, *, upper: float = math.inf, text: str = "") -> float:
    """A finite real number in (0, upper), or an error naming ``name`` and the range."""
    number = real_number(name, value)
    if not (math.isfinite(number) and 0 < number < upper):
        raise ValueError(f"{name} = {value} is out of range: must be finite and > 0{text}")
    return number


@dataclass(frozen=True)
class File:
    """One file of a log read from several (see :func:`load_log`).

    Attributes
    ----------
    path : str or Path
    columns : mapping of str to source
        Our name for each signal and where it is in this file.
    time, ts, time_scale, delimiter, skip, tolerance
        As for :func:`load_log`, for this file.
    offset : float
        Seconds added to this file's time (after ``time_scale``) to put it
        on the common clock of the others.
    scale : mapping of str to float
        Unit factor per signal, e.g. ``{"speed": 0.02 / 60}`` for rpm to m/s
        through a 20 mm-per-revolution rack.
    """

    path: Union[str, Path]
    columns: Mapping[str, Source]
    time: Optional[Source] = "t"
    ts: Optional[float] = None
    time_scale: float = 1.0
    offset: float = 0.0
    scale: Optional[Mapping[str, float]] = None
    delimiter: Optional[str] = None
    skip: int = 0
    tolerance: float = 1e-3


def _scaled(signals: Dict[str, np.ndarray], scalars: Dict[str, float], scale: Optional[Mapping[str, float]]) -> None:
    for name, factor in (scale or {}).items():
        if name not in signals and name not in scalars:
            raise ValueError(f"scale names {name!r}, which is not a mapped column: {sorted({**signals, **scalars})}")
        real_number(f"scale[{name!r}]", factor)
        if not (math.isfinite(factor) and factor != 0):
            raise ValueError(f"scale[{name!r}] = {factor!r} is out of range: must be finite and non-zero")
        if name in signals:
            signals[name] = signals[name] * float(factor)
        else:
            scalars[name] = scalars[name] * float(factor)


def _load_files(files: Sequence[File], resample: Union[str, float], span: Optional[Tuple[float, float]]) -> Log:
    from ._resample import common_base, interpolate

    if not files or not all(isinstance(f, File) for f in files):
        raise TypeError("a log from several files takes a non-empty list of stribeck.io.File")
    bases: List[Tuple[str, np.ndarray]] = []
    timed: Dict[str, Tuple[np.ndarray, np.ndarray]] = {}
    scalars: Dict[str, float] = {}
    for f in files:
        real_number("offset", f.offset)
        if not math.isfinite(f.offset):
            raise ValueError(f"offset = {f.offset!r} is out of range: must be finite (s)")
        one = load_log(f.path, f.columns, time=f.time, ts=f.ts, time_scale=f.time_scale, delimiter=f.delimiter,
                       skip=f.skip, tolerance=f.tolerance, scale=f.scale)
        t = one.t + float(f.offset)
        bases.append((one.path.name, t))
        for name, x in {**one.signals, **one.scalars}.items():
            if name in timed or name in scalars:
                raise ValueError(f"signal {name!r} is mapped in more than one file")
        timed.update({name: (t, x) for name, x in one.signals.items()})
        scalars.update(one.scalars)
    base = common_base(bases, resample, span)
    signals = interpolate(base, timed)
    paths = tuple(Path(f.path) for f in files)
    return Log(t=base, signals=MappingProxyType(signals), scalars=MappingProxyType(scalars), path=paths[0],
               paths=paths)


def load_log(
    path: Union[str, Path, File, Sequence[File]],
    columns: Optional[Mapping[str, Source]] = None,
    *,
    time: Optional[Source] = "t",
    ts: Optional[float] = None,
    time_scale: float = 1.0,
    delimiter: Optional[str] = None,
    skip: int = 0,
    tolerance: float = 1e-3,
    scale: Optional[Mapping[str, float]] = None,
    resample: Union[str, float] = "first",
    span: Optional[Tuple[float, float]] = None,
) -> Log:
    """Read a CSV or MATLAB ``.mat`` log, or several files as one log, and check it.

    Parameters
    ----------
    path : str, Path, File or list of File
        ``.mat`` (MATLAB 5/7, read with :func:`scipy.io.loadmat`) or text
        (``.csv``, ``.txt``, ``.tsv``, ``.dat``: a header line of names, then
        rows of numbers; lines starting with ``#`` and non-numeric rows right
        after the header, such as a row of units, are skipped). A list of
        :class:`File` reads each with its own options (``columns`` and the
        per-file keywords then stay unset) and interpolates every signal
        linearly onto one time base (``resample``).
    columns : mapping of str to source
        Our name for each signal and where it is in the file (see the module
        docs), e.g. ``{"position": "qm", "drive": "vir", "gain": "gtau"}``.
    time : source or None
        Where the time is; ``None``: there is none, use ``ts``.
    ts : float or None
        Sample period, s, when ``time`` is ``None``.
    time_scale : float
        Factor that turns the file's time unit into seconds (1e-3 for ms).
    delimiter : str or None
        Text files only; ``None``: the first of ``,``, ``;``, tab found in the
        header, else whitespace.
    skip : int
        Text files only: lines before the header line.
    tolerance : float
        Allowed unevenness of the time steps (see :func:`check_time`).
    scale : mapping of str to float or None
        Unit factor per signal (or scalar), applied after reading.
    resample : {"first", "finest", "coarsest"} or float
        Several files: the time base is the first file's samples, the
        finest- or coarsest-sampled file's, or an even grid of this period
        (s); always cut to the span every file covers.
    span : (float, float) or None
        Several files: keep this time span (s), which every file must cover.

    Returns
    -------
    Log

    Raises
    ------
    ValueError
        Naming the file: a missing file, an unknown file type, a file that
        cannot be read (truncated, empty or damaged .mat, a binary or
        non-UTF-8 text file, no permission), a missing column or a variable
        that is not numbers, NaN/inf, time not increasing or unevenly
        sampled, signals of different lengths; files that do not overlap or
        a span they do not all cover; ``tolerance`` not finite and >= 0.
    """
    if isinstance(path, File):
        path = [path]
    if isinstance(path, (list, tuple)) and path and isinstance(path[0], File):
        if columns is not None:
            raise TypeError("with stribeck.io.File sources, the columns go in each File")
        return _load_files(list(path), resample, span)
    if span is not None or resample != "first":
        raise ValueError("resample and span are for a log from several files: give a list of stribeck.io.File")
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str, a path, a File or a list of File, got {type(path).__name__}")
    path = Path(path)
    if not isinstance(columns, Mapping) or not columns:
        raise TypeError("columns must be a non-empty mapping of signal names to sources, e.g. {'position': 'qm'}")
    if time is None and ts is None:
        raise ValueError("time = None needs ts: the sample period, s")
    if not (isinstance(time_scale, (int, float)) and math.isfinite(time_scale) and time_scale > 0):
        raise ValueError(f"time_scale = {time_scale!r} is out of range: must be finite and > 0")
    _tolerance(tolerance)
    if not path.is_file():
        raise ValueError(f"path = {str(path)!r}: no such file")
    suffix = path.suffix.lower()
    if suffix != ".mat" and suffix not in _TEXT:
        raise ValueError(f"path = {str(path)!r}: unknown log type {suffix!r}: must be .mat or one of {_TEXT}")
    try:
        return _load_one(path, suffix, columns, time, ts, time_scale, delimiter, skip, tolerance, scale)
    except ValueError as e:  # whatever is wrong with the contents, say which file it is in
        if path.name in str(e):
            raise
        raise ValueError(f"{path}: {e}") from None


def _load_one(path: Path, suffix: str, columns: Mapping[str, Source], time: Optional[Source], ts: Optional[float],
              time_scale: float, delimiter: Optional[str], skip: int, tolerance: float,
              scale: Optional[Mapping[str, float]]) -> Log:
    table: Union[_MatTable, _TextTable]
    table = _MatTable(path) if suffix == ".mat" else _TextTable(path, delimiter=delimiter, skip=skip)
    wanted: Dict[str, Source] = dict(columns)
    if time is not None:
        if "t" in wanted:
            raise ValueError("columns must not map 't': the time comes from the time keyword")
        wanted = {"t": time, **wanted}
    signals: Dict[str, np.ndarray] = {}
    scalars: Dict[str, float] = {}
    for name, source in wanted.items():
        values = table.get(name, source)
        if values.size == 1 and name != "t":
            scalars[name] = float(check_signal(f"{name} ({source!r})", values.ravel())[0])
        else:
            signals[name] = check_signal(f"{name} ({source!r})", values)
    lengths = {name: len(v) for name, v in signals.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"the signals of {path.name} have different lengths: {lengths}")
    if time is not None:
        t = check_time(signals.pop("t") * float(time_scale), name=f"time ({time!r})", tolerance=tolerance)
    else:
        if not (isinstance(ts, (int, float)) and math.isfinite(ts) and ts > 0):
            raise ValueError(f"ts = {ts!r} is out of range: must be finite and > 0 s")
        n = next(iter(lengths.values()), 0)
        t = np.arange(n, dtype=np.float64) * float(ts)
    if not signals:
        raise ValueError("columns must map at least one signal with one value per sample")
    _scaled(signals, scalars, scale)
    return Log(t=t, signals=MappingProxyType(signals), scalars=MappingProxyType(scalars), path=path, paths=(path,))


def _split(source: Source) -> Tuple[Union[str, int], Optional[int]]:
    if isinstance(source, tuple) and len(source) == 2 and isinstance(source[0], str) and isinstance(source[1], int):
        return source[0], source[1]
    if isinstance(source, bool) or not isinstance(source, (str, int)):
        raise TypeError(f"a column source must be a str, an int or a (str, int) pair, got {source!r}")
    return source, None


class _MatTable:
    def __init__(self, path: Path) -> None:
        try:
            import scipy.io
        except ImportError as e:  # pragma: no cover - scipy is a dependency of stribeck
            raise ImportError("reading .mat logs needs scipy, a dependency of stribeck missing here: "
                              "pip install 'scipy>=1.10,<2'") from e
        try:
            self.data = {k: v for k, v in scipy.io.loadmat(str(path)).items() if not k.startswith("__")}
        except NotImplementedError as e:
            raise ValueError(f"{path.name} is a MATLAB v7.3 (HDF5) file: save it with -v7 to read it here") from e
        except Exception as e:  # noqa: BLE001 - a damaged file fails inside scipy in many ways (IndexError,
            # OSError, MatReadError, zlib.error, ...): each is the same news to the user
            raise ValueError(f"{path} is not a readable MATLAB 5/7 .mat file (truncated or damaged?): "
                             f"{type(e).__name__}: {e}") from None
        self.name = path.name

    def get(self, name: str, source: Source) -> np.ndarray:
        key, column = _split(source)
        if isinstance(key, str) and column is None and key not in self.data:
            m = re.fullmatch(r"(.+):(\d+)", key)
            if m:
                key, column = m.group(1), int(m.group(2))
        if not isinstance(key, str) or key not in self.data:
            raise ValueError(
                f"{name} = {source!r}: no variable {key!r} in {self.name}; it has {sorted(self.data)}"
            )
        value = np.asarray(self.data[key])
        if value.dtype.kind not in "iuf":  # a struct, cell, string or complex variable holds no signal
            raise ValueError(f"{name} = {source!r}: {key!r} in {self.name} is not an array of real numbers "
                             f"(MATLAB class {value.dtype})")
        if column is None:
            if value.ndim > 1 and min(value.shape) > 1:
                raise ValueError(
                    f"{name} = {source!r}: {key!r} in {self.name} has shape {value.shape}; "
                    f"name a column, e.g. '{key}:0'"
                )
            return value
        if value.ndim != 2 or not 0 <= column < value.shape[1]:
            raise ValueError(
                f"{name} = {source!r}: column {column} is out of range for {key!r} of shape {value.shape}"
            )
        return value[:, column]


class _TextTable:
    def __init__(self, path: Path, *, delimiter: Optional[str], skip: int) -> None:
        if isinstance(skip, bool) or not isinstance(skip, int) or skip < 0:
            raise ValueError(f"skip = {skip!r} is out of range: must be an integer >= 0")
        if delimiter is not None and not (isinstance(delimiter, str) and delimiter):
            raise ValueError(f"delimiter = {delimiter!r} is out of range: must be None or a non-empty string")
        try:
            text = path.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as e:
            raise ValueError(f"{path} is not a UTF-8 text log: byte {e.start} is {e.object[e.start:e.start + 1]!r} "
                             f"(a binary file?)") from None
        except OSError as e:
            raise ValueError(f"{path} cannot be read: {e.strerror or e}") from None
        lines = [ln.strip() for ln in text.splitlines()[skip:]]
        lines = [ln for ln in lines if ln and not ln.startswith("#")]
        if not lines:
            raise ValueError(f"{path.name} has no header line after skip = {skip} lines")
        if delimiter is None:
            delimiter = next((d for d in (",", ";", "\t") if d in lines[0]), None)
        self.header = [h.strip().strip('"') for h in lines[0].split(delimiter)]
        rows: List[List[float]] = []
        for number, line in enumerate(lines[1:], start=2):
            cells = line.split(delimiter)
            try:
                row = [float(c) for c in cells]
            except ValueError:
                if not rows:
                    continue  # a row of units under the header
                raise ValueError(f"{path.name}: data row {number} is not numeric: {line[:80]!r}") from None
            if len(row) != len(self.header):
                raise ValueError(
                    f"{path.name}: data row {number} has {len(row)} values, the header has {len(self.header)}"
                )
            rows.append(row)
        self.data = np.array(rows, dtype=np.float64).reshape(-1, len(self.header))
        self.name = path.name

    def get(self, name: str, source: Source) -> np.ndarray:
        key, column = _split(source)
        if column is not None:
            raise ValueError(f"{name} = {source!r}: (name, column) sources are for .mat files; use the header name")
        if isinstance(key, int):
            if not 0 <= key < len(self.header):
                raise ValueError(f"{name} = {key}: column index out of range: must be in [0, {len(self.header) - 1}]")
            return self.data[:, key]
        if key not in self.header:
            raise ValueError(f"{name} = {key!r}: no column {key!r} in {self.name}; it has {self.header}")
        return self.data[:, self.header.index(key)]
