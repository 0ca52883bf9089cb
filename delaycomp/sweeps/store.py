"""Writing the sweep file (``results/<scenario>/sweep.h5``): in chunks, resumable, atomic.

A partial file is written chunk by chunk, reopened by ``--resume`` when its digest matches, and
renamed into place at the end; the layout is in docs/sweeps.md.

Kill-safe: the partial file appears (renamed from a temporary file) only once it holds the whole
definition, so it is resumable from its first moment; HDF5 never reuses the space of data it
replaced (``fs_strategy="none"``), so the last flushed state stays intact on disk until the next
flush; and every write of samples is flushed twice — their rows, then their ``done`` flags — so
a sample marked done on disk has its rows on disk, whenever the process is killed.

Method: docs/methods/sweeps_method.md
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..atomic_files import atomic_path, default_file_mode
from ..errors import SweepError, TraceError
from ..json_text import dumps_json
from ..traces import SWEEP_FORMAT, SWEEP_FORMAT_VERSION
from ..traces.dims import attach, make_coordinate
from ..traces.trace_file import write_trace_content

__all__ = ["SweepWriter", "has_definition", "partial_path"]

_STR = h5py.string_dtype(encoding="utf-8")
# chunks of ~64 KiB of float64 (gzip's window is 32 KiB: larger ones compress no better) and at
# most 1024 samples: the partial file never reuses freed space, so each flush leaves the old copy
# of every chunk it rewrote (the partly filled ones at the end of each run of rows) behind;
# small chunks keep that small
_CHUNK_VALUES = 8192
_CHUNK_ROWS = 1024
_GZIP = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


def partial_path(target: str | os.PathLike) -> Path:
    """The partial file of a sweep file: ``<dir>/.<name>.partial``."""
    target = Path(target)
    return target.with_name(f".{target.name}.partial")


def has_definition(path: str | os.PathLike) -> bool:
    """Whether the file at ``path`` exists and holds a sweep definition (``sweep@digest``).

    A partial file written by an older delaycomp that was killed before its first flush holds
    the nominal runs only: no sample is in it, and a resumed sweep starts over. A file that is
    not HDF5 at all counts as holding one (the writer then refuses it, naming the file).
    """
    path = Path(path)
    if not path.exists():
        return False
    try:
        with h5py.File(path, "r") as f:
            # a soft or external link named sweep is not followed: it counts as a definition,
            # and the writer's checks refuse the file
            link = f.get("sweep", getlink=True)
            if link is None:
                return False
            if not isinstance(link, h5py.HardLink):
                return True
            g = f.get("sweep")
            return isinstance(g, h5py.Group) and "digest" in g.attrs
    except (OSError, RuntimeError):
        return True


_RESUME_HINT = "delete it or run without --resume to start over"
_KIND_WORDS = {"b": "booleans", "f": "floating point", "O": "text"}


def check_partial(path: Path, plan) -> None:
    """Refuse a partial file ``--resume`` must not trust: one the readers refuse (links out of
    the file, external storage, wrong types or lengths: :func:`~delaycomp.traces.read_sweep`),
    one of another definition (``sweep@digest``), or one whose datasets are not those
    :class:`SweepWriter` creates for ``plan`` (names, shapes, data types), which writing the
    remaining samples into would need.

    Raises
    ------
    SweepError
        What is wrong, and what to do (delete the file or run without ``--resume``).
    """
    from ..traces import read_sweep

    try:
        data = read_sweep(path, max_rows=0)
    except TraceError as err:
        raise SweepError(f"{err}; the partial sweep file cannot be resumed: "
                         f"{_RESUME_HINT}") from None
    if data.attrs.get("digest") != plan.digest:
        raise SweepError(f"{path}: this partial sweep was started with a different definition "
                         "(scenario, sweep section, overrides or delaycomp version); run "
                         "without --resume to start over")
    problem = _partial_problem(path, plan, data)
    if problem:
        raise SweepError(f"{path}: {problem}: not the partial file this sweep writes; "
                         f"{_RESUME_HINT}")


def _partial_problem(path: Path, plan, data) -> str | None:
    """What differs between the partial file and the layout :meth:`SweepWriter._create`
    makes for ``plan`` (None: nothing)."""
    from .samples import METRIC_KEYS

    n = plan.n
    if data.kind != plan.kind or data.n != n:
        return f"/sweep: a {data.kind} sweep of {data.n} samples, expected {plan.kind} of {n}"
    if tuple(data.cases) != tuple(plan.case_names):
        return (f"/sweep@case_order: cases {list(data.cases)!r:.200}, expected "
                f"{list(plan.case_names)!r:.200}")
    expected: dict[str, tuple[str, tuple[int, ...]]] = {"done": ("b", (n,))}
    for cp in plan.cases:
        c = f"cases/{cp.name}/"
        expected |= {c + "status": ("O", (n,)), c + "reason": ("O", (n,)),
                     c + "plant_num": ("f", (n, len(cp.plant_num))),
                     c + "plant_den": ("f", (n, len(cp.plant_den)))}
        if plan.kind == "time":
            expected[c + "diverged_at"] = ("f", (n,))
            expected |= {c + "metrics/" + k: ("f", (n,)) for k in METRIC_KEYS}
            m = data.cases[cp.name].t
            width = (-1,) if m is None else (m.size,)
            expected |= {c + "signals/" + s: ("f", (n, *width)) for s in plan.record_signals}
            if plan.config.margins:
                expected |= {c + "margins/" + k: ("f", (n,)) for k in _MARGIN_UNITS}
                expected[c + "margins/stable"] = ("b", (n,))
    with h5py.File(path, "r") as f:  # checked by read_sweep: hard links inside the file only
        g = f["sweep"]
        for name, (kind, shape) in expected.items():
            ds = g.get(name)
            if not isinstance(ds, h5py.Dataset):
                return f"/sweep/{name}: missing (expected a dataset)"
            ok_kind = (h5py.check_string_dtype(ds.dtype) is not None if kind == "O"
                       else ds.dtype.kind == kind)
            if not ok_kind or ds.shape != shape:
                return (f"/sweep/{name}: {ds.dtype} of shape {ds.shape}, expected "
                        f"{_KIND_WORDS[kind]} of shape {shape}")
    return None


def _dataset(g: h5py.Group, name: str, shape: tuple[int, ...], dtype, *, units: str = "",
             fill: Any = None, dims: Sequence[str] | None = None) -> h5py.Dataset:
    kwargs: dict[str, Any] = {}
    if dtype is not _STR and int(np.prod(shape)) >= 4096:
        cols = int(np.prod(shape[1:])) if len(shape) > 1 else 1
        rows = max(1, min(shape[0], _CHUNK_ROWS, _CHUNK_VALUES // max(1, cols)))
        chunks = (rows, *(min(s, _CHUNK_VALUES) for s in shape[1:]))
        kwargs = {"chunks": chunks, **_GZIP}
    if fill is not None:
        kwargs["fillvalue"] = fill
    ds = g.create_dataset(name, shape=shape, dtype=dtype, **kwargs)
    ds.attrs["units"] = units
    # by default the first axis is the sample (sweep/sample, found a group or more up)
    attach(ds, dims or ["sample", *(f"{name}_dim{k}" for k in range(1, len(shape)))])
    return ds


# ---------------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------------

_METRIC_UNITS = {"iae": "plant output units·s", "ise": "(plant output units)²·s",
                 "itae": "plant output units·s²", "overshoot_pct": "%",
                 "undershoot_pct": "%", "settling_time_s": "s", "steady_state_error":
                 "plant output units", "rms_error": "plant output units", "truncated": "1",
                 "t_valid_s": "s", "peak": "plant output units", "max_y": "plant output units",
                 "min_y": "plant output units"}
_MARGIN_UNITS = {"gm_db": "dB", "pm_deg": "deg", "wgc": "rad/s", "wpc": "rad/s", "dm_s": "s"}


class SweepWriter:
    """Creates or reopens the partial file and writes finished samples into it.

    Parameters
    ----------
    target : path-like
        The final ``sweep.h5``.
    plan : SweepPlan
    nominal : SimResult
        The nominal runs (written as the trace part of the file); unused when resuming.
    resume : bool
        Reopen an existing partial file whose digest matches ``plan``.
    case_layout : dict
        Case → ``{"m": decimated samples per signal, "t": decimated time (s),
        "units": {signal: unit}}`` (time sweeps).
    """

    #: Buffered time samples are written at least this often (s).
    FLUSH_SECONDS = 2.0

    def __init__(self, target, plan, *, nominal=None, resume: bool = False,
                 case_layout: dict[str, dict] | None = None):
        self.target = Path(target)
        self.path = partial_path(self.target)
        self.plan = plan
        self.resumed = False
        if resume and self.path.exists():
            check_partial(self.path, plan)
            try:
                self.f = h5py.File(self.path, "a")
            except OSError as err:
                raise SweepError(f"{self.path}: the partial sweep file is unreadable ({err}); "
                                 "delete it or run without --resume") from None
            self.resumed = True
        else:
            if nominal is None:
                raise ValueError("a new sweep file needs the nominal result")
            self._create_file(nominal, case_layout or {})
            self.f = h5py.File(self.path, "a")
        self.g = self.f["sweep"]
        self.done = np.asarray(self.g["done"][()], dtype=bool)
        self._buffer: list[tuple[int, dict]] = []
        self._datasets: dict[str, dict[str, h5py.Dataset]] = {}
        self._flushed_at = time.monotonic()

    # -- layout ---------------------------------------------------------------------------------
    def _create_file(self, nominal, layout: dict[str, dict]) -> None:
        """The nominal runs and the whole definition, written under a temporary name, flushed
        to disk and renamed to the partial path: a partial file is resumable from its first
        moment (a kill before the rename leaves a temporary file, removed by the next run)."""
        try:
            # no reuse of freed file space: a chunk rewritten goes to new space, so the one the
            # on-disk (last flushed) metadata points to is never overwritten
            with atomic_path(self.path, fsync=True) as tmp, \
                    h5py.File(tmp, "w", fs_strategy="none") as f:
                self.f = f
                write_trace_content(f, nominal)
                self._create(layout)
        except OSError as err:
            if isinstance(err, TraceError):
                raise
            raise SweepError(f"{self.path}: cannot write the partial sweep file: {err}") from err

    def _create(self, layout: dict[str, dict]) -> None:
        plan = self.plan
        n = plan.n
        g = self.f.create_group("sweep")
        a = g.attrs
        a["format"] = SWEEP_FORMAT
        a["format_version"] = np.int64(SWEEP_FORMAT_VERSION)
        a["kind"] = plan.kind
        a["n"] = np.int64(n)
        a["n_per_point"] = np.int64(plan.n_per_point)
        a["seed"] = np.int64(plan.config.seed)
        a["digest"] = plan.digest
        a["complete"] = False
        a["case_order"] = json.dumps(list(plan.case_names))
        a["definition_yaml"] = plan.definition_yaml()
        a["definition_json"] = dumps_json(plan.definition, lenient=True)
        a["grid_json"] = dumps_json({"names": list(plan.grid_names),
                                     "points": [list(p) for p in plan.grid_points]},
                                    lenient=True)
        a["parameter_order"] = json.dumps([p.name for p in plan.parameters])
        # the one dimension every per-sample array (parameters, metrics, statuses) runs along
        sample = g.create_dataset("sample", data=np.arange(n, dtype=np.int64))
        sample.attrs["units"] = "1"
        make_coordinate(sample, "sample number")
        _dataset(g, "done", (n,), bool, fill=False)
        attach(g.create_dataset("index", data=np.arange(n, dtype=np.int64)), ["sample"])
        if plan.grid_names:
            attach(g.create_dataset("grid_point",
                                    data=np.arange(n, dtype=np.int64) // plan.n_per_point),
                   ["sample"])
        pg = g.create_group("params")
        for k, p in enumerate(plan.parameters):
            ds = pg.create_dataset(p.name, data=np.asarray(plan.values[:, k], dtype=np.float64))
            attach(ds, ["sample"])
            ds.attrs.update({"kind": p.kind, "source": p.source, "relative": p.relative,
                             "integer": p.integer, "case": p.case or "",
                             "path": ".".join(p.path),
                             "units": "1 (relative deviation δ: value = nominal·(1 + δ))"
                             if p.relative else ""})
        cg = g.create_group("cases")
        for cp in plan.cases:
            c = cg.create_group(cp.name)
            c.attrs["loop"] = cp.loop
            c.attrs["frozen_json"] = dumps_json(cp.frozen, lenient=True)
            c.attrs["frozen_spec_json"] = dumps_json(cp.spec, lenient=True)
            c.attrs["design_json"] = dumps_json(cp.design, lenient=True)
            c.attrs["plant_num_nominal"] = np.asarray(cp.plant_num, float)
            c.attrs["plant_den_nominal"] = np.asarray(cp.plant_den, float)
            _dataset(c, "status", (n,), _STR)
            _dataset(c, "reason", (n,), _STR)
            _dataset(c, "plant_num", (n, len(cp.plant_num)), np.float64, fill=np.nan,
                     dims=["sample", "plant_num_coefficient"])
            _dataset(c, "plant_den", (n, len(cp.plant_den)), np.float64, fill=np.nan,
                     dims=["sample", "plant_den_coefficient"])
            if plan.kind == "time":
                from .samples import METRIC_KEYS

                lay = layout[cp.name]
                _dataset(c, "diverged_at", (n,), np.float64, units="s", fill=np.nan)
                mg = c.create_group("metrics")
                for key in METRIC_KEYS:
                    _dataset(mg, key, (n,), np.float64, units=_METRIC_UNITS.get(key, ""),
                             fill=np.nan)
                sg = c.create_group("signals")
                t = sg.create_dataset("t", data=np.asarray(lay["t"], float))
                t.attrs["units"] = "s"
                make_coordinate(t, "time")
                sg.attrs["every"] = np.int64(plan.record_every)
                for sig in plan.record_signals:
                    _dataset(sg, sig, (n, lay["m"]), np.float64,
                             units=lay["units"].get(sig, ""), fill=np.nan, dims=["sample", "t"])
                if plan.config.margins:
                    self._margin_datasets(c, n)

    @staticmethod
    def _margin_datasets(c: h5py.Group, n: int) -> h5py.Group:
        mg = c.create_group("margins")
        for key, unit in _MARGIN_UNITS.items():
            _dataset(mg, key, (n,), np.float64, units=unit, fill=np.nan)
        _dataset(mg, "stable", (n,), bool, fill=False)
        return mg

    # -- samples --------------------------------------------------------------------------------
    def write_time(self, indices: Sequence[int], results: Sequence[dict]) -> tuple[int, int]:
        """Take a chunk of time-sweep samples; returns (diverged, errors) among them.

        Chunks are buffered and written together (every :attr:`FLUSH_SECONDS`, and by
        :meth:`flush`, :meth:`counts`, :meth:`close` and :meth:`finalize`): one h5py write per
        dataset and consecutive run instead of one per chunk — a map sweep has ~20 datasets for
        each of 48 cases. An interrupt loses at most the buffered seconds of work; the file on
        disk is consistent at every moment (``done`` is set in the same write as the rows).
        """
        idx = np.asarray(indices, dtype=np.int64)
        if not np.array_equal(idx, np.arange(int(idx[0]), int(idx[-1]) + 1)):
            raise ValueError("a chunk must be consecutive indices")
        n_div = n_err = 0
        for res in results:
            states = [r["status"] for r in res.values()]
            n_div += "diverged" in states
            n_err += "error" in states
        self._buffer.extend(zip(idx.tolist(), results, strict=True))
        self.done[idx] = True
        if time.monotonic() - self._flushed_at >= self.FLUSH_SECONDS:
            self.flush()
        return n_div, n_err

    def flush(self) -> None:
        """Write the buffered time samples (consecutive runs, one write per dataset and run)."""
        if not self._buffer:
            return
        from .samples import METRIC_KEYS

        buf = sorted(self._buffer, key=lambda item: item[0])
        self._buffer = []
        runs: list[list] = []
        for item in buf:
            if runs and item[0] == runs[-1][-1][0] + 1:
                runs[-1].append(item)
            else:
                runs.append([item])
        for run in runs:
            sl = slice(run[0][0], run[-1][0] + 1)
            results = [res for _, res in run]
            for cp in self.plan.cases:
                c = self._handles(cp.name)
                rows = [res[cp.name] for res in results]
                c["status"][sl] = [r["status"] for r in rows]
                c["reason"][sl] = [r["reason"] for r in rows]
                c["diverged_at"][sl] = np.array([r["diverged_at"] for r in rows], float)
                c["plant_num"][sl] = np.stack([_pad(r["num"], len(cp.plant_num)) for r in rows])
                c["plant_den"][sl] = np.stack([_pad(r["den"], len(cp.plant_den)) for r in rows])
                for key in METRIC_KEYS:
                    c["metrics/" + key][sl] = np.array([r["metrics"][key] for r in rows], float)
                for sig in self.plan.record_signals:
                    c["signals/" + sig][sl] = np.stack([r["signals"][sig] for r in rows])
                if self.plan.config.margins:
                    # a failed sample has no Margins: NaN, and not stable
                    for key in _MARGIN_UNITS:
                        c["margins/" + key][sl] = np.array(
                            [getattr(r["margins"], key) if r["margins"] else math.nan
                             for r in rows], float)
                    c["margins/stable"][sl] = np.array(
                        [bool(r["margins"].stable) if r["margins"] else False for r in rows])
        # the rows reach the disk before the flags that say they are there: a kill between the
        # two flushes leaves samples written but not marked done (computed again on --resume)
        self.f.flush()
        for run in runs:
            self.g["done"][run[0][0]:run[-1][0] + 1] = True
        self.f.flush()
        self._flushed_at = time.monotonic()

    def _handles(self, case: str) -> dict[str, h5py.Dataset]:
        """The case's datasets by relative path, looked up once (h5py lookups are slow)."""
        if case not in self._datasets:
            found: dict[str, h5py.Dataset] = {}
            grp = self.g["cases"][case]
            grp.visititems(lambda name, obj: found.__setitem__(name, obj)
                           if isinstance(obj, h5py.Dataset) else None)
            self._datasets[case] = found
        return self._datasets[case]

    def write_frequency(self, name: str, res) -> None:
        """Store a whole frequency-sweep case (:class:`~.frequency.FrequencyCaseResult`)."""
        c = self.g["cases"][name]
        c.attrs["method"] = res.method
        c.attrs["stability"] = res.stability
        c.attrs["factor"] = res.factor
        c.attrs["timing_json"] = dumps_json(res.timing, lenient=True)
        c["status"][:] = list(res.status)
        c["reason"][:] = list(res.reason)
        c["plant_num"][:] = res.num
        c["plant_den"][:] = res.den
        ds = c.create_dataset("omega", data=res.omega)
        ds.attrs["units"] = "rad/s"
        make_coordinate(ds, "angular frequency")
        # the responses stored: rows `stored` (sample numbers stored_index), columns omega
        attach(c.create_dataset("stored_index", data=np.asarray(res.stored_index, np.int64)),
               ["stored"])
        for part, arr in (("L_re", res.L.real), ("L_im", res.L.imag)):
            d = _dataset(c, part, arr.shape, np.float64, units="1", dims=["stored", "omega"])
            d[...] = arr
        mg = self._margin_datasets(c, self.plan.n)
        for key in _MARGIN_UNITS:
            mg[key][:] = getattr(res.margins, key)
        mg["stable"][:] = res.margins.stable
        for key in ("n_phase_crossings", "n_gain_crossings"):
            attach(mg.create_dataset(key, data=np.asarray(getattr(res.margins, key), np.int64)),
                   ["sample"])

    def mark_all_done(self) -> None:
        self.g["done"][:] = True
        self.done[:] = True
        self.f.flush()

    # -- the end --------------------------------------------------------------------------------
    def counts(self) -> tuple[int, int, int]:
        """(done, diverged, errors) over the samples stored so far (the buffer is written)."""
        self.flush()
        done = self.done
        div = np.zeros(done.size, bool)
        err = np.zeros(done.size, bool)
        for cp in self.plan.cases:
            st = self.g["cases"][cp.name]["status"].asstr()[()]
            div |= st == "diverged"
            err |= st == "error"
        return int(done.sum()), int((div & done).sum()), int((err & done).sum())

    def close(self) -> None:
        """Write what is buffered and close the file (it stays partial: ``--resume``)."""
        if self.f:
            self.flush()
            self.f.close()

    def finalize(self, summary: dict, extra: dict | None = None) -> Path:
        """Store the summary, close, flush to disk and rename the partial file over the target."""
        self.flush()
        self.g.attrs["complete"] = True
        self.g.attrs["summary_json"] = dumps_json(summary, lenient=True)
        for k, v in (extra or {}).items():
            self.g.attrs[k] = v
        self.f.close()
        with open(self.path, "rb") as fh:
            os.fsync(fh.fileno())
        # the partial file had the umask's mode since write_traces; one resumed from a version
        # that wrote it -rw------- gets it now
        os.chmod(self.path, default_file_mode())
        os.replace(self.path, self.target)
        return self.target


def _pad(a, k: int) -> np.ndarray:
    a = np.asarray(a, float).ravel()
    out = np.full(k, np.nan)
    out[k - min(k, a.size):] = a[-k:] if a.size else a
    return out
