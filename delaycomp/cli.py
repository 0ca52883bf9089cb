"""The ``delaycomp`` command line: a thin layer over the Python API.

Exit statuses (:mod:`delaycomp.cli_output`): 0 success; 1 a run that failed at run time (a case
that could not be built or run, a worker that died, a diverged case with ``--fail-on-diverged``);
2 a usage or configuration error (one message on stderr, never a traceback); 130 interrupted.
``--json`` prints one JSON document on stdout, progress and logs stay on stderr.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from ._version import __version__
from .cli_output import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    Output,
    error_document,
)
from .errors import DelaycompError, SweepFailed, SweepInterrupted

__all__ = ["app", "main"]


class _Command(typer.core.TyperCommand):
    """Help that shows an argument as its metavar says (``SCENARIO...``, ``A.h5``), without
    Typer's braces and type (``{SCENARIO}...``, ``SCENARIO <list[Path]>``)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        for param in self.params:
            if isinstance(param, typer.core.TyperArgument) and param.metavar:
                usage = param.metavar if param.required else f"[{param.metavar}]"
                # per instance, these two only: Typer has no option for either
                param._usage_display_name = lambda usage=usage: usage  # type: ignore[method-assign]
                param.display_type_rich = lambda ctx: None  # type: ignore[method-assign]

# rich_markup_mode=None: help text is printed as written (rich markup would eat the `[dask]`
# of "pip install 'delaycomp[dask]'")
app = typer.Typer(add_completion=True, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="Time-delay and disturbance compensation experiments (NMP-DOB, "
                       "adaptive Smith predictor) for linear non-minimum-phase loops.")
design_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None,
                         help="Design steps: H∞ controller, ...")
app.add_typer(design_app, name="design")

#: Options given before the command (`delaycomp --quiet run …`), for every command.
_GLOBAL = {"quiet": False}


def _show_version(value: bool) -> None:
    if value:
        typer.echo(f"delaycomp {__version__}")
        raise typer.Exit()


QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress, logs or warnings on "
                                        "stderr (errors still)")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout "
                                       "(progress and logs stay on stderr)")]


@app.callback()
def _options(version: Annotated[bool, typer.Option("--version", callback=_show_version,
                                                   is_eager=True,
                                                   help="Print the version and exit")] = False,
             quiet: QuietOpt = False) -> None:
    _GLOBAL["quiet"] = quiet


def _output(json: bool = False, quiet: bool = False) -> Output:
    """Where a command writes: see :class:`~delaycomp.cli_output.Output`."""
    return Output(json=json, quiet=quiet or _GLOBAL["quiet"])

SetOpt = Annotated[list[str] | None, typer.Option(
    "--set", metavar="KEY=VALUE", help="Override a key: --set time.t_end=50 or --set cases.tau10.delay.tau=5")]
FastOpt = Annotated[bool, typer.Option("--fast", help="Apply the scenario's `fast:` overrides")]
MaxMemoryOpt = Annotated[str | None, typer.Option(
    "--max-memory", metavar="SIZE",
    help="Refuse a case whose estimated memory exceeds SIZE (4GiB, 500M, 1e9 bytes; default "
         "half the machine's memory), before anything is allocated (docs/scenarios.md, "
         "\"Resource limits\")")]

MaxFileSizeOpt = Annotated[str | None, typer.Option(
    "--max-file-size", metavar="SIZE",
    help="Refuse a sweep whose file would exceed SIZE (default: as --max-memory's, the file "
         "is read back whole)")]


def _size(text: str | None, option: str = "--max-memory") -> int | None:
    """``--max-memory`` / ``--max-file-size`` in bytes (None: the default); a bad size is a
    usage error (exit 2)."""
    if text is None:
        return None
    from .loop.footprint import parse_size

    try:
        return parse_size(text)
    except ValueError as err:
        raise typer.BadParameter(str(err), param_hint=f"'{option}'") from None
ScenarioArg = Annotated[Path, typer.Argument(help="Scenario YAML file", dir_okay=False,
                                              metavar="SCENARIO")]


def _register_builtins() -> None:
    """The built-in blocks and figure kinds, registered by importing them (they are also
    declared as entry points, which an environment may lack)."""
    from . import blocks, figures  # noqa: F401


def _error(text: str) -> None:
    """An error line on stderr, always: the one way every command reports one."""
    Output().error(text)


def _check_figure(tf) -> None:
    """The file's figure section as ``plot`` would take it: options of their kinds' types and
    a kind that draws this sort of file (a sweep kind in a sweep file, a run's kind in a trace
    file), so that ``inspect``, ``report`` and ``compare`` refuse what ``plot`` refuses.

    Raises
    ------
    TraceError
        ``<file>: /@figure_json: …``.
    """
    from .errors import TraceError
    from .figures import check_figure_options
    from .registry import figure_kinds

    check_figure_options(tf)
    kind = str(tf.figure.get("kind", "time"))
    if (kind in figure_kinds(sweep=True)) != tf.is_sweep:
        drawn, found = (("a sweep kind", "a sweep file") if tf.is_sweep
                        else ("a run's figure kind", "a trace file"))
        raise TraceError(f"{tf.path}: /@figure_json: kind {kind!r:.60} in {found}; expected "
                         f"{drawn} ({', '.join(sorted(figure_kinds(sweep=tf.is_sweep)))})")


def _fail(err: Exception, out: Output | None = None, command: str | None = None) -> None:
    """A user error: one line on stderr (and the error document with ``--json``), exit 2."""
    _error(str(err))
    if out is not None and command is not None:
        out.document({"command": command, "ok": False, "error": error_document(err)})
    raise typer.Exit(EXIT_USAGE)


def _interrupted(message: str = "interrupted") -> None:
    """Ctrl-C: one line, exit 130."""
    typer.echo(f"{message}", err=True)
    raise typer.Exit(EXIT_INTERRUPTED)


