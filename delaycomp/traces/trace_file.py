"""Trace files: one HDF5 file per scenario run, the only thing figures and reports read.

A :class:`~delaycomp.results.SimResult` is written once by :func:`write_traces`; everything
downstream (``delaycomp plot``, ``delaycomp inspect``, ``delaycomp report``) reads the file back
with :func:`read_traces`, so any figure can be redrawn without re-simulating. The layout is pinned
and documented in ``docs/traces.md`` (a test checks the two agree)::

    /                                  root attributes: scenario, resolved_yaml, versions, ...
    cases/<case>/                      case attributes: status, diverged_at, warnings, ...
    cases/<case>/t, r, u, d, y, ...    signals (1-D, attribute ``units``)
    cases/<case>/dob/d_hat             block signals: a ``/`` in the name nests
    cases/<case>/metrics               attributes: one per metric
    cases/<case>/margins               attributes gm_db, pm_deg, ...; datasets *_crossings
    cases/<case>/frequency             datasets omega, L_re, L_im
    cases/<case>/loops/<loop>/...      the same margins/frequency for every analysed loop

The file is written to a temporary file next to the target and renamed over it with
:func:`os.replace`, so a crash leaves either the old file or the new one, never half a file.
"""

from __future__ import annotations

import datetime
import functools
import importlib.metadata
import json
import math
import os
import platform
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._version import __version__
from ..atomic_files import atomic_path
from ..errors import TraceError
from ..json_text import dumps_json
from ..results import STANDARD_SIGNALS, Margins, SimResult, divergence_text
from . import layout
from .dims import attach, is_dimension_only, make_coordinate
from .layout import Checker, open_checked

# h5py (0.1 s) is imported where a file is read or written: `validate` and the figure kinds'
# option models do not load it
if TYPE_CHECKING:
    import h5py

__all__ = [
    "DEPENDENCIES",
    "FORMAT",
    "FORMAT_VERSION",
    "RESERVED_GROUPS",
    "CaseTrace",
    "TraceFile",
    "attr_value",
    "checkout_of",
    "git_commit",
    "git_dirty",
    "inspect_traces",
    "provenance",
    "read_traces",
    "sweep_summary",
    "write_trace_content",
    "write_traces",
]

#: Value of the root attribute ``format``: how a reader tells a delaycomp trace from other HDF5.
FORMAT = "delaycomp-traces"
#: Layout version (root attribute ``format_version``); bump on any incompatible layout change.
FORMAT_VERSION = 1
#: Distributions whose versions are recorded in the root attribute ``dependency_versions``.
DEPENDENCIES = ("numpy", "scipy", "control", "slycot", "numba", "h5py", "matplotlib")
#: Sub-groups of a case group that are not signals (a signal may not be named like them).
RESERVED_GROUPS = ("metrics", "margins", "frequency", "loops", "estimates")

# Arrays at least this long are chunked and gzip-compressed; shorter ones stay contiguous, where
# the chunk index would cost more than compression saves.
_COMPRESS_MIN = 4096
# 16384 float64 = 128 KiB per chunk: large enough for good gzip ratios, small enough that
# reading a slice does not inflate the whole trace.
_CHUNK = 16384
_GZIP_LEVEL = 4

# Units of the datasets the writer itself names (signals carry the units the blocks declare).
_MARGIN_ARRAY_UNITS = {"phase_crossings": "rad/s, dB", "gain_crossings": "rad/s, deg"}
_MARGIN_ARRAY_COLUMNS = {"phase_crossings": ["omega", "gm_db"], "gain_crossings": ["omega", "pm_deg"]}
_DEFAULT_UNITS = {"t": "s", "tau": "s"}
# ``long_name`` of the coordinates and of the loop signals every case records (a block signal's
# is its name, e.g. ``dob/d_hat``)
_LONG_NAMES = {"t": "time", "omega": "angular frequency", "r": "reference r",
               "u": "control signal u", "d": "input disturbance d", "y": "plant output y",
               "y_meas": "measured output y + noise", "noise": "measurement noise",
               "tau": "input delay τ_i(t)"}


# --------------------------------------------------------------------------------------------
# Data read back
# --------------------------------------------------------------------------------------------

# eq=False: identity comparison; field-wise == on numpy arrays has no truth value.
@dataclass(eq=False)
class CaseTrace:
    """One case as read from a trace file.

    Attributes
    ----------
    name : str
        Case name (the group name under ``cases/``).
    t : ndarray
        Time, s.
    signals : dict[str, ndarray]
        Trace name → samples at ``t``, in file order (everything but ``t``; block signals keep
        their ``/`` names, e.g. ``dob/d_hat``).
    units : dict[str, str]
        Trace name → unit, including ``t``.
    status : str
        ``"ok"``, ``"diverged"`` or ``"failed"`` (the case could not be built or run: no
        signals, ``t`` empty, ``reason`` says why).
    diverged_at : float or None
        Divergence time, s (None when the case did not diverge). It depends on the bound:
        read it with :meth:`divergence_text`.
    margins : Margins or None
        The analysed loop's margins, when recorded.
    frequency : dict or None
        ``omega`` (rad/s) and complex ``L`` (plus any other stored response), when recorded.
    metrics : dict[str, float]
        Metric name → value.
    warnings : tuple of str
        Build and discretisation warnings.
    timing : dict[str, float]
        ``build_s``, ``compile_s``, ``run_s``, s.
    attrs : dict
        The case's extra attributes (``CaseResult.attrs``).
    raw_attrs : dict
        Every HDF5 attribute of the case group, as stored.
    estimates : dict
        Online estimators (RLS elements), element name → ``theta_final``, ``theta_t`` (s),
        ``theta_history``, ``P_trace_history``, ….
    loops : dict
        Further analysed loops (e.g. a DOB's inner loop), name → ``{"margins", "frequency",
        "description", "exact"}``; ``margins``/``frequency`` above are those of the case's
        chosen loop.
    reason : str
        Why a ``failed`` case failed; "" otherwise.
    divergence_bound : float
        The case's divergence bound (NaN in files written before it was recorded).
    diverged_signal : str or None
        The signal that stopped a diverged run, and ``diverged_value`` its value then.
    """

    name: str
    t: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    status: str
    diverged_at: float | None
    margins: Margins | None
    frequency: dict[str, np.ndarray] | None
    metrics: dict[str, float]
    warnings: tuple[str, ...]
    timing: dict[str, float] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)
    raw_attrs: dict[str, Any] = field(default_factory=dict)
    loops: dict[str, dict[str, Any]] = field(default_factory=dict)
    estimates: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    reason: str = ""
    divergence_bound: float = math.nan
    diverged_signal: str | None = None
    diverged_value: float = math.nan

    def divergence_text(self) -> str | None:
        """``"diverged at 100.4 s (|y| > 1000)"`` (``"failed at …"`` for a numerical fault), or
        None when the case did not diverge."""
        return divergence_text(self.diverged_at, self.diverged_signal, self.divergence_bound,
                               self.diverged_value, self.status)

    @property
    def n_samples(self) -> int:
        """Number of time samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Simulated time span ``t[-1] - t[0]``, s (0 for fewer than two samples)."""
        return float(self.t[-1] - self.t[0]) if self.t.size > 1 else 0.0

    def to_pandas(self):
        """As :meth:`delaycomp.results.CaseResult.to_pandas`."""
        from ..frames import to_pandas

        return to_pandas(self, STANDARD_SIGNALS)

    def to_timeresponse(self, outputs=None, inputs=None):
        """As :meth:`delaycomp.results.CaseResult.to_timeresponse`."""
        from ..frames import to_timeresponse

        return to_timeresponse(self, outputs, inputs)


