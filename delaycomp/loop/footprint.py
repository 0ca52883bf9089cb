"""The resource guard: a case's memory footprint, estimated before anything is allocated.

:func:`case_footprint` estimates from the validated case alone (before the builder draws its
per-step signals), :func:`diagram_footprint` from the built diagram (before the compiler and
the kernel allocate): both fill the same counts into one model, :func:`footprint`, which
follows what :class:`~delaycomp.loop.LoopBuilder`, ``sim.compile`` and ``sim.run`` allocate
(per-step arrays, delay lines, noise draws, RLS covariance, frequency grids, the grids of an
``approximation: optimise``).
:meth:`Footprint.check` refuses an estimate over the limit with a
:class:`~delaycomp.errors.ResourceError` naming the largest term, its key path and how to
shrink it.

Method and limits: docs/scenarios.md, "Resource limits".
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResourceError
from ..scenario import locate_in_case
from .builder import STANDARD_RECORD
from .diagram import DelayBankElement, DelayElement, Diagram, RLSElement
from .scheduled import ScheduledLTIElement

__all__ = [
    "FALLBACK_MEMORY",
    "MEMORY_FRACTION",
    "Footprint",
    "FootprintTerm",
    "case_footprint",
    "check_case",
    "check_scenario",
    "default_memory_limit",
    "diagram_footprint",
    "footprint",
    "format_size",
    "locate_resource",
    "parse_size",
    "physical_memory",
    "scenario_footprint",
]

#: Default limit: this fraction of the machine's physical memory.
MEMORY_FRACTION = 0.5
#: Physical memory assumed where the system does not say (bytes): 8 GiB.
FALLBACK_MEMORY = 8 * 2**30

_F8 = 8  # bytes per float64 / int64
_SHOWN_CASES = 4  # cases an error message itemises

# Per-step float64 arrays alive at the peak of one case, besides the exogenous signals, the
# recorded signals, the delay schedules and the scheduled models' step indices (counted below):
# the builder's time grid, its zeros and τ_o(t) (LoopBuilder.prepare), the kernel result's time
# vector, and the temporaries of the metrics and of writing (a few arrays of n_steps).
_BUILD_EXTRA = 3
_RESULT_EXTRA = 4
# the compiler copies the exogenous signals into one (n_steps, n_exo) matrix
_EXO_COPIES = 2
# a delay element: its tau(t) / dt schedule, plus the compiler's temporaries (samples, whole,
# snap) while it is made
_DELAY_PER_STEP = 4
# a noise block's sample(): t / hold and the int64 interval index (n_steps each), transient
_NOISE_PER_STEP = 2
# what does not grow with the case: designs, the compiled tables, Python objects, bytes
_FIXED = 4 * 2**20
# the MP-approximation optimiser (`approximation: optimise`), per grid point: the target, its
# logarithm, σ and σ², the residuals and the Jacobian's rows (complex), and their temporaries;
# measured with tracemalloc 401–446 B per point at degrees 2/1, the parameters' columns growing
# with the degrees. Its defaults, as delaycomp.design.mp_approx.mp_approximation's.
_MP_BYTES_FIXED = 16 * 20
_MP_BYTES_PER_PARAMETER = 16 * 2
_MP_DEFAULTS = {"n_omega": 200, "num_degree": 2, "den_degree": 1}
# the frequency response of one loop: ω (float) and L(jω) (complex), and the evaluation's
# complex temporaries (numerator, denominator, delay term)
_FREQ_BYTES = 8 + 16 * 4


@dataclass(frozen=True)
class FootprintTerm:
    """One term of a footprint estimate.

    Attributes
    ----------
    name : str
        What it counts, in words (``recorded signals``).
    nbytes : int
        Estimated bytes.
    key : str or None
        The case's key path that sets it (``record.signals``, ``time.dt``), when one does.
    detail : str
        How the bytes arise (``12 signals × 1e8 steps × 8 B``).
    hint : str
        How to shrink it.
    case : str or None
        The case it belongs to, in a scenario's footprint.
    """

    name: str
    nbytes: int
    key: str | None
    detail: str
    hint: str
    case: str | None = None


@dataclass(frozen=True)
class Footprint:
    """A footprint estimate: its terms (bytes each) and their total."""

    terms: tuple[FootprintTerm, ...]

    @property
    def total(self) -> int:
        """Sum of the terms, bytes."""
        return sum(t.nbytes for t in self.terms)

    @property
    def largest(self) -> FootprintTerm:
        """The term with the most bytes."""
        return max(self.terms, key=lambda t: t.nbytes)

    def __add__(self, other: Footprint) -> Footprint:
        return Footprint(self.terms + other.terms)

    def describe(self) -> str:
        """The terms, largest first, as ``name size (detail)`` (the negligible ones left out);
        in a scenario's footprint each case's total and its terms."""
        def big(terms):
            return sorted((t for t in terms if t.nbytes >= self.total / 100),
                          key=lambda t: -t.nbytes)

        cases = list(dict.fromkeys(t.case for t in self.terms))
        if cases == [None]:
            return "; ".join(f"{t.name} {format_size(t.nbytes)} ({t.detail})"
                             for t in big(self.terms))
        parts = []
        ranked = sorted(cases, key=lambda c: -sum(t.nbytes for t in self.terms if t.case == c))
        for c in ranked[:_SHOWN_CASES]:
            mine = [t for t in self.terms if t.case == c]
            inner = ", ".join(f"{t.name} {format_size(t.nbytes)}" for t in big(mine))
            name = f"case {c!r}" if c is not None else "the rest"
            parts.append(f"{name} {format_size(sum(t.nbytes for t in mine))}"
                         + (f" ({inner})" if inner else ""))
        if len(ranked) > _SHOWN_CASES:
            rest = sum(t.nbytes for t in self.terms if t.case in ranked[_SHOWN_CASES:])
            parts.append(f"{len(ranked) - _SHOWN_CASES} more case(s) {format_size(rest)}")
        return "; ".join(parts)

    def check(self, limit: int | None, *, what: str = "this case",
              option: str = "--max-memory / max_memory") -> None:
        """Raise :class:`~delaycomp.errors.ResourceError` when the total exceeds ``limit``
        (bytes; None: :func:`default_memory_limit`), keyed at the largest term."""
        limit = default_memory_limit() if limit is None else int(limit)
        if self.total <= limit:
            return
        top = self.largest
        raise ResourceError(
            f"{what} needs about {format_size(self.total)}, more than the limit "
            f"{format_size(limit)} ({option}); the largest term is {_case_prefix(top)}{top.name} "
            f"{format_size(top.nbytes)} ({top.detail}): {top.hint}. Estimate: {self.describe()}",
            key=top.key)


def footprint(n_steps: int, *, exogenous: int, records: int, delays: Sequence[float] = (),
              varying_delays: int | None = None, noise_draws: Sequence[int] = (),
              rls: Sequence[tuple[int, int, int, int]] = (), scheduled: int = 0, n_omega: int = 0,
              loops: int = 0, optimisers: Sequence[tuple[str, int, int]] = (),
              keys: dict[str, str] | None = None) -> Footprint:
    """The footprint of one case from its counts (bytes per term).

    Parameters
    ----------
    n_steps : int
        Steps of the time grid.
    exogenous : int
        Exogenous (open-loop, per-step) signals of the diagram.
    records : int
        Recorded signals (standard ones included, ``t`` excluded).
    delays : sequence of float
        Per delay element its largest delay in steps (``max τ / dt``): its ring buffer.
    varying_delays : int, optional
        How many of them hold a per-step schedule (default: all).
    noise_draws : sequence of int
        Per noise block its number of draws (one per hold interval).
    rls : sequence of (n, p_rows, history_rows, regressor_line)
        Per RLS element its parameters, the rows of its covariance store (n; a few for the fast
        form), the θ-history records it keeps and its delay lines' total length.
    scheduled : int
        Time-varying LTI elements (a model index per step, copied for the run).
    n_omega, loops : int
        Frequency grid size and analysed loops.
    optimisers : sequence of (key, n_omega, parameters)
        Per ``approximation: optimise`` its ``optimise.n_omega`` key path, its grid size and
        the coefficients it fits (num_degree + den_degree + 1).
    keys : dict, optional
        Key paths of the terms: ``time``, ``record``, ``delay``, ``noise``, ``rls``,
        ``analysis``.
    """
    keys = keys or {}
    n = int(n_steps)
    per_step = _F8 * n
    n_delay = len(delays)
    n_vary = n_delay if varying_delays is None else int(varying_delays)
    grid = exogenous * _EXO_COPIES + _BUILD_EXTRA + _RESULT_EXTRA \
        + _DELAY_PER_STEP * n_vary + 2 * scheduled \
        + (_NOISE_PER_STEP if noise_draws else 0)
    steps = f"{n:,} steps"
    terms = [
        FootprintTerm("the fixed overhead", _FIXED, None, "designs, tables, objects",
                      "nothing to shrink"),
        FootprintTerm("the time grid and per-step signals", grid * per_step, keys.get("time"),
                      f"{grid} arrays × {steps} × 8 B: exogenous signals, delay schedules, "
                      "time vectors",
                      "use a larger time.dt or a shorter time.t_end"),
        FootprintTerm("the recorded signals", records * per_step, keys.get("record"),
                      f"{records} signal(s) × {steps} × 8 B",
                      "record fewer signals (record.signals / record.add), or use a larger "
                      "time.dt or a shorter time.t_end"),
    ]
    if n_delay:
        buf = sum(math.ceil(d) + 2 for d in delays)
        terms.append(FootprintTerm("the delay lines", buf * _F8, keys.get("delay"),
                                   f"{n_delay} ring buffer(s) of max τ/dt + 2: {buf:,} "
                                   "samples × 8 B", "use a shorter delay or a larger time.dt"))
    if noise_draws:
        draws = sum(int(d) for d in noise_draws)
        terms.append(FootprintTerm("the noise draws", draws * _F8, keys.get("noise"),
                                   f"{draws:,} held values × 8 B",
                                   "use a longer noise hold (noise.hold)"))
    if rls:
        # P (n rows of stride ld), θ/φ/g/h and θ(0) (ld each), the θ history twice (the run's
        # and KernelResult.estimates' copy), the delay lines (two values per tap), P_final
        p = sum(rows * _pad8(k) + 6 * _pad8(k) + 2 * h * k + 2 * line + k * k
                for k, rows, h, line in rls)
        sizes = ", ".join(f"n = {k}" for k, _, _, _ in rls)
        terms.append(FootprintTerm("the RLS covariance", p * _F8, keys.get("rls"),
                                   f"P (n²), θ history and delay lines ({sizes}) × 8 B",
                                   "use fewer taps: a slower estimator rate (a larger period) "
                                   "covers the same delay range with fewer taps, or a larger "
                                   "theta_every"))
    if n_omega and loops:
        terms.append(FootprintTerm("the frequency grids", n_omega * loops * _FREQ_BYTES,
                                   keys.get("analysis"),
                                   f"{loops} loop(s) × {n_omega:,} frequencies × "
                                   f"{_FREQ_BYTES} B", "use a smaller analysis.n_omega"))
    for key, grid_size, n_par in optimisers:
        per_point = _MP_BYTES_FIXED + _MP_BYTES_PER_PARAMETER * int(n_par)
        terms.append(FootprintTerm("the MP-approximation optimiser's grid",
                                   int(grid_size) * per_point, key,
                                   f"{int(grid_size):,} frequencies × {per_point} B",
                                   f"use a smaller {key} (the default is 200)"))
    return Footprint(tuple(terms))


def _optimisers(case) -> list[tuple[str, int, int]]:
    """``(key, n_omega, parameters)`` of every ``approximation: optimise`` of the case's
    controller and compensators (the blocks that design one when the loop is built)."""
    out = []
    blocks = [("controller", case.controller)] + [
        (f"compensators.{i}", c) for i, c in enumerate(getattr(case, "compensators", ()))]
    for where, blk in blocks:
        params = getattr(blk, "params", None)
        if getattr(params, "approximation", None) != "optimise":
            continue
        opts = {**_MP_DEFAULTS, **{k: v for k, v in (getattr(params, "optimise", None) or {})
                                   .items() if v is not None}}
        out.append((f"{where}.optimise.n_omega", int(opts["n_omega"]),
                    int(opts["num_degree"]) + int(opts["den_degree"]) + 1))
    return out


def _case_prefix(term: FootprintTerm) -> str:
    return f"case {term.case!r}: " if term.case is not None else ""


def _pad8(n: int) -> int:
    return -(-int(n) // 8) * 8


def case_footprint(case) -> Footprint:
    """Estimate one validated case's footprint before it is built (nothing per-step is
    allocated here): its time grid, the standard exogenous signals, its recorded signals, its
    delays, its noise and its frequency grid. Compensators' own elements (an RLS estimator, a
    model delay) are counted by :func:`diagram_footprint` once the loop is built."""
    n = case.time.n_steps
    wanted = set(case.record.signals) - {"t"} - set(STANDARD_RECORD)
    delays = []
    for blk in (case.delay, case.output_delay):
        if blk.is_zero():
            continue
        tau = blk.constant_tau()
        if tau is None:  # the schedule on a coarse grid: its largest value
            grid = np.linspace(0.0, case.time.t_end, min(n, 4097))
            tau = float(np.max(blk.schedule(grid)))
        delays.append(float(tau) / case.time.dt)
    noise = _noise_draws(case)
    return footprint(n, exogenous=5, records=len(STANDARD_RECORD) + len(wanted),
                     delays=delays, noise_draws=noise,
                     n_omega=case.analysis.n_omega if case.analysis.margins else 0,
                     loops=1 if case.analysis.margins else 0, optimisers=_optimisers(case),
                     keys=_CASE_KEYS)


def _noise_draws(case) -> list[int]:
    draws = []
    for blk in (case.reference, case.disturbance, case.output_disturbance, case.noise):
        hold = getattr(getattr(blk, "params", None), "hold", None)
        if isinstance(hold, (int, float)) and hold > 0:
            draws.append(math.floor(case.time.t_end / hold + 1e-9) + 1)
    return draws


#: The scenario key each term of a case's footprint is refused at.
_CASE_KEYS = {"time": "time.t_end", "record": "record.signals", "delay": "delay",
              "noise": "noise.hold", "analysis": "analysis.n_omega"}


def diagram_footprint(diagram: Diagram, case=None, *, loops: int | None = None) -> Footprint:
    """The footprint of a built case: from its diagram (what the compiler and the kernel
    allocate) and, with ``case``, its noise draws and frequency grids (``loops`` analysed
    loops, default one)."""
    n = int(diagram.n_steps)
    dt = float(diagram.dt)
    delays, varying, rls, scheduled = [], 0, [], 0
    rls_key = None
    for el in diagram.elements:
        if isinstance(el, DelayElement):
            tau = np.asarray(el.tau, dtype=float)
            delays.append(float(np.max(tau)) / dt if tau.size else 0.0)
            varying += 1
        elif isinstance(el, RLSElement):
            k = el.n_parameters
            every = max(int(el.every), 1)
            samples = -(-n // every)
            hist = -(-samples // int(el.theta_every)) if el.theta_every else 0
            line = sum(int(taps) + int(el.first_lag) + 2 for _, taps in el.regressors) \
                + int(el.ar_taps) + 2
            # the fast transversal filter holds a few vectors in P's place, not n rows
            rows = 4 if el.algorithm == "fast" else k
            rls.append((k, rows, hist, line))
            rls_key = rls_key or _compensator_key(case, el.name)
        elif isinstance(el, DelayBankElement):
            # its rings of x and y (max lag + span + 1 each) and 4 sums per candidate, counted
            # as a delay line of that many samples (no per-step schedule)
            lag = (int(el.n_grid) - 1) * int(el.grid_step) + int(el.span) + 1
            delays.append(float(2 * lag + 4 * int(el.n_grid)))
        elif isinstance(el, ScheduledLTIElement):
            scheduled += 1
    keys = dict(_CASE_KEYS) if case is not None else {"time": "time.t_end",
                                                      "record": "record.signals"}
    if rls_key:
        keys["rls"] = rls_key
    noise = _noise_draws(case) if case is not None else []
    margins = case is not None and case.analysis.margins
    return footprint(n, exogenous=len(diagram.exogenous), records=len(diagram.record),
                     delays=delays, varying_delays=varying, noise_draws=noise, rls=rls,
                     scheduled=scheduled,
                     n_omega=case.analysis.n_omega if margins else 0,
                     loops=(1 if loops is None else loops) if margins else 0,
                     optimisers=_optimisers(case) if case is not None else (), keys=keys)


def _compensator_key(case, element: str) -> str | None:
    """``compensators.<i>`` of the compensator whose element ``element`` is (its name before
    the ``/``), when the case has one of that registry name."""
    if case is None:
        return None
    owner = element.split("/", 1)[0]
    comps = list(getattr(case, "compensators", ()))
    for i, comp in enumerate(comps):
        if str(getattr(comp, "registry_name", "")).endswith(owner):
            return f"compensators.{i}"
    return "compensators.0" if len(comps) == 1 else "compensators"


def physical_memory() -> int | None:
    """The machine's physical memory in bytes, or None where the system does not say."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    return int(pages) * int(size) if pages > 0 and size > 0 else None