def _fmt(v, spec=".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isnan(v):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return format(v, spec)


def _pole_text(g) -> str:
    """The rightmost closed-loop pole σ ± jω (1/s, rad/s), where the analysis located it."""
    if g is None or g.is_batch or math.isnan(g.max_real_pole):
        return "-"
    w = g.max_real_pole_freq
    return f"{g.max_real_pole:.3g}" + (f"±{w:.3g}j" if w > 0 else "")


def case_table(result) -> str:
    """The per-case table `run` prints: status, divergence (with its bound) and growth rate,
    peak |y| / max y / min y, overshoot, settling, errors, and the analysed loop's stability
    and margins ("unstable (Z = …)" in their place for an unstable loop)."""
    ref = None
    for c in result.cases.values():
        ref = ref or next((k[7:] for k in c.metrics if k.startswith("rms_vs_")), None)
    head = ["case", "status", "diverged at", "growth 1/s", "pole 1/s", "peak |y|", "max y",
            "min y", "OS %", "t_s s", "e_ss", "IAE", "ISE", f"RMS vs {ref}" if ref else "RMS",
            "stable", "margins", "wall s"]
    rows = [head]
    idealised = []
    for c in result.cases.values():
        m = c.metrics
        g = c.margins
        div = c.divergence_text()
        loop = c.attrs.get("analysed_loop", "main")
        mark = "" if c.attrs.get("analysed_loop_exact", True) else "*"
        if mark:
            idealised.append(f"{c.name} ({loop})")
        if g is None:
            stable, margins = "-", "-"
        else:
            # an idealised analysed loop says nothing of the simulated loop's stability
            stable = ("n/a*" if mark else
                      "-" if g.stable is None else "yes" if g.stable else "no")
            margins = ("" if loop == "main" else f"{loop}: ") + g.margins_text() + mark
            ideal = (c.loops.get("ideal") or {}).get("margins") if loop == "main" else None
            if ideal is not None:
                # a Smith predictor: the real loop's margins, the ideal K·P_m's beside them
                margins += f"; ideal (K·P_m): {ideal.margins_text()}"
            # a part of the simulated loop that is unstable on its own (a DOB's inner loop):
            # the whole is then unstable, whatever the analysed loop says
            parts = [name for name, other in c.loops.items()
                     if name != loop and other.get("exact", True)
                     and other.get("margins") is not None and other["margins"].unstable_text()]
            for name in parts:
                margins += f"; {name}: {c.loops[name]['margins'].unstable_text()}"
            if parts:
                stable = f"no ({', '.join(parts)})"
        rows.append([c.name, c.status, div[len("diverged at "):] if div else "-",
                     _fmt(m.get("growth_rate")), _pole_text(g), _fmt(m.get("peak")),
                     _fmt(m.get("max_y")), _fmt(m.get("min_y")),
                     _fmt(m.get("overshoot_pct")), _fmt(m.get("settling_time_s")),
                     _fmt(m.get("steady_state_error")), _fmt(m.get("iae")), _fmt(m.get("ise")),
                     _fmt(m.get(f"rms_vs_{ref}")) if ref else "-", stable, margins,
                     _fmt(c.timing.get("wall_s"), ".2f")])
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip()
             for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    notes = []
    if any(c.status == "diverged" for c in result.cases.values()):
        notes.append("growth: the fitted exponent of the envelope of y − r of a diverged run, or "
                     "of the signal that crossed the bound when y − r has no fit (a line "
                     "through the log of its last peaks after the transient); pole: the "
                     "analysed loop's rightmost closed-loop pole σ ± jω; the time of a "
                     "divergence depends on the bound, these do not")
    if idealised:
        notes.append("* the analysed loop is an idealisation, not the loop simulated (its "
                     "description in the trace says which): " + ", ".join(idealised))
    failed = [c.name for c in result.cases.values() if c.status == "failed"]
    if failed:
        notes.append(f"failed (not simulated, see the error above): {', '.join(failed)}")
    return "\n".join(lines + notes)


ScenariosArg = Annotated[list[Path], typer.Argument(help="Scenario YAML file(s)",
                                                    dir_okay=False, metavar="SCENARIO...")]
def _out_folder(value: Path | None) -> Path | None:
    """``--out``: refused as typer refuses a file (``file_okay=False``) when it lies under a
    file, which no folder can be made in."""
    if value is None:
        return value
    for above in value.absolute().parents:
        if above.exists():
            if not above.is_dir():
                raise typer.BadParameter(f"'{value}' is under '{above}', a file: expected a "
                                         "folder")
            break
    return value


OutDirOpt = Annotated[Path | None, typer.Option(
    "--out", help="Output folder (default results/<scenario>/; with several scenarios "
                  "<out>/<scenario>/)", file_okay=False, callback=_out_folder)]
WorkersOpt = Annotated[int | None, typer.Option(
    "--workers", "--jobs", "-j", min=1, metavar="N",
    help="Worker processes (--jobs is the same option; default: run 1, sweep every core)")]


def _run_one(path: Path, overrides: tuple[str, ...], fast: bool, out: Path | None, plot: bool,
             echo=None, quiet: bool = False,
             max_memory: int | None = None) -> tuple[bool, list[tuple[str, bool]], dict]:
    """Run one scenario; its output as ``(text, to_stderr)`` lines (also echoed live if
    ``echo``). Returns ``(ok, lines, document)``: ``ok`` False when a case failed or the run
    stopped on an error (a user error is a line and the document's ``error``, not an exception);
    ``document`` is the scenario's part of ``run --json``. With ``quiet`` the per-case progress
    and warnings are left out (errors stay)."""
    from .api import run_scenario
    from .cli_output import case_document, jsonable

    lines: list[tuple[str, bool]] = []
    doc: dict = {"file": str(path), "status": "ok", "error": None, "traces": None,
                 "figures": [], "cases": []}

    def say(text: str, err: bool = False) -> None:
        lines.append((text, err))
        if echo is not None:
            echo(text, err)

    def progress(name, res):
        if res.status == "failed":
            say(f"  {name}: failed", True)
            say(f"error: {res.reason}", True)
            return
        if quiet:
            return
        div = res.divergence_text()
        status = div if div else res.status
        tm = res.timing
        say(f"  {name}: {status} (build {tm['build_s']:.2f} s, compile "
            f"{tm['compile_s']:.3f} s + jit {tm['jit_s']:.2f} s, run {tm['run_s']:.3f} s)", True)
        for w in res.warnings:
            say(f"  warning [{name}]: {w}", True)

    try:
        result, trace, figures = run_scenario(path, overrides=overrides, fast=fast, out_dir=out,
                                              plot=plot, progress=progress,
                                              max_memory=max_memory)
    except DelaycompError as err:
        say(f"error: {err}", True)
        doc.update(status="error", error=error_document(err))
        return False, lines, doc
    doc.update(scenario=result.scenario, traces=str(trace), figures=[str(f) for f in figures],
               cases=jsonable([case_document(c) for c in result.cases.values()]))
    say(case_table(result))
    say(f"traces: {trace}")
    for f in figures:
        say(f"figure: {f}")
    failed = [c.name for c in result.cases.values() if c.status == "failed"]
    diverged = [c.name for c in result.cases.values() if c.status == "diverged"]
    doc["diverged"] = diverged
    if failed:
        # the other cases ran and are in the trace file; the exit status says one did not
        say(f"error: {path}: {len(failed)} case(s) failed: {', '.join(failed)} (recorded "
            f"with status 'failed' in {trace})", True)
        doc["status"] = "failed"
        return False, lines, doc
    return True, lines, doc


@app.command(cls=_Command)
def run(scenarios: ScenariosArg, set_: SetOpt = None, fast: FastOpt = False,
        out: OutDirOpt = None,
        no_plot: Annotated[bool, typer.Option("--no-plot", help="Skip the figure")] = False,
        workers: WorkersOpt = None,
        fail_on_diverged: Annotated[bool, typer.Option(
            "--fail-on-diverged", help="Exit 1 when a case diverged (for CI)")] = False,
        max_memory: MaxMemoryOpt = None,
        json: JsonOpt = False, quiet: QuietOpt = False):
    """Simulate every case of SCENARIO, write traces.h5 and render the figure.

    Several scenario files are all checked first (nothing runs when one is invalid: exit 2),
    then run one after the other, or in --workers processes; a scenario that fails is reported
    and the others still run. A case that cannot be built is recorded with status `failed` and
    its error, the other cases run, are written and drawn, and the exit status is 1.
    """
    from .loop.footprint import check_scenario
    from .progress import ScenarioProgress
    from .scenario import load_scenario

    output = _output(json, quiet)
    limit = _size(max_memory)
    _register_builtins()
    overrides = tuple(set_ or ())
    names = []
    errors = []
    for f in scenarios:
        try:
            sc = load_scenario(f, overrides=overrides, fast=fast)
            names.append(sc.name)
            check_scenario(sc, limit)  # before anything is built or allocated
        except DelaycompError as err:
            _error(str(err))
            errors.append({"file": str(f), **error_document(err)})
    seen: dict[str, Path] = {}
    for f, name in zip(scenarios, names, strict=False):
        if not errors and name in seen:  # both would write results/<name>/ (at once, in a pool)
            msg = (f"{f}: scenario name {name!r} is also the name of {seen[name]}; give each "
                   "scenario its own `name`")
            _error(msg)
            errors.append({"file": str(f), "type": "ScenarioError", "message": msg})
        seen.setdefault(name, f)
    if errors:
        output.document({"command": "run", "ok": False, "exit_code": EXIT_USAGE,
                         "errors": errors, "scenarios": []})
        raise typer.Exit(EXIT_USAGE)
    outs = ([out] if len(scenarios) == 1 else
            [None if out is None else out / name for name in names])
    todo = list(zip(scenarios, outs, strict=True))
    jobs = workers or 1
    docs: list[dict] = []

    def echo(text: str, err: bool) -> None:
        if err:
            typer.echo(text, err=True)
        else:
            output.result(text)

    display = ScenarioProgress(len(todo), quiet=output.quiet or len(todo) <= 1)
    try:
        with display:
            if jobs <= 1 or len(todo) <= 1:
                for i, (f, o) in enumerate(todo):
                    if len(todo) > 1:
                        output.result(f"== {f}" if i == 0 else f"\n== {f}")
                    ok, _lines, doc = _run_one(f, overrides, fast, o, not no_plot, echo=echo,
                                               quiet=output.quiet, max_memory=limit)
                    docs.append(doc)
                    display.finished(ok)
            else:
                _run_pool(todo, overrides, fast, not no_plot, jobs, echo, docs, display,
                          quiet=output.quiet, max_memory=limit)
    except KeyboardInterrupt:
        output.document({"command": "run", "ok": False, "exit_code": EXIT_INTERRUPTED,
                         "interrupted": True, "scenarios": docs})
        _interrupted(f"interrupted: {len(docs)}/{len(todo)} scenario(s) finished")
    failed = any(d["status"] != "ok" for d in docs)
    diverged = fail_on_diverged and any(d.get("diverged") for d in docs)
    if diverged and not failed:
        names_div = [f"{d.get('scenario')}/{c}" for d in docs for c in d.get("diverged", ())]
        _error(f"diverged (--fail-on-diverged): {', '.join(names_div)}")
    # a case refused by the resource guard once built (a compensator's estimator, a model
    # delay): a configuration error, as when the guard refuses before the build
    refused = any((d.get("error") or {}).get("type") == "ResourceError" for d in docs)
    code = (EXIT_USAGE if refused else EXIT_FAILED) if failed or diverged else EXIT_OK
    output.document({"command": "run", "ok": code == 0, "exit_code": code, "scenarios": docs})
    if code:
        raise typer.Exit(code)


def _run_pool(todo, overrides, fast: bool, plot: bool, jobs: int, echo, docs: list,
              display, *, quiet: bool, max_memory: int | None = None) -> None:
    """Scenarios in ``jobs`` spawned processes; each one's output printed when it is done."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from .sweeps.execute import single_threaded_children, worker_process_setup

    with single_threaded_children():
        # the workers leave Ctrl-C to this process and end with it (even on a SIGKILL)
        pool = ProcessPoolExecutor(max_workers=min(jobs, len(todo)),
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=worker_process_setup, initargs=(os.getpid(),))
        interrupted = False
        try:
            _collect(pool, todo, overrides, fast, plot, echo, docs, display, quiet, max_memory)
        except KeyboardInterrupt:
            # what has not started does not start; what runs is stopped now (the parent took
            # the Ctrl-C, the workers ignore it): a run has no partial file to keep
            interrupted = True
            # the pool's workers, through the public API (`run` starts no other process)
            procs = multiprocessing.active_children()
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(timeout=5)
            raise
        finally:  # a bug in a worker: what has not started does not start
            if not interrupted:
                pool.shutdown(wait=True, cancel_futures=True)


def _collect(pool, todo, overrides, fast: bool, plot: bool, echo, docs: list, display,
             quiet: bool, max_memory: int | None = None) -> None:
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    futures = {pool.submit(_run_one, f, overrides, fast, o, plot, None, quiet, max_memory): f
               for f, o in todo}
    for k, fut in enumerate(as_completed(futures)):
        echo(f"== {futures[fut]}" if k == 0 else f"\n== {futures[fut]}", False)
        try:
            done, lines, doc = fut.result()
        except BrokenProcessPool as err:  # a worker died (killed, out of memory)
            msg = f"{futures[fut]}: the worker process died ({err})"
            done, lines = False, [(f"error: {msg}", True)]
            doc = {"file": str(futures[fut]), "status": "error",
                   "error": {"type": "BrokenProcessPool", "message": msg}, "cases": []}
        docs.append(doc)
        for text, err in lines:
            echo(text, err)
        display.finished(done)


@app.command(cls=_Command)
def validate(files: Annotated[list[Path], typer.Argument(help="Scenario files",
                                                       metavar="SCENARIO...")],
             set_: SetOpt = None, fast: FastOpt = False,
             build: Annotated[bool, typer.Option(
                 "--build/--no-build",
                 help="Also build every case's loop, designs included (through the design "
                      "cache), as `run` would: an improper Q·Pm⁻¹, an estimator rate that is "
                      "not a multiple of dt, a recorded signal no block makes. --no-build "
                      "checks the file alone, without importing python-control (fast)")] = True,
             max_memory: MaxMemoryOpt = None, max_file_size: MaxFileSizeOpt = None,
             json: JsonOpt = False, quiet: QuietOpt = False):
    """Check scenario files without running them (exit 2 on the first problem of each file).

    The resource guard's estimate is checked too: from the file alone (with --no-build as
    well) and, with --build, from every built loop.
    """
    from .errors import ResourceError
    from .loop.footprint import check_scenario, locate_resource
    from .scenario import load_scenario, locate_in_case

    output = _output(json, quiet)
    limit = _size(max_memory)
    file_limit = _size(max_file_size, "--max-file-size")
    _register_builtins()
    bad = 0
    reports = []
    for f in files:
        entry: dict = {"file": str(f), "ok": True, "errors": [], "warnings": []}
        reports.append(entry)

        def refuse(err: Exception, entry: dict = entry) -> None:
            _error(str(err))
            entry["ok"] = False
            entry["errors"].append(error_document(err))

        try:
            sc = load_scenario(f, overrides=set_ or (), fast=fast)
            check_scenario(sc, limit)
        except DelaycompError as err:
            refuse(err)
            bad += 1
            continue
        entry.update(scenario=sc.name, cases=list(sc.cases))
        if "sweep" in sc.raw:
            from .sweeps.plan import check_resources, sweep_config

            try:
                cfg = sweep_config(sc, overrides=set_ or (), fast=fast)
                # the sweep's memory and file, from the file alone (--no-build too)
                check_resources(sc, cfg, [c for c in (cfg.cases or sc.cases) if c in sc.cases],
                                max_memory=limit, max_file_size=file_limit,
                                overrides=set_ or (), fast=fast)
            except DelaycompError as err:
                refuse(err)
                bad += 1
                continue
        if build:
            from .runner import BUILD_ERRORS, check_case

            for name, case in sc.cases.items():
                try:
                    warnings = check_case(case, max_memory=limit)
                except ResourceError as err:
                    refuse(locate_resource(sc, name, err))
                    continue
                except BUILD_ERRORS as err:
                    refuse(locate_in_case(sc, name, err))
                    continue
                for w in warnings:
                    output.log(f"  warning [{name}]: {w}")
                    entry["warnings"].append({"case": name, "message": w})
            if entry["ok"] and "sweep" in sc.raw:
                # the sweep's own checks that need the built loops (its recorded signals, its
                # analysed loop, its parameter paths), without drawing or running a sample
                from .sweeps.plan import check_plan

                try:
                    check_plan(sc, overrides=set_ or (), fast=fast, max_memory=limit,
                               max_file_size=file_limit)
                except DelaycompError as err:
                    refuse(err)
            if not entry["ok"]:
                bad += 1
                continue
        built = ", every loop built" if build else ""
        n = len(sc.cases)
        output.result(f"{f}: ok ({n} case{'' if n == 1 else 's'}: {', '.join(sc.cases)}{built})")
    output.document({"command": "validate", "ok": not bad, "built": build,
                     "exit_code": EXIT_USAGE if bad else EXIT_OK, "files": reports})
    if bad:
        raise typer.Exit(EXIT_USAGE)


@app.command(cls=_Command)
def plot(trace: Annotated[Path, typer.Argument(help="traces.h5 written by `run`",
                                                metavar="TRACES")],
         out: Annotated[Path | None, typer.Option(
             "--out", help="Output folder (default: the trace file's folder)",
             file_okay=False)] = None,
         quiet: QuietOpt = False):
    """Render the figure of a trace file, from the file alone."""
    from .figures import plot_traces

    output = _output(quiet=quiet)
    try:
        for f in plot_traces(trace, out):
            output.result(f"figure: {f}")
    except DelaycompError as err:
        _fail(err)


@app.command(cls=_Command)
def inspect(trace: Annotated[Path, typer.Argument(help="traces.h5 written by `run`",
                                                   metavar="TRACES")],
            json: JsonOpt = False, quiet: QuietOpt = False):
    """Summarise a trace file: cases, status, signals, margins, metrics."""
    from .traces import inspect_traces, read_traces

    output = _output(json, quiet)
    try:
        tf = read_traces(trace)
        _check_figure(tf)  # a file every reader refuses or none (docs/traces.md)
        if json:
            from .cli_output import trace_document

            output.document(trace_document(tf))
        else:
            output.result(inspect_traces(tf))
    except DelaycompError as err:
        _fail(err, output, "inspect")


@app.command(cls=_Command, hidden=True)
def warm(quiet: QuietOpt = False):
    """Compile the simulation kernels into numba's on-disk cache (``make figures`` runs it)."""
    from .api import warm_kernels

    _output(quiet=quiet).log(f"simulation kernel ready ({warm_kernels():.2f} s)")