@dataclass(eq=False)
class TraceFile:
    """A whole trace file, read into memory.

    Attributes
    ----------
    path : Path
        The file read.
    scenario : str
        Scenario name.
    resolved_yaml : str
        The fully resolved scenario text.
    seed : int
        Random seed of the run.
    source : str or None
        The scenario file, when known.
    case_order : list of str
        Case names in file order (``cases`` iterates in this order).
    cases : dict[str, CaseTrace]
        Case name → case.
    figure : dict
        The scenario's figure section (``kind``, ``signals``, ``title``, ``colors``).
    versions : dict[str, str or None]
        Dependency versions at write time (None: not installed).
    delaycomp_version : str
    git_commit : str or None
        Commit of the delaycomp checkout that wrote the file, when known.
    created_by : str
    attrs : dict
        Every root attribute, as stored.
    is_sweep : bool
        The file holds a ``sweep`` group (a sweep file: its figure kind is a sweep kind).
    """

    path: Path
    scenario: str
    resolved_yaml: str
    seed: int
    source: str | None
    case_order: list[str]
    cases: dict[str, CaseTrace]
    figure: dict[str, Any]
    versions: dict[str, str | None]
    delaycomp_version: str
    git_commit: str | None
    created_by: str
    attrs: dict[str, Any]
    is_sweep: bool = False

    def to_xarray(self):
        """As :meth:`delaycomp.results.SimResult.to_xarray`, the cases in file order."""
        from ..frames import to_xarray

        return to_xarray([self.cases[n] for n in self.case_order],
                         {"scenario": self.scenario, "seed": self.seed,
                          "source": self.source or ""}, STANDARD_SIGNALS)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------

def write_traces(result: SimResult, path: str | os.PathLike) -> Path:
    """Write a simulation result to one HDF5 trace file, atomically.

    Parameters
    ----------
    result : SimResult
        The run to store (cases are written in ``result.cases`` order, recorded as
        ``case_order``).
    path : str or path-like
        Target file, conventionally ``results/<scenario>/traces.h5``; parent folders are created.
        An existing file is replaced only once the new one is complete.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    TraceError
        The file cannot be written (folder not writable, disk full, target is a folder), or a
        case or signal name cannot be stored
        (a ``/`` in a case name, a signal named like a reserved sub-group).
    ValueError
        A signal's length differs from its case's time vector (a simulator bug).
    """
    import h5py

    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # A temporary file in the same folder, renamed over the target (atomic), with the mode
        # the umask gives; flushed to disk before the rename, or a power cut could leave a
        # renamed but empty file behind.
        with atomic_path(path, fsync=True) as tmp, h5py.File(tmp, "w") as f:
            write_trace_content(f, result)
    except OSError as err:
        if isinstance(err, TraceError):
            raise
        # Disk full, target is a folder, ...: a user-facing error naming the file.
        raise TraceError(f"{path}: cannot write trace file: {err}") from err
    return path


def write_trace_content(f: h5py.File, result: SimResult) -> None:
    """Write ``result`` (root attributes and ``cases/``) into ``f``, an empty HDF5 file open
    for writing: the content of :func:`write_traces`, for a writer that owns the file (the
    sweep writer starts its partial file with it).

    Raises
    ------
    TraceError, ValueError
        As :func:`write_traces`.
    """
    _write_root(f, result)
    cases = f.create_group("cases")
    for name, case in result.cases.items():
        _write_case(cases, name, case)


def _write_root(f: h5py.File, result: SimResult) -> None:
    version = __version__
    a = f.attrs
    a["format"] = FORMAT
    a["format_version"] = np.int64(FORMAT_VERSION)
    a["scenario"] = str(result.scenario)
    a["resolved_yaml"] = str(result.resolved_yaml)
    a["seed"] = np.int64(result.seed)
    a["delaycomp_version"] = version
    a["dependency_versions"] = json.dumps(_dependency_versions(), sort_keys=True)
    a["created_by"] = f"delaycomp {version} (delaycomp.traces.write_traces)"
    a["case_order"] = json.dumps(list(result.cases))
    a["figure_json"] = dumps_json(result.figure or {})
    if result.source is not None:
        a["source"] = str(result.source)
    # provenance: how, when and where the file was made
    a["overrides_json"] = json.dumps([str(o) for o in getattr(result, "overrides", ())])
    a["fast"] = np.bool_(getattr(result, "fast", False))
    a["command_line"] = json.dumps([str(arg) for arg in sys.argv])
    a["created_utc"] = _utc_timestamp()
    a["python_version"] = platform.python_version()
    a["platform"] = platform.platform()
    commit = git_commit()
    if commit:
        a["git_commit"] = commit
        dirty = git_dirty()
        if dirty is not None:
            a["git_dirty"] = np.bool_(dirty)


