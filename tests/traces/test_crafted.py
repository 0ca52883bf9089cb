"""Crafted trace and sweep files: every reader refuses them with exit 2 and a message naming
the file and the path inside it — no traceback, no hang, no read outside the file.

The corpus starts from real files (``configs/fig5_3.yaml`` run and ``configs/fig5_4.yaml``
swept, both ``--fast``, so the report's own row builders read them) and mutates one thing each
with h5py: wrong types, ranks and lengths, JSON nested too deeply, sizes the file does not
back, soft and external links, external and virtual storage, text that is not UTF-8.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from delaycomp.api import run_scenario, run_sweep
from delaycomp.cli import app
from delaycomp.errors import TraceError
from delaycomp.report import rows_of
from delaycomp.traces import inspect_traces, layout, read_sweep, read_traces

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
UTF8 = h5py.string_dtype("utf-8")
CASE = "cases/nominal"
SWEEP_CASE = "sweep/cases/nominal"

Mutation = Callable[[h5py.File, Path], None]


@pytest.fixture(scope="module")
def bases(tmp_path_factory, cache_dir) -> dict[str, Path]:
    """The real files the corpus mutates: a run's trace and a sweep file."""
    d = tmp_path_factory.mktemp("bases")
    _, trace, _ = run_scenario(CONFIGS / "fig5_3.yaml", fast=True, out_dir=d / "fig5_3",
                               plot=False, cache_dir=cache_dir)
    sweep = run_sweep(CONFIGS / "fig5_4.yaml", fast=True, workers=1, plot=False,
                      out_dir=d / "fig5_4", cache_dir=cache_dir).path
    return {"trace": Path(trace), "sweep": Path(sweep)}


# --------------------------------------------------------------------------------------------
# Mutations: name → (base, mutation); each breaks one thing
# --------------------------------------------------------------------------------------------

def _attr(path: str, name: str, value, dtype=None) -> Mutation:
    def m(f: h5py.File, _: Path) -> None:
        obj = f[path]
        if name in obj.attrs:
            del obj.attrs[name]
        if dtype is None:
            obj.attrs[name] = value
        else:
            obj.attrs.create(name, value, dtype=dtype)
    return m