@app.command(cls=_Command)
def blocks(quiet: QuietOpt = False):
    """List the registered blocks with their parameters and units."""
    from .registry import BROKEN_PLUGINS, names

    output = _output(quiet=quiet)
    _register_builtins()
    for kind, table in names().items():
        typer.echo(f"[{kind}]")
        if not table:
            typer.echo("  (none yet)")
        for name, cls in table.items():
            typer.echo(f"  {name}: {cls.summary}")
            for fname, field in cls.Params.model_fields.items():
                unit = (field.json_schema_extra or {}).get("unit", "") \
                    if isinstance(field.json_schema_extra, dict) else ""
                default = "required" if field.is_required() else f"default {field.default!r}"
                typer.echo(f"      {fname}" + (f" [{unit}]" if unit else "")
                           + f" ({default}): {field.description or ''}")
    for group, name, value, error in BROKEN_PLUGINS:
        output.log(f"warning: entry point {name!r} ({value}) of {group} failed to load: {error}")


@app.command(cls=_Command)
def report(traces: Annotated[list[Path] | None, typer.Argument(
               help="Trace files (default: results/*/traces.h5 and results/*/sweep.h5)",
               metavar="TRACES...")] = None,
           out: Annotated[Path, typer.Option(
               "--out", help="Output folder: writes <out>/reproduction.md (its figures beside "
                             "it); a path ending in .md is that file", )] = Path("docs"),
           quiet: QuietOpt = False):
    """Write docs/reproduction.md: every thesis number beside ours, with the reason for gaps."""
    from .report import write_report
    from .traces import read_traces

    files = traces or sorted([*Path("results").glob("*/traces.h5"),
                              *Path("results").glob("*/sweep.h5")])
    target = out if out.suffix == ".md" else out / "reproduction.md"
    try:
        read = [read_traces(f) for f in files]
        for tf in read:  # a file every reader refuses or none (docs/traces.md)
            _check_figure(tf)
        path = write_report(read, target)
    except DelaycompError as err:
        _fail(err)
    _output(quiet=quiet).result(f"report: {path}")


