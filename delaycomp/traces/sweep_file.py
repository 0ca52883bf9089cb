"""Reading a sweep file (``results/<scenario>/sweep.h5``) back: :func:`read_sweep`.

A sweep file is a trace file whose ``cases/`` hold the nominal run of each swept case, plus a
``sweep/`` group with (n_samples, …) arrays (layout: ``docs/sweeps.md``). The writer is
:class:`delaycomp.sweeps.store.SweepWriter`; figures and the report read through here.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import TraceError
from ..results import Margins
from . import layout
from .layout import Checker, open_checked

# h5py (0.1 s) is imported where a file is read or written: `validate` and the figure kinds'
# option models do not load it
if TYPE_CHECKING:
    import h5py

__all__ = ["SWEEP_FORMAT", "SWEEP_FORMAT_VERSION", "SweepCaseData", "SweepData", "read_sweep"]

#: ``sweep@format``: how a reader tells a sweep file from a plain trace file.
SWEEP_FORMAT = "delaycomp-sweep"
#: ``sweep@format_version``: this layout (docs/sweeps.md).
SWEEP_FORMAT_VERSION = 1


@dataclass(eq=False)
class SweepCaseData:
    """One swept case as read from a sweep file (arrays over samples).

    Attributes
    ----------
    name : str
    status, reason : ndarray of str, shape (n,)
        ``ok``/``diverged``/``error`` (``""``: not run yet, in a partial file) and why.
    plant_num, plant_den : ndarray, shape (n, k)
        Each sample's plant coefficients.
    metrics : dict of str to ndarray
        Time sweeps: per-sample metrics.
    diverged_at : ndarray or None
        Time sweeps: divergence time, s (NaN: did not diverge).
    t : ndarray or None
        Time sweeps: decimated time of the stored signals, s.
    signals : dict of str to ndarray
        Time sweeps: (rows, m) stored signals (rows: all, or the first ``max_rows``).
    margins : Margins or None
        Every sample's margins (arrays: ``gm_db``, ``pm_deg``, ``wgc``, ``wpc``, ``dm_s``,
        ``stable``; frequency sweeps, or time sweeps with ``margins: true``).
    omega : ndarray or None
        Frequency sweeps: the grid, rad/s.
    L : ndarray of complex or None
        Frequency sweeps: (k, m) stored responses, of samples ``stored_index``.
    stored_index : ndarray of int or None
    attrs : dict
        The case group's attributes (``loop``, ``method``, ``frozen_json``, …).
    """

    name: str
    status: np.ndarray
    reason: np.ndarray
    plant_num: np.ndarray
    plant_den: np.ndarray
    metrics: dict[str, np.ndarray] = field(default_factory=dict)
    diverged_at: np.ndarray | None = None
    t: np.ndarray | None = None
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    margins: Margins | None = None
    omega: np.ndarray | None = None
    L: np.ndarray | None = None
    stored_index: np.ndarray | None = None
    attrs: dict[str, Any] = field(default_factory=dict)


@dataclass(eq=False)
class SweepData:
    """A sweep file read back (:func:`read_sweep`).

    Attributes
    ----------
    path : Path
    scenario : str
    kind : {"time", "frequency"}
    n : int
    complete : bool
        False for a partial file.
    done : ndarray of bool, shape (n,)
    parameters : dict of str to ndarray
        Parameter name → per-sample value (δ for relative parameters).
    parameter_info : dict of str to dict
        Its attributes (``relative``, ``kind``, ``source``, ``case``, ``path``).
    definition : dict
        The resolved ``sweep`` section.
    summary : dict
        As printed by ``delaycomp sweep`` (complete files).
    cases : dict of str to SweepCaseData
    attrs : dict
        The ``sweep`` group's attributes.
    """

    path: Path
    scenario: str
    kind: str
    n: int
    complete: bool
    done: np.ndarray
    parameters: dict[str, np.ndarray]
    parameter_info: dict[str, dict]
    definition: dict
    summary: dict
    cases: dict[str, SweepCaseData]
    attrs: dict[str, Any]


def read_sweep(path: str | os.PathLike, *, max_rows: int | None = None) -> SweepData:
    """Read a sweep file (or a partial one).

    Parameters
    ----------
    path : path-like
    max_rows : int, optional
        Read only the first rows of the per-sample signal and response arrays (figures).

    Raises
    ------
    TraceError
        Missing, not HDF5, no ``sweep`` group of a known layout version, or not the layout of
        docs/sweeps.md (types, ranks, lengths along the samples, sizes, links, storage:
        :mod:`delaycomp.traces.layout`); the message names the file and the path inside it.
    """
    path = Path(path)
    with open_checked(path, "sweep") as (f, check):
        g = check.group(f, "sweep", required=False)
        if g is None or check.text(g, "format", None) != SWEEP_FORMAT:
            raise TraceError(f"{path}: not a delaycomp sweep file (no sweep group); "
                             "`delaycomp sweep` writes results/<scenario>/sweep.h5")
        attrs = check.attrs(g)
        version = check.integer(g, "format_version", 0)
        if version > SWEEP_FORMAT_VERSION:
            raise TraceError(f"{path}: sweep layout version {version} is "
                             f"newer than this delaycomp reads ({SWEEP_FORMAT_VERSION})")
        n = check.integer(g, "n")
        if n < 0:
            raise check.fail(g, "n", f"expected a sample count, found {n}")
        kind = check.text(g, "kind")
        if kind not in ("time", "frequency"):
            raise check.fail(g, "kind", f"expected time or frequency, found {kind!r:.60}")
        rows = slice(None) if max_rows is None else slice(0, max_rows)
        complete = check.boolean(g, "complete")
        done_ds = check.dataset(g, "done")
        done = check.array(done_ds, ndim=1, kinds="biu", length=n).astype(bool)
        if complete and not done.all():
            raise check.fail(done_ds, None, f"{int(n - done.sum())} of {n} samples not done in "
                                            "a file marked complete")
        for key in ("sample", "index"):  # the writer's sample numbers 0 … n − 1, in order
            ds = check.dataset(g, key, required=False)
            if ds is not None and not np.array_equal(
                    check.array(ds, ndim=1, kinds="iu", length=n), np.arange(n)):
                raise check.fail(ds, None, f"expected the sample numbers 0 … {n - 1} in order "
                                           "(each once)")
        order = check.json(g, "parameter_order", check=layout.names_list)
        pg = check.group(g, "params") if order else None
        params, info = {}, {}
        for k in order:
            ds = check.dataset(pg, k)
            params[k] = check.array(ds, ndim=1, kinds="fiub", length=n)
            info[k] = check.attrs(ds)
            info[k].pop("DIMENSION_LIST", None)
        cases = {}
        case_order = check.json(g, "case_order", check=layout.names_list)
        cg = check.group(g, "cases") if case_order else None
        for name in case_order:
            cases[name] = _read_case(check, check.group(cg, name), n, rows, done)
        return SweepData(
            path=path, scenario=check.text(f, "scenario", "",
                                           max_chars=layout.MAX_LABEL_CHARS),
            kind=kind, n=n, complete=complete, done=done,
            parameters=params, parameter_info=info,
            definition=check.json(g, "definition_json", {}, check=layout.object_),
            summary=check.json(g, "summary_json", {}, check=layout.object_), cases=cases,
            attrs=attrs)


#: A sample's status as the writers store it ("": not run yet, in a partial file).
SAMPLE_STATUSES = ("ok", "diverged", "error", "")


def _read_case(check: Checker, c: h5py.Group, n: int, rows: slice,
               done: np.ndarray) -> SweepCaseData:
    """One swept case: every per-sample array runs along the n samples."""
    def per_sample(g: h5py.Group, key: str, ndim: int = 1, kinds: str = "fiub",
                   sel: slice | None = None) -> np.ndarray:
        return check.array(check.dataset(g, key), ndim=ndim, kinds=kinds, length=n, rows=sel)

    cd = SweepCaseData(
        name=c.name.rsplit("/", 1)[-1], status=per_sample(c, "status", kinds="OS").astype(str),
        reason=per_sample(c, "reason", kinds="OS").astype(str),
        plant_num=per_sample(c, "plant_num", 2, "fi"),
        plant_den=per_sample(c, "plant_den", 2, "fi"), attrs=check.attrs(c))
    known = np.isin(cd.status, SAMPLE_STATUSES[:-1])
    bad = ~known & (done | (cd.status != ""))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise check.fail(c["status"], None, f"sample {i}: status {str(cd.status[i])!r:.60}; "
                         "expected ok, diverged or error (\"\" only for a sample not done)")
    mg = check.group(c, "metrics", required=False)
    if mg is not None:
        cd.metrics = {k: per_sample(mg, k, kinds="fi") for k in mg}  # numbers, not booleans
    if "diverged_at" in c:
        cd.diverged_at = per_sample(c, "diverged_at", kinds="fi")
    sg = check.group(c, "signals", required=False)
    if sg is not None:
        cd.t = check.time(check.dataset(sg, "t"))
        import h5py

        # a signal named like smith/tau_hat is stored as group smith, dataset tau_hat
        names: list[str] = []
        sg.visititems(lambda k, obj: names.append(k) if isinstance(obj, h5py.Dataset)
                      else None)
        for k in names:
            if k == "t":
                continue
            arr = per_sample(sg, k, 2, "f", rows)  # as a trace's signals: float32/64
            if sg[k].dtype.itemsize < 4:
                raise check.fail(sg[k], None, f"data type {sg[k].dtype}: a signal is float32 "
                                              "or float64")
            if arr.shape[1] != cd.t.size:
                raise check.fail(sg[k], None, f"expected {cd.t.size} values a sample (as t), "
                                              f"found shape {sg[k].shape}")
            cd.signals[k] = arr
    mgn = check.group(c, "margins", required=False)
    if mgn is not None:
        stored = {k: per_sample(mgn, k, kinds="fiub") for k in mgn}
        try:
            cd.margins = Margins.from_dict(stored)
        except (TypeError, ValueError) as err:
            raise check.fail(mgn, None, f"not margins: {err}") from None
    if "omega" in c:
        cd.omega = check.frequencies(check.dataset(c, "omega"))
        index = check.array(check.dataset(c, "stored_index"), ndim=1, kinds="iu")
        if index.size and (index.min() < 0 or index.max() >= max(n, 1)):
            raise check.fail(c["stored_index"], None, f"expected sample numbers 0 … {n - 1}")
        if index.size > 1 and not np.all(index[1:] > index[:-1]):
            raise check.fail(c["stored_index"], None, "expected increasing sample numbers "
                                                      "(each stored once)")
        cd.stored_index = index[rows]
        parts = []
        for part in ("L_re", "L_im"):
            ds = check.dataset(c, part)
            if ds.ndim != 2 or ds.shape != (index.size, cd.omega.size):
                raise check.fail(ds, None, f"expected shape ({index.size}, {cd.omega.size}), "
                                           f"found {ds.shape}")
            parts.append(check.array(ds, ndim=2, kinds="fi", rows=rows))
        cd.L = layout.complex_of(parts[0], parts[1])
    return cd