def _replace(path: str, data=None, **kwargs) -> Mutation:
    """Dataset ``path`` replaced by ``data`` (or by ``create_dataset(**kwargs)``)."""
    def m(f: h5py.File, _: Path) -> None:
        attrs = {k: v for k, v in f[path].attrs.items()
                 if k not in ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME")}
        del f[path]
        ds = f.create_dataset(path, data=data, **kwargs)
        ds.attrs.update(attrs)
    return m


def _group_for(path: str) -> Mutation:
    def m(f: h5py.File, _: Path) -> None:
        del f[path]
        f.create_group(path)
    return m


def _link(path: str, make: Callable[[Path], object], *, list_case: str | None = None,
          delete: bool = False) -> Mutation:
    def m(f: h5py.File, base: Path) -> None:
        if delete:
            del f[path]
        f[path] = make(base)
        if list_case:
            f.attrs["case_order"] = f'["nominal", "{list_case}"]'
    return m


def _nested(depth: int) -> str:
    return "[" * depth + "]" * depth


def _external_y(f: h5py.File, base: Path) -> None:
    n = f[f"{CASE}/t"].shape[0]
    sentinel = base.parent / "sentinel.bin"
    sentinel.write_bytes(np.full(n, 123.0).tobytes())
    _replace(f"{CASE}/y", shape=(n,), dtype="<f8", external=[(str(sentinel), 0, 8 * n)])(f, base)


def _external_done(f: h5py.File, base: Path) -> None:
    sentinel = base.parent / "sentinel_done.bin"
    n = f["sweep/done"].shape[0]
    sentinel.write_bytes(b"\x01" * n)
    _replace("sweep/done", shape=(n,), dtype="u1", external=[(str(sentinel), 0, n)])(f, base)


def _virtual_y(f: h5py.File, base: Path) -> None:
    n = f[f"{CASE}/t"].shape[0]
    other = base.parent / "other.h5"
    with h5py.File(other, "w") as o:
        o["v"] = np.full(n, 7.0)
    lay = h5py.VirtualLayout(shape=(n,), dtype="f8")
    lay[:] = h5py.VirtualSource(str(other), "v", shape=(n,))
    del f[f"{CASE}/y"]
    f.create_virtual_dataset(f"{CASE}/y", lay)


def _unwritten(path: str, n: int, *, chunked: bool) -> Mutation:
    # declared, never written: reading it would allocate n × 8 bytes of fill values
    return _replace(path, shape=(n,), dtype="f8", chunks=(2**20,) if chunked else None)


def _one_chunk(path: str, n: int) -> Mutation:
    def m(f: h5py.File, base: Path) -> None:
        _replace(path, shape=(n,), dtype="f8", chunks=(2**16,), compression="gzip")(f, base)
        f[path][: 2**16] = 1.0
    return m


def _signal_order_and_t(n: int) -> Mutation:
    """Every signal and t as long as one huge unwritten t (a consistent-looking 16 GiB case)."""
    def m(f: h5py.File, base: Path) -> None:
        _unwritten(f"{CASE}/t", n, chunked=True)(f, base)
        f[CASE].attrs["signal_order"] = "[]"
    return m


def _lzf(path: str) -> Mutation:
    def m(f: h5py.File, base: Path) -> None:
        data = f[path][()]
        _replace(path, data=data, compression="lzf")(f, base)
    return m


def _bad_utf8_case_name(f: h5py.File, _: Path) -> None:
    f.move(CASE, b"cases/bad\xff")  # renamed with invalid UTF-8, read as a case not listed
    f.attrs["case_order"] = "[]"


def _hard_link_loop(f: h5py.File, _: Path) -> None:
    # a hard link back to the root inside a case: a loop (HDF5 visits each object once)
    f[f"{CASE}/loops"] = f["/"]


def _hard_link_alias(f: h5py.File, _: Path) -> None:
    f["cases/again"] = f[CASE]  # one case under two names
    f.attrs["case_order"] = '["nominal", "again"]'


def _many_attributes(path: str, n: int) -> Mutation:
    def m(f: h5py.File, _: Path) -> None:
        obj = f[path]
        for k in range(n):
            obj.attrs[f"a{k}"] = np.int8(0)
    return m


def _signal(path: str, make: Callable[[int], np.ndarray]) -> Mutation:
    """Signal ``path`` replaced by ``make(len(t))`` (its attributes kept)."""
    def m(f: h5py.File, base: Path) -> None:
        _replace(path, data=make(f[f"{CASE}/t"].shape[0]))(f, base)
    return m


def _ok_without_samples(f: h5py.File, base: Path) -> None:
    """A case that finished (status ok) recording its signals, with no sample of them."""
    for sig in [*json_list(f[CASE].attrs["signal_order"]), "t"]:
        _replace(f"{CASE}/{sig}", data=np.zeros(0))(f, base)


def json_list(text) -> list[str]:
    import json

    return json.loads(text)


TRACE: dict[str, Mutation] = {
    # types of root attributes
    "format_int": _attr("/", "format", np.int64(3)),
    "format_version_str": _attr("/", "format_version", "1"),
    "format_version_newer": _attr("/", "format_version", np.int64(99)),
    "format_version_array": _attr("/", "format_version", np.array([1, 1])),
    "scenario_int": _attr("/", "scenario", np.int64(5)),
    "scenario_array": _attr("/", "scenario", np.array([1.0, 2.0])),
    "scenario_missing": lambda f, _: f.attrs.__delitem__("scenario"),
    "seed_str": _attr("/", "seed", "zero"),
    "seed_float": _attr("/", "seed", 0.5),
    "case_order_int": _attr("/", "case_order", np.int64(1)),
    "case_order_numbers": _attr("/", "case_order", "[1]"),
    "case_order_object": _attr("/", "case_order", '{"nominal": 1}'),
    "case_order_unknown_case": _attr("/", "case_order", '["nominal", "ghost"]'),
    "case_order_twice": _attr("/", "case_order", '["nominal", "nominal"]'),
    "figure_json_list": _attr("/", "figure_json", "[1]"),
    "figure_json_not_json": _attr("/", "figure_json", "{kind: nyquist"),
    "figure_title_int": _attr("/", "figure_json", '{"kind": "nyquist", "title": 7}'),
    "figure_kind_list": _attr("/", "figure_json", '{"kind": ["nyquist"]}'),
    "figure_colors_list": _attr("/", "figure_json", '{"kind": "nyquist", "colors": ["red"]}'),
    "figure_labels_numbers": _attr("/", "figure_json",
                                   '{"kind": "nyquist", "labels": {"nominal": 1}}'),
    "figure_signals_numbers": _attr("/", "figure_json", '{"kind": "time", "signals": [1, 2]}'),
    "dependency_versions_list": _attr("/", "dependency_versions", '["numpy"]'),
    "dependency_versions_number": _attr("/", "dependency_versions", '{"numpy": 2}'),
    "command_line_object": _attr("/", "command_line", "{}"),
    "overrides_numbers": _attr("/", "overrides_json", "[1, 2]"),
    "fast_str": _attr("/", "fast", "yes"),
    "git_dirty_int": _attr("/", "git_dirty", np.int64(1)),
    "created_utc_float": _attr("/", "created_utc", 1.5),
    # types of case attributes
    "status_int": _attr(CASE, "status", np.int64(0)),
    "status_unknown": _attr(CASE, "status", "exploded"),
    "diverged_at_str": _attr(CASE, "diverged_at", "soon"),
    "diverged_at_rank": _attr(CASE, "diverged_at", np.zeros((2, 2))),
    "divergence_bound_bool": _attr(CASE, "divergence_bound", np.bool_(True)),
    "metrics_json_list": _attr(CASE, "metrics_json", "[1]"),
    "metrics_json_text_value": _attr(CASE, "metrics_json", '{"iae": "small"}'),
    "warnings_object": _attr(CASE, "warnings", '{"a": 1}'),
    "warnings_numbers": _attr(CASE, "warnings", "[1]"),
    "timing_json_list": _attr(CASE, "timing_json", "[]"),
    "attrs_json_list": _attr(CASE, "attrs_json", "[]"),
    "attrs_json_loop_number": _attr(CASE, "attrs_json", '{"analysed_loop": 3}'),
    "attrs_json_design_list": _attr(CASE, "attrs_json", '{"design": [1]}'),
    # every run records its plant's coefficients (the report's DC ratios and eq. 5-1 rows)
    "design_plant_text": _attr(CASE, "attrs_json", '{"design": {"plant": {"num": "x", '
                               '"den": [1, 2]}}}'),
    "design_plant_missing_den": _attr(CASE, "attrs_json", '{"design": {"plant": {"num": [1]}}}'),
    "design_plant_den_zero": _attr(CASE, "attrs_json", '{"design": {"plant": {"num": [1], '
                                   '"den": [0, 0]}}}'),
    "signal_order_numbers": _attr(CASE, "signal_order", "[1]"),
    "signal_order_reserved": _attr(CASE, "signal_order", '["metrics"]'),
    "signal_order_missing_signal": _attr(CASE, "signal_order", '["y", "ghost"]'),
    # review 14 finding 12: a signal name is a path inside its case (one dataset, one name)
    "signal_order_dot": _attr(CASE, "signal_order", '["./y"]'),
    "signal_order_other_case": _attr(CASE, "signal_order", '["//cases/nominal/u"]'),
    "signal_order_trailing_slash": _attr(CASE, "signal_order", '["y/"]'),
    "signal_order_dotdot": _attr(CASE, "signal_order", '["../nominal/y"]'),
    "metrics_json_boolean": _attr(CASE, "metrics_json", '{"iae": true}'),
    "unstable_poles_fraction": _attr(f"{CASE}/margins", "unstable_poles", 1.5),
    "unstable_poles_negative": _attr(f"{CASE}/margins", "unstable_poles", np.int64(-1)),
    "y_boolean": _signal(f"{CASE}/y", lambda n: np.zeros(n, bool)),
    "y_integer": _signal(f"{CASE}/y", lambda n: np.zeros(n, np.int64)),
    "y_enum": lambda f, base: _replace(f"{CASE}/y", data=np.zeros(f[f"{CASE}/t"].shape[0], "i1"),
                                       dtype=h5py.enum_dtype({"lo": 0, "hi": 1},
                                                             basetype="i1"))(f, base),
    "y_float16": _signal(f"{CASE}/y", lambda n: np.zeros(n, np.float16)),
    "status_ok_no_samples": _ok_without_samples,
    "reason_int": _attr(CASE, "reason", np.int64(4)),
    "units_int": _attr(f"{CASE}/y", "units", np.int64(1)),
    "margins_stable_str": _attr(f"{CASE}/margins", "stable", "yes"),
    "margins_gm_text": _attr(f"{CASE}/margins", "gm_db", "big"),
    "margins_gm_array": _attr(f"{CASE}/margins", "gm_db", np.zeros(3)),
    # values the layout pins: a time vector, a frequency grid, a design's coefficients
    "t_nan": lambda f, _: f[f"{CASE}/t"].__setitem__(5, np.nan),
    "t_decreasing": lambda f, _: f[f"{CASE}/t"].__setitem__(slice(None),
                                                            -f[f"{CASE}/t"][()]),
    "omega_negative": lambda f, _: f[f"{CASE}/frequency/omega"].__setitem__(0, -1.0),
    # shapes and lengths
    "t_2d": _replace(f"{CASE}/t", data=np.zeros((3001, 2))),
    "y_shorter_than_t": _replace(f"{CASE}/y", data=np.zeros(10)),
    "y_2d": _replace(f"{CASE}/y", data=np.zeros((3001, 2))),
    "y_text": _replace(f"{CASE}/y", data=np.array(["a"] * 3001, dtype=object), dtype=UTF8),
    "y_compound": _replace(f"{CASE}/y", data=np.zeros(3001, dtype=[("a", "f8"), ("b", "i4")])),
    "y_complex": _replace(f"{CASE}/y", data=np.zeros(3001, dtype=complex)),
    "t_text": _replace(f"{CASE}/t", data=np.array(["a"] * 3, dtype=object), dtype=UTF8),
    "omega_2d": _replace(f"{CASE}/frequency/omega", data=np.zeros((4000, 2))),
    "L_re_shorter_than_omega": _replace(f"{CASE}/frequency/L_re", data=np.zeros(7)),
    "phase_crossings_3_columns": _replace(f"{CASE}/margins/phase_crossings",
                                          data=np.zeros((1, 3))),
    "phase_crossings_1d": _replace(f"{CASE}/margins/phase_crossings", data=np.zeros(2)),
    "gm_as_dataset": lambda f, _: f[f"{CASE}/margins"].create_dataset("gm_db",
                                                                     data=np.zeros(4)),
    "cases_is_dataset": _replace("cases", data=np.zeros(3)),
    "case_is_dataset": _replace(CASE, data=np.zeros(3)),
    "t_is_group": _group_for(f"{CASE}/t"),
    "y_is_group": _group_for(f"{CASE}/y"),
    "margins_is_dataset": _replace(f"{CASE}/margins", data=np.zeros(3)),
    "hard_link_loop": _hard_link_loop,
    "hard_link_alias": _hard_link_alias,
    # nesting
    "figure_json_deep": _attr("/", "figure_json", _nested(100_000)),
    "metrics_json_deep": _attr(CASE, "metrics_json", '{"a": ' + _nested(5000) + "}"),
    "case_order_deep": _attr("/", "case_order", _nested(layout.MAX_JSON_DEPTH + 1)),
    "attrs_json_deep_objects": _attr(CASE, "attrs_json",
                                     '{"a": ' * 3000 + "1" + "}" * 3000),
    # sizes
    "y_16GiB_unwritten_chunked": _unwritten(f"{CASE}/y", 2**31, chunked=True),
    "y_16GiB_unwritten_contiguous": _unwritten(f"{CASE}/y", 2**31, chunked=False),
    "t_16GiB_unwritten": _signal_order_and_t(2**31),
    "y_16GiB_one_chunk_written": _one_chunk(f"{CASE}/y", 2**31),
    "figure_title_200k": _attr("/", "figure_json", '{"kind": "nyquist", "title": "'
                               + "x" * 200_000 + '"}'),
    "figure_labels_long": _attr("/", "figure_json", '{"kind": "nyquist", "labels": '
                                '{"nominal": "' + "y" * 5000 + '"}}'),
    "figure_many_signals": _attr("/", "figure_json", '{"kind": "time", "signals": ['
                                 + ", ".join(['"y"'] * 5000) + "]}"),
    "scenario_long": _attr("/", "scenario", "s" * 5000),
    # review 14 finding 11: attributes are counted before any is read
    "case_attributes_over_cap": _many_attributes(CASE, layout.MAX_ATTRIBUTES + 1),
    "signal_attributes_over_cap": _many_attributes(f"{CASE}/u", layout.MAX_ATTRIBUTES + 1),
    # links
    "soft_link_loop": _link("cases/loop", lambda _: h5py.SoftLink("/cases/loop"),
                            list_case="loop"),
    "soft_link_to_case": _link("cases/alias", lambda _: h5py.SoftLink(f"/{CASE}"),
                               list_case="alias"),
    "soft_link_dangling": _link(f"{CASE}/extra", lambda _: h5py.SoftLink("/nowhere")),
    "soft_link_as_signal": _link(f"{CASE}/y", lambda _: h5py.SoftLink(f"/{CASE}/u"),
                                 delete=True),
    "external_link_to_trace": _link("cases/other",
                                    lambda b: h5py.ExternalLink(str(b), f"/{CASE}"),
                                    list_case="other"),
    "external_link_to_passwd": _link(f"{CASE}/d", lambda _: h5py.ExternalLink("/etc/passwd",
                                                                             "/x"),
                                     delete=True),
    # storage
    "external_storage_signal": _external_y,
    "virtual_signal": _virtual_y,
    "lzf_filter": _lzf(f"{CASE}/u"),
    "named_datatype": lambda f, _: f.__setitem__("cases/dtype", np.dtype("f8")),
    # encodings
    "scenario_not_utf8": _attr("/", "scenario", b"fig5_3\xff\xfe", dtype=UTF8),
    "scenario_bytes_not_utf8": _attr("/", "scenario", np.bytes_(b"fig\xff")),
    "status_not_utf8": _attr(CASE, "status", b"ok\xff", dtype=UTF8),
    "units_not_utf8": _attr(f"{CASE}/y", "units", b"m\xc3", dtype=UTF8),
    "figure_json_lone_surrogate": _attr("/", "figure_json",
                                        '{"kind": "nyquist", "title": "\\ud800"}'),
    "warnings_not_utf8": _attr(CASE, "warnings", b'["\xff"]', dtype=UTF8),
    "case_name_not_utf8": _bad_utf8_case_name,
}

SWEEP: dict[str, Mutation] = {
    "sweep_n_str": _attr("sweep", "n", "100"),
    "sweep_n_negative": _attr("sweep", "n", np.int64(-1)),
    "sweep_kind_unknown": _attr("sweep", "kind", "chaos"),
    "sweep_parameter_order_numbers": _attr("sweep", "parameter_order", "[1]"),
    "sweep_case_order_deep": _attr("sweep", "case_order", _nested(100_000)),
    "sweep_definition_list": _attr("sweep", "definition_json", "[]"),
    "sweep_complete_str": _attr("sweep", "complete", "yes"),
    "sweep_done_short": _replace("sweep/done", data=np.zeros(3, bool)),
    "sweep_status_numbers": _replace(f"{SWEEP_CASE}/status", data=np.zeros(4)),
    "sweep_status_not_utf8": lambda f, _: f[f"{SWEEP_CASE}/status"].__setitem__(
        0, b"ok\xff"),
    "sweep_gm_2d": _replace(f"{SWEEP_CASE}/margins/gm_db", data=np.zeros((3, 3))),
    "sweep_L_re_wrong_width": _replace(f"{SWEEP_CASE}/L_re", data=np.zeros((2, 5))),
    "sweep_stored_index_out_of_range": _replace(f"{SWEEP_CASE}/stored_index",
                                                data=np.array([10**9], dtype=np.int64)),
    "sweep_plant_num_16GiB_unwritten": _replace(f"{SWEEP_CASE}/plant_num", shape=(2**31, 2),
                                                dtype="f8", chunks=(2**16, 2)),
    "sweep_soft_link": _link("sweep/cases/alias", lambda _: h5py.SoftLink(f"/{SWEEP_CASE}")),
    "sweep_external_storage": _external_done,
    # review 14 finding 12: statuses the writer uses, sample numbers once each, complete = done
    "sweep_status_unknown": lambda f, _: f[f"{SWEEP_CASE}/status"].__setitem__(0, "exploded"),
    "sweep_status_empty_when_done": lambda f, _: f[f"{SWEEP_CASE}/status"].__setitem__(0, ""),
    "sweep_index_duplicate": lambda f, _: f["sweep/index"].__setitem__(1, 0),
    "sweep_sample_duplicate": lambda f, _: f["sweep/sample"].__setitem__(1, 0),
    "sweep_stored_index_duplicate": _replace(f"{SWEEP_CASE}/stored_index",
                                             data=np.array([0, 0], dtype=np.int64)),
    "sweep_complete_none_done": lambda f, _: f["sweep/done"].__setitem__(slice(None), False),
    "sweep_attributes_over_cap": _many_attributes("sweep", layout.MAX_ATTRIBUTES + 1),
}

# figure options of the wrong type: read_traces gives the data (the options are the figure's),
# every command refuses the file (plot before drawing, inspect and report after reading)
FIGURE_OPTIONS: dict[str, Mutation] = {
    "figure_xlim_text": _attr("/", "figure_json", '{"kind": "nyquist", "xlim": "wide"}'),
    "figure_view_radius_negative": _attr("/", "figure_json",
                                         '{"kind": "nyquist", "view_radius": -1}'),
    "figure_marks_list": _attr("/", "figure_json", '{"kind": "bode", "marks": [1]}'),
    "figure_kind_unknown": _attr("/", "figure_json", '{"kind": "pie"}'),
}

# a figure kind of the other sort of file (review 14 finding 12): the data reads, and every
# command refuses the file — plot could not draw it, inspect and report said nothing
KIND_MISMATCH: dict[str, tuple[str, Mutation]] = {
    "trace_with_a_sweep_kind": ("trace", _attr("/", "figure_json", '{"kind": "sweep_time"}')),
    "sweep_with_a_run_kind": ("sweep", _attr("/", "figure_json", '{"kind": "time"}')),
}


def _craft(tmp_path: Path, base: Path, name: str, mutation: Mutation) -> Path:
    folder = tmp_path / name
    folder.mkdir()
    path = folder / base.name
    shutil.copyfile(base, path)
    with h5py.File(path, "a") as f:
        mutation(f, path)
    return path


def _refused(result, path: Path) -> None:
    out = result.output
    assert result.exit_code == 2, (result.exit_code, out[-2000:], result.exception)
    assert isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in out
    assert str(path) in out, out[-500:]


def _commands(path: Path, tmp_path: Path) -> dict[str, list[str]]:
    return {"inspect": ["inspect", str(path)],
            "plot": ["plot", str(path), "--out", str(tmp_path / "figures")],
            "report": ["report", str(path), "--out", str(tmp_path / "report")]}


def test_the_corpus_covers_every_category_and_is_large():
    names = [*TRACE, *SWEEP]
    assert len(names) >= 60
    for word in ("str", "array", "2d", "short", "deep", "16GiB", "soft_link", "external_link",
                 "external_storage", "virtual", "not_utf8", "lone_surrogate", "title_200k"):
        assert any(word in n for n in names), word


@pytest.mark.parametrize("name", list(TRACE))
def test_a_crafted_trace_is_refused_by_every_reader(bases, tmp_path, name):
    path = _craft(tmp_path, bases["trace"], name, TRACE[name])
    with pytest.raises(TraceError, match=r"^" + _esc(path)):
        read_traces(path)
    runner = CliRunner()
    for cmd in _commands(path, tmp_path).values():
        _refused(runner.invoke(app, cmd), path)
    assert not (tmp_path / "figures").exists() or not any((tmp_path / "figures").iterdir())


@pytest.mark.parametrize("name", list(TRACE)[::7])
def test_compare_and_inspect_json_refuse_a_crafted_trace(bases, tmp_path, name):
    path = _craft(tmp_path, bases["trace"], name, TRACE[name])
    runner = CliRunner()
    for cmd in (["compare", str(path), str(bases["trace"]), "--out", str(tmp_path / "cmp")],
                ["compare", str(bases["trace"]), str(path), "--out", str(tmp_path / "cmp")],
                ["inspect", "--json", str(path)]):
        result = runner.invoke(app, cmd)
        assert result.exit_code == 2, (cmd, result.output[-1000:], result.exception)
        assert isinstance(result.exception, SystemExit)
        assert "Traceback" not in result.output
        assert str(path) in result.output


@pytest.mark.parametrize("name", list(SWEEP))
def test_a_crafted_sweep_file_is_refused_by_every_reader(bases, tmp_path, name):
    path = _craft(tmp_path, bases["sweep"], name, SWEEP[name])
    with pytest.raises(TraceError, match=r"^" + _esc(path)):
        read_sweep(path)
    runner = CliRunner()
    for cmd in _commands(path, tmp_path).values():
        _refused(runner.invoke(app, cmd), path)


@pytest.mark.parametrize("name", list(FIGURE_OPTIONS))
def test_figure_options_of_the_wrong_type_are_refused_by_every_command(bases, tmp_path, name):
    path = _craft(tmp_path, bases["trace"], name, FIGURE_OPTIONS[name])
    assert read_traces(path).cases  # the data reads: the options are the figure's to check
    runner = CliRunner()
    commands = {**_commands(path, tmp_path),
                "compare": ["compare", str(bases["trace"]), str(path), "--out",
                            str(tmp_path / "cmp")]}
    for what, cmd in commands.items():
        result = runner.invoke(app, cmd)
        _refused(result, path)
        assert "figure_json" in result.output, what
    assert not (tmp_path / "report").exists()  # refused before anything was written
    assert not (tmp_path / "cmp").exists()


@pytest.mark.parametrize("name", list(KIND_MISMATCH))
def test_a_figure_kind_of_the_other_sort_of_file_is_refused_by_every_command(bases, tmp_path,
                                                                             name):
    which, mutation = KIND_MISMATCH[name]
    path = _craft(tmp_path, bases[which], name, mutation)
    assert read_traces(path).cases
    runner = CliRunner()
    commands = {**_commands(path, tmp_path),
                "compare": ["compare", str(path), str(path), "--out", str(tmp_path / "cmp")]}
    for what, cmd in commands.items():
        result = runner.invoke(app, cmd)
        _refused(result, path)
        if what != "plot":  # plot says it in its own words (no sweep group, …)
            assert "/@figure_json: kind" in result.output, (what, result.output)
    assert not (tmp_path / "report").exists()
    assert not (tmp_path / "cmp").exists()


def test_design_values_the_rows_cannot_use_are_a_trace_error(bases):
    # below the pinned layout (which covers the plant's coefficients) the values are the
    # writer's: a row builder that cannot use one says so as a TraceError, not a traceback
    tf = read_traces(bases["trace"])
    c = next(iter(tf.cases.values()))
    c.attrs = {**c.attrs, "design": {**c.attrs["design"],
                                     "plant": {"num": [[1.0]], "den": [1.0, 2.0]}}}
    with pytest.raises(TraceError, match="rows cannot use"):
        rows_of(tf)


def test_the_real_files_pass(bases, tmp_path):
    runner = CliRunner()
    for path in bases.values():
        for what, cmd in _commands(path, tmp_path).items():
            result = runner.invoke(app, cmd)
            assert result.exit_code == 0, (what, result.output)


def test_messages_name_the_path_inside_the_file(bases, tmp_path):
    cases = {"status_int": f"{path_of(CASE)}@status", "y_shorter_than_t": f"{path_of(CASE)}/y",
             "soft_link_loop": "/cases/loop", "external_storage_signal": f"{path_of(CASE)}/y",
             "figure_json_deep": "/@figure_json", "scenario_not_utf8": "/@scenario",
             "y_16GiB_unwritten_chunked": f"{path_of(CASE)}/y"}
    for name, where in cases.items():
        path = _craft(tmp_path, bases["trace"], name, TRACE[name])
        with pytest.raises(TraceError) as err:
            read_traces(path)
        assert f"{path}: {where}" in str(err.value), str(err.value)


def test_external_storage_is_never_read(bases, tmp_path, monkeypatch):
    path = _craft(tmp_path, bases["trace"], "external", _external_y)
    with h5py.File(path, "r") as f:  # h5py itself would read the sentinel's bytes
        assert np.all(f[f"{CASE}/y"][()] == 123.0)
    read = []
    real = h5py.Dataset.__getitem__
    monkeypatch.setattr(h5py.Dataset, "__getitem__",
                        lambda self, key: read.append(self.name) or real(self, key))
    with pytest.raises(TraceError, match="external raw storage"):
        inspect_traces(path)
    assert f"/{CASE}/y" not in read


def test_a_huge_unwritten_dataset_is_refused_before_reading(bases, tmp_path, monkeypatch):
    path = _craft(tmp_path, bases["trace"], "huge", _signal_order_and_t(2**31))
    real = h5py.Dataset.__getitem__

    def guarded(self, key):
        assert self.size * self.dtype.itemsize < 2**30, f"{self.name} read"
        return real(self, key)

    monkeypatch.setattr(h5py.Dataset, "__getitem__", guarded)
    with pytest.raises(TraceError, match="not backed by the file"):
        read_traces(path)


def test_json_depth_is_checked_without_recursion():
    assert layout.parse_json(_nested(layout.MAX_JSON_DEPTH), "x") is not None
    with pytest.raises(TraceError, match="nested more than"):
        layout.parse_json(_nested(layout.MAX_JSON_DEPTH + 1), "x")
    # brackets inside strings are text, not nesting
    assert layout.parse_json('["' + "[" * 1000 + '"]', "x") == ["[" * 1000]


def path_of(p: str) -> str:
    return f"/{p}"


def _esc(path: Path) -> str:
    import re

    return re.escape(str(path))


# --------------------------------------------------------------------------------------------
# Corrupted files (review 14 finding 8): bytes overwritten where HDF5 keeps its structure
# --------------------------------------------------------------------------------------------

def _at_signature(signature: bytes, offset: int) -> Callable[[bytes, Path], int]:
    """The byte ``offset`` past the first ``signature`` (an HDF5 structure's magic bytes)."""
    return lambda data, _: data.index(signature) + offset


def _before_text(text: bytes, offset: int) -> Callable[[bytes, Path], int]:
    """``offset`` bytes before the first ``text`` (an attribute's name in its message)."""
    return lambda data, _: data.index(text) - offset


def _object_header(path: str) -> Callable[[bytes, Path], int]:
    def at(_: bytes, file: Path) -> int:
        from h5py import h5o

        with h5py.File(file, "r") as f:
            return h5o.get_info(f[path].id).addr
    return at


# each overwrites 4 bytes (XOR 0xA5) at a place found in the file, so the corruption is the
# same whatever the run's numbers; each made h5py raise RuntimeError before the fix (measured
# on a fig5_3 --fast trace: "Link visitation failed", "Error iterating over attributes", …)
CORRUPTIONS: dict[str, Callable[[bytes, Path], int]] = {
    "local_heap_version": _at_signature(b"HEAP", 4),
    "local_heap_free_list": _at_signature(b"HEAP", 16),
    "btree_node_type": _at_signature(b"TREE", 4),
    "btree_address": _at_signature(b"TREE", 16),
    "symbol_table_node_version": _at_signature(b"SNOD", 4),
    "symbol_table_entry": _at_signature(b"SNOD", 24),
    "attribute_message_of_case": _before_text(b"metrics_json", 8),
    "attribute_message_of_root": _before_text(b"case_order", 4),
    "case_object_header": _object_header(CASE),
    "signal_object_header": _object_header(f"{CASE}/y"),
}


def _h5py_walk(path: Path) -> None:
    """Every link, object and attribute name of the file, through h5py alone."""
    with h5py.File(path, "r") as f:
        names = [f]
        f.visit(lambda name: names.append(f[name]) and None)
        for obj in names:
            list(obj.attrs)


@pytest.mark.parametrize("name", list(CORRUPTIONS))
def test_a_corrupted_file_is_refused_by_every_reader(bases, tmp_path, name):
    data = bytearray(bases["trace"].read_bytes())
    pos = CORRUPTIONS[name](bytes(data), bases["trace"])
    for k in range(4):
        data[pos + k] ^= 0xA5
    path = tmp_path / "traces.h5"
    path.write_bytes(bytes(data))
    with pytest.raises(RuntimeError):  # h5py's own error: the corruption is real
        _h5py_walk(path)
    with pytest.raises(TraceError, match=r"^" + _esc(path) + r": /.*corrupted HDF5 file"):
        read_traces(path)
    runner = CliRunner()
    for cmd in _commands(path, tmp_path).values():
        _refused(runner.invoke(app, cmd), path)


def test_attributes_are_counted_before_they_are_read(bases, tmp_path):
    """Review 14 finding 11: 20 000 attributes took read_traces 4.7 s (HDF5 reads them in
    quadratic time); over the cap the file is refused before any is read."""
    import time

    n = 4 * layout.MAX_ATTRIBUTES
    path = _craft(tmp_path, bases["trace"], "attrs", _many_attributes(CASE, n))
    with h5py.File(path, "r") as f:
        held = len(f[CASE].attrs)  # the writer's 11 and the n added
    t0 = time.perf_counter()
    with pytest.raises(TraceError, match=f"/{CASE}: {held} attributes, more than "
                                         f"{layout.MAX_ATTRIBUTES}"):
        read_traces(path)
    assert time.perf_counter() - t0 < 1.0


def test_non_finite_responses_read_as_stored_without_a_warning(bases, tmp_path):
    """Review 14 finding 13: ``L_re + 1j * L_im`` turned an infinite L_im into NaN + inf·j
    with a RuntimeWarning (0·inf); responses may hold NaN and ±inf (docs/traces.md), read
    part by part, and every command takes them (warnings are errors in the suite)."""
    def m(f: h5py.File, _: Path) -> None:
        g = f[f"{CASE}/frequency"]
        g["L_re"][3], g["L_im"][3] = 2.0, np.inf
        g["L_re"][4], g["L_im"][4] = np.nan, -np.inf

    path = _craft(tmp_path, bases["trace"], "inf_L", m)
    L = read_traces(path).cases["nominal"].frequency["L"]
    assert (L[3].real, L[3].imag) == (2.0, np.inf)
    assert np.isnan(L[4].real)
    assert L[4].imag == -np.inf
    runner = CliRunner()
    for what, cmd in _commands(path, tmp_path).items():
        result = runner.invoke(app, cmd)
        assert result.exit_code == 0, (what, result.output[-1000:], result.exception)