@design_app.command("hinf", cls=_Command)
def design_hinf(
        backoff: Annotated[float, typer.Option(help="γ = γ_opt·(1 + backoff)")] = 0.0013,
        eps_u: Annotated[float, typer.Option(help="control weight z3 = eps_u·u")] = 1e-2,
        shift: Annotated[float, typer.Option(help="design integrator s → s + shift, rad/s")]
        = 1e-4,
        out: Annotated[Path | None, typer.Option(
            "--out", help="Export folder (writes hinf_controller.yaml and .npz)",
            file_okay=False)] = None,
        quiet: QuietOpt = False):
    """Design the H∞ mixed-sensitivity controller of eq. 5-5 for the Tower Trainer 60."""
    del quiet  # accepted as everywhere; this command prints its result and errors only
    import control
    import numpy as np

    from .analysis.margins import loop_margins
    from .design.hinf import export_npz, export_yaml, tower_trainer_design
    from .design.plants import TOWER_TRAINER_60_DEN, TOWER_TRAINER_60_NUM

    try:
        d = tower_trainer_design(backoff=backoff, eps_u=eps_u, shift=shift)
    except DelaycompError as err:
        _fail(err)
    K = d.controller
    P = control.tf(list(TOWER_TRAINER_60_NUM), list(TOWER_TRAINER_60_DEN))
    m = loop_margins(control.series(K, control.ss(P)))
    tf = control.tf(K)
    np.set_printoptions(precision=6, linewidth=120)
    typer.echo(f"gamma_opt = {d.gamma_opt:.6f}, gamma = {d.gamma:.6f} (backoff {backoff:g})")
    typer.echo(f"controller order {K.nstates}; poles {np.sort_complex(K.poles())}")
    typer.echo(f"num = {np.ravel(tf.num[0][0])}")
    typer.echo(f"den = {np.ravel(tf.den[0][0])}")
    typer.echo(f"GM = {m.gm_db:.2f} dB at {m.wpc:.4g} rad/s, PM = {m.pm_deg:.2f} deg at "
               f"{m.wgc:.4g} rad/s (thesis: 38.5 dB, 76.1 deg)")
    for w, g in m.phase_crossings:
        typer.echo(f"  phase crossing {w:.4g} rad/s: GM {g:.2f} dB")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        export_yaml(d, out / "hinf_controller.yaml")
        export_npz(d, out / "hinf_controller.npz")
        typer.echo(f"exported {out / 'hinf_controller.yaml'} and {out / 'hinf_controller.npz'}")