def _write_case(cases: h5py.Group, name: str, case) -> None:
    if not name or "/" in name or name in (".", ".."):
        raise TraceError(f"case name {name!r} cannot be stored in a trace file "
                         f"(it becomes an HDF5 group name: no '/', not empty)")
    g = cases.create_group(name)
    t = np.asarray(case.t, dtype=np.float64).reshape(-1)
    units = dict(case.units)
    make_coordinate(_write_array(g, "t", t, units.get("t", _DEFAULT_UNITS["t"])),
                    _LONG_NAMES["t"])

    order: list[str] = []
    for sig, values in case.signals.items():
        arr = np.asarray(values, dtype=np.float64).reshape(-1)
        if sig == "t":
            # Some simulators list t among the signals too; it must be the same time vector.
            if arr.shape != t.shape or not np.array_equal(arr, t, equal_nan=True):
                raise ValueError(f"case {name!r}: signals['t'] differs from the case's t")
            continue
        _check_signal_name(name, sig)
        if arr.shape != t.shape:
            raise ValueError(f"case {name!r}: signal {sig!r} has {arr.size} samples, "
                             f"t has {t.size}")
        ds = _write_array(g, sig, arr, units.get(sig, _DEFAULT_UNITS.get(sig, "")))
        ds.attrs["long_name"] = _LONG_NAMES.get(sig, sig)
        attach(ds, ["t"])  # a block signal dob/d_hat finds its case's t a group up
        order.append(sig)

    diverged_at = case.diverged_at
    a = g.attrs
    a["status"] = str(case.status)
    a["diverged_at"] = np.float64(math.nan if diverged_at is None else diverged_at)
    a["divergence_bound"] = np.float64(getattr(case, "divergence_bound", math.nan))
    a["diverged_signal"] = str(getattr(case, "diverged_signal", None) or "")
    a["diverged_value"] = np.float64(getattr(case, "diverged_value", math.nan))
    a["reason"] = str(getattr(case, "reason", "") or "")
    a["warnings"] = json.dumps([str(w) for w in case.warnings])
    a["metrics_json"] = dumps_json(dict(case.metrics))
    a["timing_json"] = dumps_json(dict(case.timing))
    a["signal_order"] = json.dumps(order)
    a["attrs_json"] = dumps_json(dict(case.attrs))

    m = g.create_group("metrics")
    for key, value in case.metrics.items():
        m.attrs[str(key)] = _scalar_attr(value)

    _write_loop(g, case.margins, case.frequency)
    estimates = getattr(case, "estimates", None) or {}
    if estimates:
        eg = g.create_group("estimates")
        for est_name, arrays in estimates.items():
            sub = eg.create_group(est_name.replace("/", "."))
            sub.attrs["element"] = est_name
            written = {key: _write_array(sub, key, np.asarray(value, dtype=np.float64),
                                         "s" if key == "theta_t" else "")
                       for key, value in arrays.items()}
            _estimate_dims(written)
    loops = getattr(case, "loops", None) or {}
    if loops:
        lg = g.create_group("loops")
        for loop_name, loop in loops.items():
            sub = lg.create_group(loop_name)
            sub.attrs["description"] = str(loop.get("description", ""))
            sub.attrs["exact"] = np.bool_(loop.get("exact", True))
            _write_loop(sub, loop.get("margins"), loop.get("frequency"))


def _write_loop(g: h5py.Group, margins, frequency) -> None:
    """``margins`` (attributes + crossing datasets) and ``frequency`` (omega, L_re, L_im)."""
    if margins is not None:
        mg = g.create_group("margins")
        items = margins.to_dict() if isinstance(margins, Margins) else dict(margins)
        for key, value in items.items():
            arr = np.asarray(value) if value is not None else None
            if arr is not None and arr.ndim >= 1:
                # Crossings are (n, 2): keep the shape even when there are none.
                arr = np.asarray(arr, dtype=np.float64)
                if key in _MARGIN_ARRAY_COLUMNS:
                    arr = arr.reshape(-1, 2)
                ds = _write_array(mg, key, arr, _MARGIN_ARRAY_UNITS.get(key, ""))
                if key in _MARGIN_ARRAY_COLUMNS:
                    ds.attrs["columns"] = json.dumps(_MARGIN_ARRAY_COLUMNS[key])
                    row = key.removesuffix("s")  # phase_crossings: one phase_crossing a row
                    attach(ds, [row, f"{row}_column"])
                else:
                    attach(ds, [f"{key}_dim{k}" for k in range(arr.ndim)])
            else:
                mg.attrs[str(key)] = _scalar_attr(value)

    if frequency is not None:
        fg = g.create_group("frequency")
        arrays: list[h5py.Dataset] = []
        for key, value in frequency.items():
            arr = np.asarray(value).reshape(-1)
            if np.iscomplexobj(arr):
                # HDF5 has no portable complex type; re/im pairs read anywhere.
                for part, values in (("re", arr.real), ("im", arr.imag)):
                    ds = _write_array(fg, f"{key}_{part}", values.astype(np.float64), "1")
                    ds.attrs["long_name"] = f"{'Re' if part == 're' else 'Im'} {key}(jω)"
                    arrays.append(ds)
            elif key == "omega":
                make_coordinate(_write_array(fg, key, arr.astype(np.float64), "rad/s"),
                                _LONG_NAMES["omega"])
            else:
                arrays.append(_write_array(fg, key, arr.astype(np.float64), ""))
        omega = fg.get("omega")
        for ds in arrays:
            # every response runs along omega (one that does not gets a dimension of its own)
            same = omega is not None and ds.shape == omega.shape
            attach(ds, ["omega"] if same else [f"{ds.name.rsplit('/', 1)[-1]}_dim0"])


def _estimate_dims(written: dict[str, h5py.Dataset]) -> None:
    """Dimensions of an estimator's arrays: ``theta_t`` (history times, a coordinate), ``theta``
    (the parameters) and ``theta2`` (P's second axis)."""
    if "theta_t" in written and written["theta_t"].ndim == 1:
        make_coordinate(written["theta_t"], "time of the recorded parameter history")
    known = {"theta_final": ["theta"], "theta_history": ["theta_t", "theta"],
             "P_trace_history": ["theta_t"], "P_final": ["theta", "theta2"]}
    for key, ds in written.items():
        if key == "theta_t" or ds.ndim == 0:
            continue
        dims = known.get(key)
        attach(ds, dims if dims is not None and len(dims) == ds.ndim else
               [f"{key}_dim{k}" for k in range(ds.ndim)])