def default_memory_limit() -> int:
    """The default limit: :data:`MEMORY_FRACTION` of the physical memory (of
    :data:`FALLBACK_MEMORY` where unknown), bytes."""
    return int(MEMORY_FRACTION * (physical_memory() or FALLBACK_MEMORY))


_UNITS = {"": 1, "b": 1, "k": 10**3, "kb": 10**3, "m": 10**6, "mb": 10**6, "g": 10**9,
          "gb": 10**9, "t": 10**12, "tb": 10**12, "kib": 2**10, "mib": 2**20, "gib": 2**30,
          "tib": 2**40}
_SIZE = re.compile(r"\s*([0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*")


def parse_size(text: str | int | float) -> int:
    """A size in bytes from ``4GiB``, ``500M``, ``2.5 GB``, ``1e9`` (``K``/``M``/``G``/``T``
    are powers of 1000, ``KiB``… powers of 1024; case-insensitive).

    Raises
    ------
    ValueError
        Not a size, not finite, or below 1 byte.
    """
    if isinstance(text, bool):
        raise ValueError(f"expected a size such as 4GiB or 500M, got {text!r}")
    if isinstance(text, (int, float)):
        value = float(text)
    else:
        m = _SIZE.fullmatch(str(text))
        if not m or m.group(2).lower() not in _UNITS:
            raise ValueError(f"expected a size such as 4GiB, 500M or 1e9 (bytes), got {text!r}")
        value = float(m.group(1)) * _UNITS[m.group(2).lower()]
    if not math.isfinite(value):
        raise ValueError(f"expected a finite size such as 4GiB or 500M, got {text!r}")
    if value < 1:  # 0, or a fraction of a byte: no limit any case could meet
        raise ValueError(f"expected a size of at least 1 byte, got {text!r}")
    return int(value)