@design_app.command("mp-approx", cls=_Command)
def design_mp_approx(
        plant: Annotated[str, typer.Option(help="a named plant (tower_trainer_60) whose RHP "
                                                "zeros are approximated")] = "tower_trainer_60",
        num: Annotated[str | None, typer.Option(
            help="instead of --plant: a numerator, e.g. '-1,25' for −s + 25")] = None,
        cost: Annotated[str, typer.Option(help="cost reading: literal, phase_difference, "
                                               "wrapped_phase_difference")]
        = "wrapped_phase_difference",
        num_degree: Annotated[int, typer.Option(help="degree of N_approx")] = 2,
        den_degree: Annotated[int, typer.Option(help="degree of D_approx")] = 1,
        min_leading: Annotated[float | None, typer.Option(
            help="keep |leading coefficient| ≥ this (non-causal)")] = 0.1,
        min_damping: Annotated[float | None, typer.Option(
            help="minimum damping of complex roots")] = 0.75,
        starts: Annotated[int, typer.Option(help="optimiser starting points")] = 8,
        out: Annotated[Path | None, typer.Option(
            "--out", help="Output folder: writes <out>/mp_approx.yaml (a path ending in .yaml "
                          "is that file)")] = None,
        bode: Annotated[Path | None, typer.Option("--bode", help="write a Bode comparison "
                                                                 "(N_P, approximation, N_P(−s)) "
                                                                 "as PNG")] = None,
        quiet: QuietOpt = False):
    """MP approximation of a plant's RHP-zero factor (eq. 2-16, 2-17, 5-6…5-9)."""
    del quiet  # accepted as everywhere; this command prints its result and errors only
    import numpy as np
    import yaml

    from .design import mp_approx as mpa
    from .registry import lookup

    _register_builtins()
    try:
        if num is not None:
            try:
                coeffs = [float(c) for c in num.split(",")]
            except ValueError:
                _fail(DelaycompError(f"--num: expected comma-separated numbers, found {num!r}"))
        else:
            from .errors import RegistryError

            try:
                block = lookup("lti", plant).from_dict({})
            except (RegistryError, ValueError) as err:
                _fail(DelaycompError(f"--plant: {err}"))
            coeffs = list(block.coefficients(None)[0])
        fac = mpa.rhp_factor(coeffs)
        if not fac.zeros:
            _fail(DelaycompError(f"the numerator {coeffs} has no RHP zero to approximate"))
        res = mpa.mp_approximation(fac.n_p, num_degree=num_degree, den_degree=den_degree,
                                   cost=cost, min_leading=min_leading, min_damping=min_damping,
                                   starts=starts)
    except (DelaycompError, ValueError) as err:
        _fail(err)
    typer.echo(res.report())
    if out is not None:
        target = out if out.suffix in (".yaml", ".yml") else out / "mp_approx.yaml"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(yaml.safe_dump(res.to_yaml_dict(), sort_keys=False), encoding="utf-8")
        typer.echo(f"exported {target}")
    if bode is not None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        w = np.logspace(-2, np.log10(10 * max(z.real for z in fac.zeros)), 600)
        b = res.bode_data(w)
        fig = Figure(figsize=(7, 5))
        FigureCanvasAgg(fig)
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        for resp, label in ((b.n_p, "N_P"), (b.approx, "MP approximation"),
                            (b.mirrored, "N_P(−s)")):
            ax1.semilogx(w, 20 * np.log10(np.abs(resp)), label=label)
            ax2.semilogx(w, np.degrees(np.unwrap(np.angle(resp))))
        ax1.set_ylabel("|·| [dB]")
        ax2.set_ylabel("phase [deg]")
        ax2.set_xlabel("ω [rad/s]")
        ax1.legend()
        fig.savefig(bode, metadata={"Software": None})
        typer.echo(f"bode: {bode}")