def _check_signal_name(case: str, sig: str) -> None:
    parts = sig.split("/")
    if not sig or any(p in ("", ".", "..") for p in parts):
        raise TraceError(f"case {case!r}: signal name {sig!r} cannot be stored "
                         f"(empty path component)")
    if parts[0] in RESERVED_GROUPS or sig == "t":
        raise TraceError(f"case {case!r}: signal name {sig!r} collides with the reserved "
                         f"trace group {parts[0]!r} (reserved: {', '.join(RESERVED_GROUPS)}, t)")


def _write_array(g: h5py.Group, name: str, arr: np.ndarray, units: str) -> h5py.Dataset:
    kwargs: dict[str, Any] = {}
    if arr.size >= _COMPRESS_MIN:
        chunks = (min(arr.shape[0], _CHUNK), *arr.shape[1:])
        kwargs = {"chunks": chunks, "compression": "gzip", "compression_opts": _GZIP_LEVEL,
                  "shuffle": True}
    # A '/' in the name creates the intermediate groups (dob/d_hat → group dob, dataset d_hat).
    ds = g.create_dataset(name, data=arr, **kwargs)
    ds.attrs["units"] = str(units)
    return ds


def _scalar_attr(value: Any) -> Any:
    """A metric or margin value as an HDF5 attribute (None → NaN, bools stay bools)."""
    if value is None:
        return np.float64(math.nan)
    if isinstance(value, (bool, np.bool_)):
        return np.bool_(value)
    if isinstance(value, (int, np.integer)):
        return np.int64(value)
    if isinstance(value, (float, np.floating)):
        return np.float64(value)
    if isinstance(value, str):
        return value
    return dumps_json(value)


def _dependency_versions() -> dict[str, str | None]:
    # Read from the installed metadata, not by importing: importing numba or slycot only to ask
    # their version would cost seconds.
    out: dict[str, str | None] = {}
    for dist in DEPENDENCIES:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out