def format_size(nbytes: float) -> str:
    """``1.5 GiB``, ``320 MiB``, ``12 KiB``, ``100 B``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if abs(nbytes) >= size:
            return f"{nbytes / size:.3g} {unit}"
    return f"{int(nbytes)} B"


def scenario_footprint(scenario) -> Footprint:
    """Every case's :func:`case_footprint` together (each term tagged with its case): a run
    keeps every case's recorded signals until the trace file is written."""
    terms: list[FootprintTerm] = []
    for name, case in scenario.cases.items():
        terms.extend(dataclasses.replace(t, case=name) for t in case_footprint(case).terms)
    return Footprint(tuple(terms))


def check_scenario(scenario, max_memory: int | None = None) -> Footprint:
    """Refuse a scenario whose estimated footprint (:func:`scenario_footprint`) exceeds
    ``max_memory`` (bytes; default :func:`default_memory_limit`), before any case is built.

    Returns the footprint. Raises :class:`~delaycomp.errors.ResourceError` naming the file,
    the largest term's key path and line, the estimate per term, the limit and how to shrink.
    """
    fp = scenario_footprint(scenario)
    n = len(scenario.cases)
    try:
        fp.check(max_memory, what=f"scenario {scenario.name!r} ({n} case{'' if n == 1 else 's'})")
    except ResourceError as err:
        raise locate_resource(scenario, fp.largest.case, err) from None
    return fp


def check_case(case, diagram: Diagram | None = None, *, loops: int | None = None,
               max_memory: int | None = None) -> Footprint:
    """Refuse one case over ``max_memory``: from the case alone, or (with ``diagram``) from its
    built diagram before it is compiled. The error's ``key`` is case-relative (the runner
    locates it in the file)."""
    fp = (case_footprint(case) if diagram is None
          else diagram_footprint(diagram, case, loops=loops))
    fp.check(max_memory, what=f"case {case.name!r}")
    return fp


def locate_resource(scenario, case: str | None, err: ResourceError) -> ResourceError:
    """``err`` (its ``key`` relative to case ``case``) located in the scenario's file: the key
    path the user wrote and its line, still a :class:`~delaycomp.errors.ResourceError`."""
    if case is None:
        return err
    plain = RuntimeError(err.message)
    plain.key = err.key  # type: ignore[attr-defined]
    where = locate_in_case(scenario, case, plain)
    return ResourceError(where.message, file=where.file, key=where.key, line=where.line,
                         override=where.override)