@app.command(cls=_Command)
def sweep(scenario: ScenarioArg, set_: SetOpt = None, fast: FastOpt = False,
          out: Annotated[Path | None, typer.Option(
              "--out", help="Output folder (default results/<scenario>/)",
              file_okay=False, callback=_out_folder)] = None,
          workers: WorkersOpt = None,
          scheduler: Annotated[str | None, typer.Option(
              "--scheduler", help="Run on this Dask cluster, e.g. tcp://host:8786 "
                                  "(needs delaycomp[dask]); its dashboard link is printed")] = None,
          scheduler_timeout: Annotated[float, typer.Option(
              "--scheduler-timeout", min=0.1, help="Seconds to wait for a Dask worker (at the "
                                                   "start, and when none is left): then exit 1")
          ] = 30.0,
          resume: Annotated[bool, typer.Option(
              "--resume", help="Continue an interrupted sweep (same definition) from its "
                               "partial file")] = False,
          n: Annotated[int | None, typer.Option(
              "-n", "--n", min=1, help="Samples (per grid point): shorthand for "
                                       "--set sweep.n=N")] = None,
          no_plot: Annotated[bool, typer.Option("--no-plot", help="Skip the figure")] = False,
          dry_run: Annotated[bool, typer.Option(
              "--dry-run", help="Validate and print the plan without running it")] = False,
          fail_on_diverged: Annotated[bool, typer.Option(
              "--fail-on-diverged", help="Exit 1 when a sample diverged (for CI)")] = False,
          max_memory: MaxMemoryOpt = None, max_file_size: MaxFileSizeOpt = None,
          json: JsonOpt = False, quiet: QuietOpt = False):
    """Monte Carlo / grid sweep of SCENARIO's `sweep:` section: results/<scenario>/sweep.h5.

    Progress on stderr: a live bar on a terminal, a line per 10 % otherwise. Ctrl-C stops it
    (exit 130) keeping the finished samples in the partial file: continue with --resume.
    """
    from .api import run_sweep
    from .cli_output import sweep_document
    from .progress import SweepProgress
    from .sweeps.study import format_summary, load_sweep

    output = _output(json, quiet)
    limits = {"max_memory": _size(max_memory),
              "max_file_size": _size(max_file_size, "--max-file-size")}
    display = SweepProgress(f"sweep {scenario.stem}", quiet=output.quiet)
    try:
        if dry_run:
            _sc, plan = load_sweep(scenario, overrides=set_ or (), fast=fast, n=n, **limits)
            params = []
            output.result(f"sweep {plan.scenario}: {plan.kind}, {plan.n} samples "
                          f"({plan.n_per_point} per grid point), cases "
                          f"{', '.join(plan.case_names)}")
            for p in plan.parameters:
                col = plan.values[:, plan.parameters.index(p)]
                what = "δ (relative)" if p.relative else "value"
                params.append({"name": p.name, "source": p.source, "relative": p.relative,
                               "min": float(col.min()), "max": float(col.max())})
                output.result(f"  {p.name} [{p.source}] {what}: {col.min():.6g} … "
                              f"{col.max():.6g}")
            output.document({"command": "sweep", "dry_run": True, "ok": True,
                             "scenario": plan.scenario, "kind": plan.kind, "n": plan.n,
                             "n_per_point": plan.n_per_point, "cases": list(plan.case_names),
                             "parameters": params})
            return
        with display:
            res = run_sweep(scenario, overrides=set_ or (), fast=fast, n=n, out_dir=out,
                            workers=workers, scheduler=scheduler, resume=resume,
                            plot=not no_plot, progress=display,
                            scheduler_timeout=scheduler_timeout, **limits)
    except SweepInterrupted as err:
        output.document({"command": "sweep", "ok": False, "interrupted": True,
                         "exit_code": EXIT_INTERRUPTED, "error": error_document(err)})
        _interrupted(str(err))
    except KeyboardInterrupt:  # before the sweep began (loading, planning)
        _interrupted()
    except SweepFailed as err:  # at run time (a worker died): 1, the definition was fine
        _error(str(err))
        output.document({"command": "sweep", "ok": False, "exit_code": EXIT_FAILED,
                         "error": error_document(err)})
        raise typer.Exit(EXIT_FAILED) from None
    except DelaycompError as err:
        _fail(err, output, "sweep")
    output.result(format_summary(res.summary))
    output.result(f"sweep: {res.path} ({res.computed} samples computed in "
                  f"{res.timing.get('total_s', 0.0):.1f} s)")
    for f in res.figures:
        output.result(f"figure: {f}")
    diverged = int(res.summary.get("diverged", 0) or 0)
    errors = int(res.summary.get("errors", 0) or 0)
    code = EXIT_OK
    if errors:
        _error(f"{errors} sample(s) could not be run (status 'error' in "
                   f"{res.path})")
        code = EXIT_FAILED
    if fail_on_diverged and diverged:
        _error(f"{diverged} sample(s) diverged (--fail-on-diverged)")
        code = EXIT_FAILED
    output.document({**sweep_document(res), "ok": code == 0, "exit_code": code})
    if code:
        raise typer.Exit(code)


@app.command(cls=_Command)
def compare(a: Annotated[Path, typer.Argument(help="Trace file A (traces.h5 or sweep.h5)",
                                             metavar="A.h5")],
            b: Annotated[Path, typer.Argument(help="Trace file B, compared with A (B − A)",
                                             metavar="B.h5")],
            signal: Annotated[str, typer.Option("--signal", help="Signal to overlay")] = "y",
            case: Annotated[list[str] | None, typer.Option(
                "--case", metavar="CASE", help="Case to compare (repeat; default: every case in both)")] = None,
            out: Annotated[Path | None, typer.Option(
                "--out", help="Figure folder (default: A's folder)", file_okay=False,
                callback=_out_folder)] = None,
            quiet: QuietOpt = False):
    """Overlay two runs (a figure) and print the differences of their metrics, B − A."""
    del quiet  # accepted as everywhere; this command prints its result and errors only
    from .figures.compare import plot_compare
    from .traces import read_traces
    from .traces.compare import comparison_text

    try:
        read = [read_traces(a), read_traces(b)]
        for tf in read:  # a file every reader refuses or none (docs/traces.md)
            _check_figure(tf)
        comp, files = plot_compare(*read, out if out is not None else a.parent, signal=signal,
                                   cases=case)
    except DelaycompError as err:
        _fail(err)
    typer.echo(comparison_text(comp))
    for f in files:
        typer.echo(f"figure: {f}")


@app.command(cls=_Command)
def examples(folder: Annotated[Path, typer.Argument(help="Folder to copy the scenarios into",
                                                    metavar="FOLDER")],
             overwrite: Annotated[bool, typer.Option(
                 "--overwrite", help="Replace files of the same name")] = False,
             quiet: QuietOpt = False):
    """Copy the example scenarios (the thesis figures) out of the package, to run anywhere."""
    from .scenario.examples import copy_examples

    try:
        files = copy_examples(folder, overwrite=overwrite)
    except DelaycompError as err:
        _fail(err)
    typer.echo(f"{len(files)} example scenarios in {folder}: "
               f"{', '.join(f.name for f in files)}")
    _output(quiet=quiet).log(f"run one: delaycomp run {folder / 'fig6_9.yaml'}")


CaseOpt = Annotated[str | None, typer.Option(
    "--case", metavar="CASE", help="The case to run (default: the scenario's only case)")]
PeriodOpt = Annotated[float | None, typer.Option(
    "--period", metavar="S",
    help="Wall-clock period, s (default the scenario's dt: real time; shorter runs "
         "accelerated)")]
NetworkDelayOpt = Annotated[float | None, typer.Option(
    "--network-delay", min=0.0, metavar="S",
    help="Injected constant network delay of the datagrams this process receives, s of loop "
         "time (scaled with --period)")]