def _utc_timestamp() -> str:
    """Now (or ``SOURCE_DATE_EPOCH``, for reproducible files), ISO 8601 in UTC to the second."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    now = (datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc) if epoch.isdigit()
           else datetime.datetime.now(datetime.timezone.utc))
    return now.strftime("%Y-%m-%dT%H:%M:%SZ")


def _git(repo: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True,
                             timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


_PROJECT_NAME = re.compile(r"""^name\s*=\s*["']delaycomp["']\s*$""", re.M)


@functools.lru_cache(maxsize=1)
def _own_checkout() -> Path | None:
    return checkout_of(Path(__file__).resolve().parents[1])


def checkout_of(package: Path) -> Path | None:
    """The git work tree delaycomp's source in ``package`` is tracked in, or None.

    Installed into a user's project (``.venv/lib/.../site-packages/delaycomp``), the repository
    around the package is the user's, and its commit says nothing about delaycomp: a work tree
    counts only when its top level has a ``pyproject.toml`` naming delaycomp, the package is
    inside it and the package's ``__init__.py`` is tracked there.
    """
    package = Path(package).resolve()
    top = _git(package.parent, "rev-parse", "--show-toplevel")
    if not top:
        return None
    root = Path(top).resolve()
    try:
        package.relative_to(root)
        pyproject = (root / "pyproject.toml").read_text(encoding="utf-8")
    except (ValueError, OSError):
        return None
    if not _PROJECT_NAME.search(pyproject):
        return None
    if _git(root, "ls-files", "--error-unmatch", str(package / "__init__.py")) is None:
        return None
    return root


def git_commit() -> str | None:
    """``git rev-parse HEAD`` of delaycomp's own checkout when it runs from one, else None (an
    installed copy, no git, ...); recorded as the trace file's ``git_commit``."""
    root = _own_checkout()
    commit = _git(root, "rev-parse", "HEAD") if root is not None else None
    return commit or None


def git_dirty() -> bool | None:
    """Whether delaycomp's own checkout has uncommitted changes to tracked files (None: not run
    from a checkout); recorded as ``git_dirty`` beside ``git_commit``."""
    root = _own_checkout()
    status = (_git(root, "status", "--porcelain", "--untracked-files=no")
              if root is not None else None)
    return None if status is None else bool(status)


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------

def read_traces(path: str | os.PathLike) -> TraceFile:
    """Read a whole trace file into memory, checked against the pinned layout.

    Parameters
    ----------
    path : str or path-like
        A file written by :func:`write_traces`.

    Returns
    -------
    TraceFile

    Raises
    ------
    TraceError
        The file is missing, not HDF5, not a delaycomp trace, of a newer layout version, or
        does not hold the layout of docs/traces.md (a wrong type, rank, length or size, a soft
        or external link, external storage, text that is not UTF-8, JSON nested too deeply:
        :mod:`delaycomp.traces.layout`); the message names the file and the path inside it.
    """
    with open_checked(path) as (f, check):
        return _read_file(Path(path), f, check)


def _read_file(path: Path, f: h5py.File, check: Checker) -> TraceFile:
    attrs = check.attrs(f)
    fmt = check.text(f, "format", None)
    if fmt != FORMAT:
        raise TraceError(f"{path}: not a delaycomp trace file (root attribute 'format' is "
                         f"{fmt!r}, expected {FORMAT!r})")
    version = check.integer(f, "format_version", 0)
    if version > FORMAT_VERSION:
        raise TraceError(f"{path}: trace layout version {version} is newer than this delaycomp "
                         f"reads ({FORMAT_VERSION}); upgrade delaycomp")
    order = check.json(f, "case_order", check=layout.names_list)
    group = check.group(f, "cases")
    missing = [c for c in order if c not in group]
    if missing:
        raise TraceError(f"{path}: /@case_order: lists cases not in the file: "
                         f"{', '.join(missing)}")
    # Cases not in case_order (written by hand?) still read, after the listed ones.
    names = list(order) + sorted(c for c in group if c not in order)
    cases = {name: _read_case(check, check.group(group, name)) for name in names}
    _check_provenance(check, f)
    figure = check.json(f, "figure_json", {}, check=_figure_problem)
    versions = check.json(f, "dependency_versions", {}, check=layout.versions)
    return TraceFile(
        path=path,
        scenario=check.text(f, "scenario", max_chars=layout.MAX_LABEL_CHARS),
        resolved_yaml=check.text(f, "resolved_yaml", ""),
        seed=check.integer(f, "seed", 0),
        source=check.text(f, "source", None),
        case_order=names,
        cases=cases,
        figure=figure,
        versions=versions,
        delaycomp_version=check.text(f, "delaycomp_version", "unknown",
                                     max_chars=layout.MAX_LABEL_CHARS),
        git_commit=check.text(f, "git_commit", None, max_chars=layout.MAX_LABEL_CHARS),
        created_by=check.text(f, "created_by", ""),
        attrs=attrs,
        is_sweep=check.group(f, "sweep", required=False) is not None,
    )


def _check_provenance(check: Checker, f: h5py.File) -> None:
    """The provenance attributes the readers print have their pinned types."""
    for name in ("created_utc", "python_version", "platform"):
        check.text(f, name, None)
    for name in ("git_dirty", "fast"):
        check.boolean(f, name, None)
    for name in ("command_line", "overrides_json"):
        check.json(f, name, None, check=layout.list_of_str)


def _figure_problem(v: Any) -> str | None:
    """What is wrong with the common keys of ``figure_json`` (a kind's own options are
    checked by its model when the figure is drawn)."""
    if not isinstance(v, dict):
        return layout.object_(v)
    problem = layout.small_texts(v)
    if problem:
        return problem
    kind = v.get("kind", "time")
    if not isinstance(kind, str) or len(kind) > layout.MAX_LABEL_CHARS:
        return f"kind: expected a figure kind name, found {kind!r:.60}"
    for key in ("title", "legend_loc", "palette"):
        x = v.get(key)
        if x is not None and not isinstance(x, str):
            return f"{key}: expected a string, found {type(x).__name__}"
        if isinstance(x, str) and len(x) > layout.MAX_LABEL_CHARS:
            return f"{key}: {len(x)} characters, more than {layout.MAX_LABEL_CHARS}"
    signals = v.get("signals")
    if signals is not None and layout.list_of_str(signals):  # inspect prints them
        return f"signals: {layout.list_of_str(signals)}"
    for key in ("colors", "labels"):
        x = v.get(key)
        if x is None:
            continue
        if not isinstance(x, dict) or not all(isinstance(s, str) for s in x.values()):
            return f"{key}: expected a mapping of case names to strings"
        if any(len(s) > layout.MAX_LABEL_CHARS for s in x.values()):
            return f"{key}: a text longer than {layout.MAX_LABEL_CHARS} characters"
    return None


# attrs_json keys readers use, and what they must be
_CASE_ATTR_TYPES: dict[str, tuple[type, ...]] = {
    "dt": (int, float), "t_end": (int, float), "n_steps": (int,), "analysed_loop": (str,),
    "analysed_loop_exact": (bool,), "design": (dict,), "growth_signal": (str,)}


def _case_attrs_problem(v: Any) -> str | None:
    if not isinstance(v, dict):
        return layout.object_(v)
    design = v.get("design")
    if isinstance(design, dict) and not all(isinstance(d, dict) for d in design.values()):
        return "design: expected a mapping of element names to their design (mappings)"
    if isinstance(design, dict) and "plant" in design:  # every run records it (the report's DC ratios)
        problem = layout.polynomial_pair(design["plant"])
        if problem:
            return f"design.plant: {problem}"
    for key, types in _CASE_ATTR_TYPES.items():
        if key in v and (not isinstance(v[key], types)
                         or (bool not in types and isinstance(v[key], bool))):
            return f"{key}: expected {' or '.join(t.__name__ for t in types)}, found " \
                   f"{v[key]!r:.60}"
    return None


def _read_case(check: Checker, g: h5py.Group) -> CaseTrace:
    import h5py

    raw = check.attrs(g)
    name = g.name.rsplit("/", 1)[-1]
    if not name.isprintable() or len(name) > layout.MAX_LABEL_CHARS:
        raise check.fail(g, None, "a case name is printable text of at most "
                                  f"{layout.MAX_LABEL_CHARS} characters")
    status = check.text(g, "status", "ok")
    if status not in ("ok", "diverged", "failed"):
        raise check.fail(g, "status", f"expected ok, diverged or failed, found {status!r:.60}")
    if "signal_order" in g.attrs:
        order = check.json(g, "signal_order", check=layout.signal_names)
    else:
        # Files without the order attribute: every dataset outside the reserved groups.
        order = []

        def visit(name: str, obj: Any) -> None:
            if (isinstance(obj, h5py.Dataset) and name != "t" and not is_dimension_only(obj)
                    and name.split("/")[0] not in RESERVED_GROUPS):
                order.append(name)

        g.visititems(visit)
    t_ds = check.dataset(g, "t")
    t = check.time(t_ds)
    if status == "ok" and t.size == 0 and order:
        # a frequency sweep's nominal case records no time at all (no signals); a run that
        # finished recording signals has their samples
        raise check.fail(t_ds, None, f"an empty time vector in a case whose status is ok and "
                                     f"that records {len(order)} signal(s)")
    units = {"t": check.text(t_ds, "units", "", max_chars=layout.MAX_LABEL_CHARS)}
    signals: dict[str, np.ndarray] = {}
    for sig in order:
        if sig == "t" or sig.split("/")[0] in RESERVED_GROUPS:
            raise check.fail(g, "signal_order", f"{sig!r} is no signal name (reserved)")
        ds = check.dataset(g, sig)
        # the writer stores every signal as float64; an integer, boolean or enum one is not
        # a signal, and float16 (3 significant digits) is refused too
        signals[sig] = check.array(ds, ndim=1, kinds="f", length=t.size)
        if ds.dtype.itemsize < 4:
            raise check.fail(ds, None, f"data type {ds.dtype}: a signal is float32 or float64")
        units[sig] = check.text(ds, "units", "", max_chars=layout.MAX_LABEL_CHARS)

    margins, frequency = _read_loop(check, g)
    estimates = {}
    eg = check.group(g, "estimates", required=False)
    if eg is not None:
        for key in eg:
            sub = check.group(eg, key)
            element = check.text(sub, "element", key, max_chars=layout.MAX_LABEL_CHARS)
            if not element.isprintable():
                raise check.fail(sub, "element", "an element name is printable text")
            estimates[element] = _read_estimate(check, sub)
    loops = {}
    lg = check.group(g, "loops", required=False)
    if lg is not None:
        for loop_name in lg:
            sub = check.group(lg, loop_name)
            if not loop_name.isprintable() or len(loop_name) > layout.MAX_LABEL_CHARS:
                raise check.fail(sub, None, "a loop name is printable text of at most "
                                            f"{layout.MAX_LABEL_CHARS} characters")
            m, fr = _read_loop(check, sub)
            loops[loop_name] = {"margins": m, "frequency": fr,
                                "description": check.text(sub, "description", ""),
                                "exact": check.boolean(sub, "exact", True)}

    diverged = check.number(g, "diverged_at", math.nan)
    return CaseTrace(
        name=name,
        t=t,
        signals=signals,
        units=units,
        status=status,
        diverged_at=None if math.isnan(diverged) else diverged,
        margins=margins,
        frequency=frequency,
        metrics=check.json(g, "metrics_json", {}, check=layout.numbers),
        warnings=tuple(check.json(g, "warnings", [], check=layout.list_of_str)),
        timing=check.json(g, "timing_json", {}, check=layout.numbers),
        attrs=check.json(g, "attrs_json", {}, check=_case_attrs_problem),
        raw_attrs=raw,
        loops=loops,
        estimates=estimates,
        reason=check.text(g, "reason", ""),
        divergence_bound=check.number(g, "divergence_bound", math.nan),
        diverged_signal=check.text(g, "diverged_signal", "",
                                   max_chars=layout.MAX_LABEL_CHARS) or None,
        diverged_value=check.number(g, "diverged_value", math.nan),
    )


# an estimator's arrays: rank, and the axis lengths that must agree (theta: n, theta_t: m)
_ESTIMATE_DIMS = {"theta_final": ("n",), "theta_t": ("m",), "theta_history": ("m", "n"),
                  "P_trace_history": ("m",), "P_final": ("n", "n"), "n_samples": (),
                  "n_updates": ()}


def _read_estimate(check: Checker, sub: h5py.Group) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    sizes: dict[str, int] = {}
    for key in sub:
        ds = check.dataset(sub, key)
        if is_dimension_only(ds):
            continue
        dims = _ESTIMATE_DIMS.get(key)
        arr = check.array(ds, ndim=None if dims is None else len(dims), kinds="fiub")
        for axis, dim in enumerate(dims or ()):
            if sizes.setdefault(dim, arr.shape[axis]) != arr.shape[axis]:
                raise check.fail(ds, None, f"shape {arr.shape} disagrees with the estimator's "
                                           f"other arrays")
        out[key] = arr
    return out


def _read_loop(check: Checker, g: h5py.Group):
    margins = None
    mg = check.group(g, "margins", required=False)
    if mg is not None:
        check.attrs(mg)
        stored: dict[str, Any] = {k: check.scalar(mg, k) for k in mg.attrs}
        if "stable" in stored and not isinstance(stored["stable"], bool):
            raise check.fail(mg, "stable", f"expected a boolean, found {stored['stable']!r:.60}")
        for k, v in stored.items():
            if k != "stable" and isinstance(v, (bool, str)) and k in _MARGIN_NUMBERS:
                raise check.fail(mg, k, f"expected a number, found {v!r:.60}")
        z = stored.get("unstable_poles")
        if z is not None and not (isinstance(z, int) and z >= 0) and not (
                isinstance(z, float) and math.isnan(z)):
            raise check.fail(mg, "unstable_poles", f"expected a count of poles (an integer ≥ "
                                                   f"0), found {z!r:.60}")
        for k in mg:
            ds = check.dataset(mg, k)
            if is_dimension_only(ds):
                continue
            if k in _MARGIN_NUMBERS or k == "stable":
                raise check.fail(ds, None, "expected an attribute of the margins group, found "
                                           "a dataset")
            if k in _MARGIN_ARRAY_COLUMNS:
                arr = check.array(ds, ndim=2, kinds="fi")
                if arr.shape[1] != 2:
                    raise check.fail(ds, None, f"expected shape (k, 2), found {arr.shape}")
            else:
                arr = check.array(ds, kinds="fiub")
            stored[k] = arr
        try:
            margins = Margins.from_dict(stored)
        except (TypeError, ValueError) as err:
            raise check.fail(mg, None, f"not margins: {err}") from None
    frequency = None
    fg = check.group(g, "frequency", required=False)
    if fg is not None:
        omega = check.dataset(fg, "omega", required=False)
        stored = {} if omega is None else {"omega": check.frequencies(omega)}
        n = None if omega is None else stored["omega"].size
        for k in fg:
            ds = check.dataset(fg, k)
            if k != "omega" and not is_dimension_only(ds):
                stored[k] = check.array(ds, ndim=1, kinds="fi", length=n)
        frequency = {}
        for k, arr in stored.items():
            if k.endswith("_re") and f"{k[:-3]}_im" in stored:
                frequency[k[:-3]] = layout.complex_of(arr, stored[f"{k[:-3]}_im"])
            elif k.endswith("_im") and f"{k[:-3]}_re" in stored:
                continue
            else:
                frequency[k] = arr
    return margins, frequency


# margin attributes that are numbers (``stable`` is a boolean)
_MARGIN_NUMBERS = frozenset({"gm_db", "pm_deg", "wgc", "wpc", "dm_s", "delay_s",
                             "unstable_poles", "max_real_pole", "max_real_pole_freq"})

def attr_value(v: Any) -> Any:
    """An HDF5 attribute as a plain Python value (numpy scalars → float/int/bool, bytes → str)."""
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if isinstance(v, np.generic):
        return v.item()
    return v


# --------------------------------------------------------------------------------------------
# Human summary
# --------------------------------------------------------------------------------------------

def inspect_traces(path: str | os.PathLike | TraceFile) -> str:
    """A human-readable summary of a trace file, for ``delaycomp inspect FILE``.

    Lists the scenario, the versions it was written with, the figure section, and per case:
    status and divergence time, number of samples and duration, every signal with its unit and
    min/max, the loop margins and the metrics.

    Parameters
    ----------
    path : str, path-like or TraceFile
        The file, or its :func:`read_traces` result.

    Returns
    -------
    str
        The summary, lines joined by ``\\n`` (no trailing newline).

    Raises
    ------
    TraceError
        As :func:`read_traces`.
    """
    tf = path if isinstance(path, TraceFile) else read_traces(path)
    sweep = _sweep_lines(tf.path)
    lines = [f"{'sweep' if sweep else 'trace'} file: {tf.path}",
             f"scenario: {tf.scenario}    "
             + (f"seed of the nominal runs: {tf.seed}" if sweep else f"seed: {tf.seed}")
             + (f"    source: {tf.source}" if tf.source else ""),
             f"written by: {tf.created_by}" + _git_text(tf.attrs)
             + (f", {tf.attrs['created_utc']}" if tf.attrs.get("created_utc") else ""),
             *_provenance_lines(tf.attrs),
             "versions: " + ", ".join(f"{k} {v or 'not installed'}"
                                      for k, v in sorted(tf.versions.items()))]
    fig = tf.figure
    if fig:
        lines.append(f"figure: {fig.get('kind', 'time')}"
                     + (f", signals {', '.join(fig.get('signals', []))}" if fig.get("signals") else "")
                     + (f", title {fig['title']!r}" if fig.get("title") else ""))
    lines.extend(sweep)
    lines.append(("nominal runs" if sweep else "cases")
                 + f" ({len(tf.cases)}): {', '.join(tf.case_order)}")
    for case in tf.cases.values():
        lines.append("")
        status = case.divergence_text() or case.status
        if case.status == "failed":
            status = f"failed: {case.reason}"
        if case.n_samples:
            span = (f"{case.n_samples} samples, t = {_fmt(case.t[0])} … {_fmt(case.t[-1])} s "
                    f"(duration {_fmt(case.duration)} s)")
        elif case.status != "failed" and case.frequency is not None:
            span = "not simulated in time (frequency response only)"
        else:
            span = "0 samples, no samples"
        lines.append(f"case {case.name}: {status}; {span}")
        if case.signals:
            lines.append("  signals:")
            width = max(len(s) for s in case.signals)
            uwidth = max(len(case.units.get(s, "")) for s in case.signals) + 2
            for sig, arr in case.signals.items():
                unit = f"[{case.units.get(sig, '')}]"
                lo, hi = _finite_range(arr)
                lines.append(f"    {sig:<{width}}  {unit:<{uwidth}}  min {lo:>11}  max {hi:>11}")
        if case.margins is not None:
            loop = case.attrs.get("analysed_loop", "main")
            idealised = "" if case.attrs.get("analysed_loop_exact", True) else \
                " (an idealised loop, not the one simulated)"
            lines.append(f"  margins ({loop}{idealised}): " + _margins_text(case.margins))
            for name, other in (case.loops or {}).items():
                om = (other or {}).get("margins")
                if name != loop and om is not None:
                    tag = "" if (other or {}).get("exact", True) else ", not the loop simulated"
                    lines.append(f"    {name}{tag}: {_margins_text(om)}")
        growth = case.metrics.get("growth_rate")
        if growth is not None or (case.margins is not None and case.margins.unstable_poles):
            lines.append("  growth: " + _growth_text(case))
        if case.metrics:
            lines.append("  metrics: " + ", ".join(f"{k} {_fmt(v)}"
                                                   for k, v in case.metrics.items()))
        if case.warnings:
            lines.append(f"  warnings ({len(case.warnings)}):")
            lines.extend(f"    - {w}" for w in case.warnings)
        if case.frequency is not None and "omega" in case.frequency:
            w = case.frequency["omega"]
            if w.size:
                lines.append(f"  frequency response: {w.size} points, ω = {_fmt(np.min(w))} … "
                             f"{_fmt(np.max(w))} rad/s")
    return "\n".join(lines)


def _git_text(attrs: dict[str, Any]) -> str:
    commit = attrs.get("git_commit")
    if not commit:
        return ", not run from a delaycomp git checkout (no commit recorded)"
    dirty = attrs.get("git_dirty")
    return f", git {commit}" + {True: " (with uncommitted changes)", False: " (clean)",
                                None: ""}[None if dirty is None else bool(dirty)]


def provenance(attrs: dict[str, Any]) -> dict[str, Any]:
    """How a trace or sweep file was made, from its root attributes: ``created_utc``,
    ``command_line`` (a list), ``overrides`` (the ``--set`` values), ``fast``,
    ``python_version``, ``platform``, ``git_commit``, ``git_dirty`` (None when not recorded)."""
    def plain(name: str) -> Any:
        v = attrs.get(name)
        return v.item() if isinstance(v, np.generic) else v

    command = attrs.get("command_line")
    dirty = attrs.get("git_dirty")
    return {"created_utc": plain("created_utc"),
            "command_line": json.loads(command) if command is not None else None,
            "overrides": json.loads(attrs.get("overrides_json", "[]")),
            "fast": bool(attrs.get("fast", False)),
            "python_version": plain("python_version"), "platform": plain("platform"),
            "git_commit": plain("git_commit") or None,
            "git_dirty": None if dirty is None else bool(dirty)}


def _provenance_lines(attrs: dict[str, Any]) -> list[str]:
    """Command line, --set overrides, Python and platform (files written since they are kept)."""
    p = provenance(attrs)
    lines = []
    if p["command_line"] is not None:
        lines.append("command: " + shlex.join(p["command_line"]))
    if p["overrides"] or p["fast"]:
        lines.append("overrides: " + ", ".join(
            [*(["--fast"] if p["fast"] else []), *(f"--set {o}" for o in p["overrides"])]))
    if p["python_version"] is not None:
        lines.append(f"python: {p['python_version']} on {p['platform'] or '?'}")
    return lines


def sweep_summary(path: str | os.PathLike) -> dict[str, Any] | None:
    """The sweep of a sweep file (None for a trace file): ``kind``, ``n``, ``n_per_point``
    (with a grid, else None), ``seed``, ``complete``, ``done``; ``parameters``, each with its
    ``name``, drawn ``min``/``max``, ``dist`` (or what it is: a relative δ, a grid axis),
    ``relative`` and ``case``; ``cases``: name → sample counts by status and the analysed
    ``loop``.

    Raises
    ------
    TraceError
        As :func:`~delaycomp.traces.read_sweep` (the whole sweep layout is checked).
    """
    from .sweep_file import read_sweep  # a sibling that imports this module

    with open_checked(path, "sweep") as (f, check):
        g = check.group(f, "sweep", required=False)
        if g is None:
            return None
        grid = "grid_point" in g
    data = read_sweep(path, max_rows=0)
    a = data.attrs
    parameters = data.definition.get("parameters")
    dist_of = parameters if isinstance(parameters, dict) else {}
    uncertainty = data.definition.get("uncertainty")
    params = []
    for name, raw in data.parameters.items():
        values = np.asarray(raw, float)
        finite = values[np.isfinite(values)]
        info = data.parameter_info[name]
        relative = info.get("relative", False)
        case = info.get("case", "")
        if not isinstance(relative, bool) or not isinstance(case, str):
            raise TraceError(f"{path}: /sweep/params/{name}: attributes 'relative' (a boolean) "
                             "and 'case' (a string) expected")
        if relative:
            dist = uncertainty.get("distribution") if isinstance(uncertainty, dict) else None
            what = "relative δ (value = nominal·(1 + δ))" + (f", {dist}" if dist else "")
        else:
            spec = dist_of.get(name)
            what = str((spec.get("dist") if isinstance(spec, dict) else None)
                       or info.get("source", ""))
        params.append({"name": name, "min": float(finite.min()) if finite.size else None,
                       "max": float(finite.max()) if finite.size else None,
                       "dist": what[:layout.MAX_LABEL_CHARS], "relative": relative,
                       "case": case[:layout.MAX_LABEL_CHARS] or None})
    cases = {}
    for name, c in data.cases.items():
        counts = {s: int(np.count_nonzero(c.status == s)) for s in ("ok", "diverged", "error")}
        counts["not run"] = int(np.count_nonzero(c.status == ""))
        loop = c.attrs.get("loop")
        cases[name] = {"samples": counts,
                       "loop": None if loop is None else str(loop)[:layout.MAX_LABEL_CHARS]}
    n_per_point = a.get("n_per_point")
    seed = a.get("seed")
    return {"kind": data.kind, "n": data.n,
            "n_per_point": int(n_per_point) if grid and isinstance(n_per_point, int) else None,
            "seed": seed if isinstance(seed, int) else None, "complete": data.complete,
            "done": int(np.count_nonzero(data.done)), "parameters": params, "cases": cases}


def _sweep_lines(path: Path) -> list[str]:
    """The sweep of a sweep file as text: kind, samples, seed, parameters and statuses ([]
    otherwise)."""
    sw = sweep_summary(path)
    if sw is None:
        return []
    state = "complete" if sw["complete"] else f"partial: {sw['done']} of {sw['n']} samples done"
    lines = [f"sweep: {sw['kind'] or '?'}, {sw['n']} samples"
             + (f" ({sw['n_per_point']} per grid point)" if sw["n_per_point"] is not None
                else "")
             + f", seed {'?' if sw['seed'] is None else sw['seed']}, {state}"]
    if sw["parameters"]:
        lines.append(f"  parameters ({len(sw['parameters'])}):")
        width = max(len(p["name"]) for p in sw["parameters"])
        for p in sw["parameters"]:
            lo, hi = _fmt_range(p["min"], p["max"])
            what = p["dist"] + (f", case {p['case']}" if p["case"] else "")
            lines.append(f"    {p['name']:<{width}}  {lo:>11} … {hi:<11}  {what}")
    for name, c in sw["cases"].items():
        text = ", ".join(f"{k} {v}" for k, v in c["samples"].items() if v)
        lines.append(f"  case {name}: {text or 'no samples'}"
                     + (f" (loop {c['loop']})" if c["loop"] is not None else ""))
    lines.append("")
    return lines


def _margins_text(m: Margins) -> str:
    unstable = m.unstable_text()
    if unstable is not None:
        # an unstable loop's crossings are no margins
        parts = [f"{unstable}: no margins"]
    else:
        parts = [m.crossings_text(_fmt)]
        if m.stable is not None:
            parts.append(f"closed loop stable: {'yes' if m.stable else 'no'}")
    parts += [f"{m.n_phase_crossings} phase crossings", f"{m.n_gain_crossings} gain crossings"]
    return ", ".join(parts)


def _growth_text(case: CaseTrace) -> str:
    """The growth rate: the envelope's fitted exponent and the loop's rightmost pole."""
    parts = []
    rate = case.metrics.get("growth_rate")
    if rate is not None:
        rate = float(rate)
        parts.append("envelope fit: not possible (too few peaks after the transient)"
                     if math.isnan(rate) else
                     f"envelope fit σ = {_fmt(rate)} 1/s (t = "
                     f"{_fmt(case.metrics.get('growth_fit_from_s'))} … "
                     f"{_fmt(case.metrics.get('growth_fit_to_s'))} s)")
    m = case.margins
    if m is not None and not math.isnan(m.max_real_pole):
        parts.append(f"rightmost closed-loop pole {_fmt(m.max_real_pole)} ± "
                     f"{_fmt(m.max_real_pole_freq)}j rad/s")
    return "; ".join(parts) or "not known"


def _finite_range(arr: np.ndarray) -> tuple[str, str]:
    finite = arr[np.isfinite(arr)]
    if finite.size == 0:
        return "n/a", "n/a"
    return _fmt(finite.min()), _fmt(finite.max())


def _fmt_range(lo: float | None, hi: float | None) -> tuple[str, str]:
    return ("n/a", "n/a") if lo is None or hi is None else (_fmt(lo), _fmt(hi))


def _fmt(x: Any) -> str:
    """Numbers to 6 significant digits, the rest as str."""
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, float, np.integer, np.floating)):
        return f"{float(x):.6g}"
    return str(x)