NetworkProfileOpt = Annotated[str | None, typer.Option(
    "--network-delay-profile", metavar="YAML",
    help="A varying network delay: a scenario delay block, e.g. '{type: sinusoidal, mean: "
         "0.1, amplitude: 0.05, period: 20}'")]
ConnectTimeoutOpt = Annotated[float, typer.Option(
    "--connect-timeout", metavar="S",
    help="Seconds to wait for the other process: then exit 1")]
RealtimeOutOpt = Annotated[Path | None, typer.Option(
    "--out", help="Output folder of the record (default results/<scenario>/)", file_okay=False,
    callback=_out_folder)]


def _positive(value: float | None, option: str, upper: float | None = None) -> None:
    """A usage error (exit 2) unless ``value`` is None or a finite number in (0, upper)."""
    if value is not None and not (value > 0 and math.isfinite(value)
                                  and (upper is None or value < upper)):
        bound = f"in (0, {upper:g})" if upper is not None else "finite and > 0"
        raise typer.BadParameter(f"expected {bound}, found {value:g}", param_hint=f"'{option}'")


def _network_delay(delay: float | None, profile: str | None):
    """``--network-delay`` / ``--network-delay-profile`` as a NetworkDelay (None: no delay)."""
    from .realtime import NetworkDelay

    if delay is not None and profile is not None:
        raise typer.BadParameter("give --network-delay or --network-delay-profile, not both",
                                 param_hint="'--network-delay'")
    if delay is not None:
        return NetworkDelay.fixed(delay)
    return NetworkDelay.from_spec(profile) if profile is not None else None


def _realtime_case(scenario: Path, case: str | None, set_: list[str] | None):
    """The scenario loaded and the case named (a usage error, exit 2, when either is wrong)."""
    from .realtime import case_name
    from .scenario import load_scenario

    _register_builtins()
    sc = load_scenario(scenario, overrides=set_ or ())
    return sc, case_name(sc, case)


def _steps(sc, case: str, steps: int | None, t_end: float | None) -> int:
    from .realtime import steps_for

    if steps is not None and t_end is not None:
        raise typer.BadParameter("give --steps or --t-end, not both", param_hint="'--steps'")
    time_ = sc.cases[case].time
    n = steps if steps is not None else steps_for(time_.dt, t_end if t_end is not None
                                                  else time_.t_end)
    if n > time_.n_steps:
        # the step objects read the scenario's reference (and noise) per step, to its horizon
        raise typer.BadParameter(
            f"{n} steps go beyond the scenario's horizon, t_end = {time_.t_end:g} s "
            f"({time_.n_steps} steps): raise it with --set time.t_end=…",
            param_hint="'--steps' / '--t-end'")
    return n


StepsOpt = Annotated[int | None, typer.Option(
    "--steps", min=1, metavar="N", help="Loop steps to run (default: the scenario's t_end)")]
TEndOpt = Annotated[float | None, typer.Option(
    "--t-end", min=0.0, metavar="S", help="Run to this loop time, s, instead of --steps")]


@app.command("serve-plant", cls=_Command)
def serve_plant(scenario: ScenarioArg,
                controller: Annotated[str, typer.Option(
                    "--controller", metavar="HOST:PORT",
                    help="The serve-controller process's address")],
                case: CaseOpt = None, set_: SetOpt = None,
                host: Annotated[str, typer.Option(
                    "--host", help="Address to bind (0.0.0.0 for a controller on another "
                                   "machine)")] = "127.0.0.1",
                port: Annotated[int, typer.Option("--port", min=0, max=65535,
                                                  help="UDP port to bind (0: any free one)")]
                = 0,
                period: PeriodOpt = None, steps: StepsOpt = None, t_end: TEndOpt = None,
                network_delay: NetworkDelayOpt = None,
                network_delay_profile: NetworkProfileOpt = None,
                deadline: Annotated[float | None, typer.Option(
                    "--deadline", metavar="PERIODS", help="Apply u(k) if it arrived this many periods after "
                                            "tick k, else hold the last u (default 0.5)")]
                = None,
                connect_timeout: ConnectTimeoutOpt = 10.0, out: RealtimeOutOpt = None,
                json: JsonOpt = False, quiet: QuietOpt = False):
    """The plant of CASE in real time: tick at --period, send y(k) to the controller process,
    apply the u(k) that has arrived by its deadline (else hold the last one).

    Writes <out>/realtime_<case>_plant.npz. Exit 1 when the controller does not answer or goes
    silent (the steps run are still written).
    """
    from .errors import PeerError
    from .realtime import DEADLINE, load_plant, parse_address, record_paths, run_plant

    output = _output(json, quiet)
    _positive(period, "--period")
    _positive(deadline, "--deadline", 1.0)
    _positive(connect_timeout, "--connect-timeout")
    try:
        address = parse_address(controller)
    except ValueError as err:
        raise typer.BadParameter(str(err), param_hint="'--controller'") from None
    try:
        sc, name = _realtime_case(scenario, case, set_)
        n = _steps(sc, name, steps, t_end)
        delay = _network_delay(network_delay, network_delay_profile)
        plant = load_plant(scenario, name, set_ or ())
        rec = run_plant(plant, address, n, period=period, network_delay=delay,
                        deadline=DEADLINE if deadline is None else deadline,
                        connect_timeout=connect_timeout, host=host, port=port,
                        log=output.log)
    except KeyboardInterrupt:
        output.document({"command": "serve-plant", "ok": False, "interrupted": True,
                         "exit_code": EXIT_INTERRUPTED})
        _interrupted()
    except PeerError as err:
        _error(str(err))
        output.document({"command": "serve-plant", "ok": False, "exit_code": EXIT_FAILED,
                         "error": error_document(err)})
        raise typer.Exit(EXIT_FAILED) from None
    except DelaycompError as err:
        _fail(err, output, "serve-plant")
    path = rec.save(record_paths(out if out is not None else Path("results") / sc.name,
                                 name)["plant"])
    report = _plant_report(rec, delay)
    output.result(report.text())
    output.result(f"record: {path}")
    code = EXIT_FAILED if rec.error else EXIT_OK
    if rec.error:
        _error(rec.error)
    output.document({"command": "serve-plant", "ok": code == 0, "exit_code": code,
                     "record": str(path), "error": rec.error,
                     "report": report.to_dict()})
    if code:
        raise typer.Exit(code)


def _plant_report(rec, delay):
    """The plant's half of the report (no controller record, no simulation)."""
    from .realtime import loop_report

    m = 0 if delay is None else delay.whole_periods(rec.dt)
    return loop_report(rec, None, delay_steps=m)


@app.command("serve-controller", cls=_Command)
def serve_controller(scenario: ScenarioArg, case: CaseOpt = None, set_: SetOpt = None,
                     host: Annotated[str, typer.Option(
                         "--host", help="Address to bind (0.0.0.0 to serve a plant on "
                                        "another machine)")] = "127.0.0.1",
                     port: Annotated[int, typer.Option(
                         "--port", min=0, max=65535, help="UDP port to listen on (0: any free "
                                                          "one, printed on stderr)")] = 0,
                     port_file: Annotated[Path | None, typer.Option(
                         "--port-file", dir_okay=False,
                         help="Write the port listened on to this file (once listening)")]
                     = None,
                     network_delay: NetworkDelayOpt = None,
                     network_delay_profile: NetworkProfileOpt = None,
                     connect_timeout: ConnectTimeoutOpt = 30.0, out: RealtimeOutOpt = None,
                     json: JsonOpt = False, quiet: QuietOpt = False):
    """The controller of CASE: listen on --port, answer each y(k) of the plant process with
    u(k); stop at the plant's end.

    Writes <out>/realtime_<case>_controller.npz. Exit 1 when no plant says hello within
    --connect-timeout or it goes silent.
    """
    from .atomic_files import atomic_write_text
    from .errors import PeerError
    from .realtime import Link, load_controller, record_paths, run_controller

    output = _output(json, quiet)
    _positive(connect_timeout, "--connect-timeout")
    try:
        sc, name = _realtime_case(scenario, case, set_)
        delay = _network_delay(network_delay, network_delay_profile)
        ctrl = load_controller(scenario, name, set_ or ())
        with Link(host, port) as link:
            def ready() -> None:  # warm: the plant may start now
                output.log(f"controller: listening on UDP {host}:{link.port}")
                if port_file is not None:
                    atomic_write_text(port_file, f"{link.port}\n")

            if port_file is not None:  # a previous run's port is no port of this one
                port_file.unlink(missing_ok=True)
            try:
                rec = run_controller(ctrl, link, network_delay=delay,
                                     connect_timeout=connect_timeout, log=output.log,
                                     ready=ready)
            finally:
                if port_file is not None:
                    port_file.unlink(missing_ok=True)
    except KeyboardInterrupt:
        output.document({"command": "serve-controller", "ok": False, "interrupted": True,
                         "exit_code": EXIT_INTERRUPTED})
        _interrupted()
    except PeerError as err:
        _error(str(err))
        output.document({"command": "serve-controller", "ok": False,
                         "exit_code": EXIT_FAILED, "error": error_document(err)})
        raise typer.Exit(EXIT_FAILED) from None
    except DelaycompError as err:
        _fail(err, output, "serve-controller")
    path = rec.save(record_paths(out if out is not None else Path("results") / sc.name,
                                 name)["controller"])
    output.result(f"controller: {rec.steps} steps, {rec.counts['received']} y received, "
                  f"{rec.counts['out_of_order']} dropped")
    output.result(f"record: {path}")
    code = EXIT_FAILED if rec.error else EXIT_OK
    if rec.error:
        _error(rec.error)
    output.document({"command": "serve-controller", "ok": code == 0, "exit_code": code,
                     "record": str(path), "error": rec.error, "steps": rec.steps,
                     "datagrams": rec.counts})
    if code:
        raise typer.Exit(code)


@app.command("realtime", cls=_Command)
def realtime(scenario: ScenarioArg, case: CaseOpt = None, set_: SetOpt = None,
             period: PeriodOpt = None,
             speed: Annotated[float | None, typer.Option(
                 "--speed", metavar="X",
                 help="Run X times faster than real time: --period = dt / X")] = None,
             steps: StepsOpt = None, t_end: TEndOpt = None,
             network_delay: Annotated[float | None, typer.Option(
                 "--network-delay", min=0.0, metavar="S",
                 help="Injected constant delay of the u datagrams (controller → plant), s of "
                      "loop time")] = None,
             network_delay_profile: NetworkProfileOpt = None,
             deadline: Annotated[float | None, typer.Option(
                 "--deadline", metavar="PERIODS", help="The plant applies u(k) if it arrived "
                                                        "this many periods after tick k, else "
                                                        "holds the last u (default 0.5)")]
             = None,
             no_compare: Annotated[bool, typer.Option(
                 "--no-compare", help="Skip the simulator's run of the case")] = False,
             out: RealtimeOutOpt = None, json: JsonOpt = False, quiet: QuietOpt = False):
    """Run CASE's plant and controller as two processes on localhost over UDP (serve-plant and
    serve-controller), then print the report: deadline misses, jitter, datagrams and the closed
    loop against the simulator.

    Writes <out>/realtime_<case>_plant.npz, …_controller.npz and realtime_<case>.json. Exit 1
    when a process failed.
    """
    from .errors import PeerError
    from .realtime import run_realtime

    output = _output(json, quiet)
    _positive(period, "--period")
    _positive(speed, "--speed")
    _positive(deadline, "--deadline", 1.0)
    if period is not None and speed is not None:
        raise typer.BadParameter("give --period or --speed, not both", param_hint="'--speed'")
    try:
        sc, name = _realtime_case(scenario, case, set_)
        n = _steps(sc, name, steps, t_end)
        _network_delay(network_delay, network_delay_profile)  # refused here, not in a child
        dt = sc.cases[name].time.dt
        wall = period if period is not None else dt / speed if speed is not None else dt
        output.log(f"realtime: {sc.name}/{name}, {n} steps at {wall * 1e3:g} ms "
                   f"(about {n * wall:.1f} s)")
        out_dir = out if out is not None else Path("results") / sc.name
        res = run_realtime(scenario, name, n, out_dir, period=wall, overrides=set_ or (),
                           network_delay=network_delay,
                           network_delay_profile=network_delay_profile, deadline=deadline,
                           compare=not no_compare, quiet=output.quiet)
    except KeyboardInterrupt:
        output.document({"command": "realtime", "ok": False, "interrupted": True,
                         "exit_code": EXIT_INTERRUPTED})
        _interrupted()
    except PeerError as err:
        _error(str(err))
        output.document({"command": "realtime", "ok": False, "exit_code": EXIT_FAILED,
                         "error": error_document(err)})
        raise typer.Exit(EXIT_FAILED) from None
    except DelaycompError as err:
        _fail(err, output, "realtime")
    rep = res.report
    output.result(rep.text())
    for what, path in res.files.items():
        output.result(f"{what}: {path}")
    code = EXIT_FAILED if rep.errors else EXIT_OK
    output.document({"command": "realtime", "ok": code == 0, "exit_code": code,
                     "scenario": sc.name, "case": name, "report": rep.to_dict(),
                     "files": {k: str(v) for k, v in res.files.items()},
                     "process_exit_codes": res.exit_codes})
    if code:
        raise typer.Exit(code)


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except DelaycompError as err:  # a user error that escaped a command: still no traceback
        print(f"error: {err}", file=sys.stderr)
        sys.exit(EXIT_USAGE)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)


if __name__ == "__main__":
    main()
