"""Checks of a trace or sweep file against its pinned layout, before anything in it is used.

Every reader (:func:`~delaycomp.traces.read_traces`, :func:`~delaycomp.traces.read_sweep`,
``delaycomp inspect``/``plot``/``report``/``compare``) opens files through :func:`open_checked`
and reads through a :class:`Checker`, so a crafted file is refused with a
:class:`~delaycomp.errors.TraceError` naming the file and the path inside it — never a
traceback, a hang or an allocation the file does not back. What is checked (docs/traces.md,
"What readers check"):

* **links** — only hard links inside the file, one per object (no aliases, no loops); a soft
  or external link (and a named datatype) is refused without being followed; at most
  :data:`MAX_LINKS` links, and at most :data:`MAX_ATTRIBUTES` attributes an object (counted
  before any is read);
* **storage** — no external raw storage, no virtual datasets, only the gzip, shuffle and
  fletcher32 filters;
* **types and ranks** — datasets are numeric, boolean or string arrays; each attribute and
  dataset a reader uses has the type, rank and length relations of the layout (signals as long
  as ``t``, ``L_re`` as long as ``omega``, …);
* **sizes** — an array is read only when the bytes it declares are backed by the file: at most
  :data:`MAX_FILL_BYTES` of never-written (fill) values, or :data:`MAX_INFLATE` times the
  bytes it stores (gzip's own limit is ≈ 1032:1);
* **text** — strings are strict UTF-8; JSON attributes at most :data:`MAX_JSON_CHARS` long and
  :data:`MAX_JSON_DEPTH` deep (checked before parsing); names and labels at most
  :data:`MAX_LABEL_CHARS` characters;
* **corruption** — an error of HDF5 itself while the checker visits links, objects or
  attributes or reads an array (a damaged file: ``RuntimeError``, ``OSError``) is refused as
  a corrupted file.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import TraceError

if TYPE_CHECKING:
    import h5py

__all__ = [
    "MAX_ATTRIBUTES",
    "MAX_FILL_BYTES",
    "MAX_INFLATE",
    "MAX_JSON_CHARS",
    "MAX_JSON_DEPTH",
    "MAX_LABEL_CHARS",
    "MAX_LINKS",
    "Checker",
    "open_checked",
    "parse_json",
]
# the JSON checks below (list_of_str, names_list, object_, numbers, versions, small_texts)
# are used as ``Checker.json(..., check=layout.<check>)``

#: Most links (groups, datasets) a file may hold; the writers' files hold hundreds.
MAX_LINKS = 200_000
#: Most attributes one object may hold; the writers' objects hold at most a few dozen (19 on
#: the root, 11 on a case, 16 on a sweep group). HDF5 reads an object's attributes in time
#: quadratic in their number (20 000 take 4.7 s), so the count is checked before any is read.
MAX_ATTRIBUTES = 1000
#: Most bytes of never-written (fill-value) array a reader materialises.
MAX_FILL_BYTES = 64 * 2**20
#: Most bytes an array may declare per byte it stores (gzip inflates at most ≈ 1032 : 1).
MAX_INFLATE = 1100
#: Longest JSON attribute, characters.
MAX_JSON_CHARS = 64 * 2**20
#: Deepest nesting of a JSON attribute (the writers nest a handful of levels).
MAX_JSON_DEPTH = 64
#: Longest case, signal or loop name, figure title or label, characters.
MAX_LABEL_CHARS = 1000

# HDF5 filter ids the writers use: deflate (gzip), shuffle, fletcher32.
_FILTERS = {1: "gzip", 2: "shuffle", 3: "fletcher32"}
_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)
_BRACKETS = re.compile(r"[\[\]{}]")
_MISSING: Any = object()
# what h5py raises on a damaged file: RuntimeError from its low-level visits and attribute
# iteration ("Link visitation failed", "addr overflow"), OSError from reads
_HDF5_ERRORS = (RuntimeError, OSError, KeyError, ValueError, TypeError)


@contextlib.contextmanager
def _corruption(where: str) -> Iterator[None]:
    """An error of HDF5 itself inside the block → :class:`TraceError` ``<where>: corrupted``."""
    try:
        yield
    except TraceError:
        raise
    except _HDF5_ERRORS as err:
        raise TraceError(f"{where}: corrupted HDF5 file (the HDF5 library failed: "
                         f"{type(err).__name__}: {str(err)[:200]})") from None


def _check_text(s: str, where: str) -> str:
    try:
        s.encode("utf-8")
    except UnicodeEncodeError:
        raise TraceError(f"{where}: text is not valid UTF-8") from None
    return s


def parse_json(text: str, where: str) -> Any:
    """``json.loads(text)`` within :data:`MAX_JSON_CHARS` and :data:`MAX_JSON_DEPTH` (checked
    by scanning the brackets outside strings first, so no recursion limit is ever reached).

    Raises
    ------
    TraceError
        Too long, too deep or not JSON; the message starts with ``where``.
    """
    if len(text) > MAX_JSON_CHARS:
        raise TraceError(f"{where}: JSON text of {len(text)} characters, more than "
                         f"{MAX_JSON_CHARS}")
    depth = deepest = 0
    for b in _BRACKETS.findall(_JSON_STRING.sub("", text)):
        depth += 1 if b in "[{" else -1
        if depth > deepest:
            deepest = depth
            if deepest > MAX_JSON_DEPTH:
                raise TraceError(f"{where}: JSON nested more than {MAX_JSON_DEPTH} levels deep")
    try:
        value = json.loads(text)
        # a lone surrogate escape ("\\ud800") parses to text no UTF-8 writer can write
        json.dumps(value, ensure_ascii=False).encode("utf-8")
    except UnicodeEncodeError:
        raise TraceError(f"{where}: JSON text holds a string that is not valid UTF-8 "
                         "(a lone surrogate escape)") from None
    except (ValueError, RecursionError) as err:
        raise TraceError(f"{where}: not JSON: {str(err)[:200]}") from None
    return value


def _plain(v: Any, where: str) -> Any:
    """An HDF5 attribute value as plain Python, strings strictly UTF-8."""
    if isinstance(v, bytes):
        try:
            return v.decode("utf-8")
        except UnicodeDecodeError:
            raise TraceError(f"{where}: text is not valid UTF-8") from None
    if isinstance(v, str):
        return _check_text(v, where)
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray) and v.dtype.kind in "OSU":
        for x in v.flat:
            _plain(x, where)
    return v


class Checker:
    """Typed access to one open file: every getter checks what it returns against the layout
    and raises :class:`TraceError` naming the file and the path (``/cases/a@status``).

    Parameters
    ----------
    path : Path
        The file (for messages).
    """

    def __init__(self, path: Path):
        self.path = path
        self._all: dict[str, dict[str, Any]] = {}  # object path → its attributes, read

    # -- messages ------------------------------------------------------------------------

    def where(self, obj: Any, attr: str | None = None) -> str:
        """``<file>: <object path>[@attr]``."""
        name = getattr(obj, "name", None) or "/"
        return f"{self.path}: {name}" + (f"@{attr}" if attr is not None else "")

    def fail(self, obj: Any, attr: str | None, message: str) -> TraceError:
        """The error to raise: ``<file>: <path>: <message>``."""
        return TraceError(f"{self.where(obj, attr)}: {message}")

    # -- structure -------------------------------------------------------------------------

    def group(self, parent: h5py.Group, name: str, *, required: bool = True) -> Any:
        """Sub-group ``name`` of ``parent`` (None when absent and not ``required``)."""
        import h5py

        return self._member(parent, name, h5py.Group, "group", required)

    def dataset(self, parent: h5py.Group, name: str, *, required: bool = True) -> Any:
        """Dataset ``name`` of ``parent`` (None when absent and not ``required``)."""
        import h5py

        return self._member(parent, name, h5py.Dataset, "dataset", required)

    def _member(self, parent: h5py.Group, name: str, cls: type, what: str,
                required: bool) -> Any:
        with _corruption(self.where(parent)):
            obj = parent.get(name)
        if obj is None:
            if required:
                raise self.fail(parent, None, f"no {what} {name!r}")
            return None
        if not isinstance(obj, cls):
            raise self.fail(obj, None, f"expected a {what}, found {_kind(obj)}")
        return obj

    # -- attributes ------------------------------------------------------------------------

    def attrs(self, obj: Any) -> dict[str, Any]:
        """Every attribute of ``obj`` as plain values (strings checked as UTF-8); read once
        (every object has one name: the file was checked), later getters use them."""
        key = obj.name
        if key not in self._all:
            out = {}
            with _corruption(self.where(obj)):
                from h5py import h5o

                n_attrs = h5o.get_info(obj.id).num_attrs
                if n_attrs > MAX_ATTRIBUTES:
                    raise self.fail(obj, None, f"{n_attrs} attributes, more than "
                                               f"{MAX_ATTRIBUTES}")
                names = list(obj.attrs)
            for k in names:
                _check_text(k, self.where(obj))
                out[k] = self._attr(obj, k)
            self._all[key] = out
        return dict(self._all[key])

    def _attr(self, obj: Any, name: str) -> Any:
        try:
            v = obj.attrs[name]
        except (OSError, TypeError, ValueError, RuntimeError, KeyError) as err:
            raise self.fail(obj, name, f"unreadable attribute: {err}") from None
        return _plain(v, self.where(obj, name))

    def _get(self, obj: Any, name: str, default: Any) -> Any:
        known = self._all.get(obj.name)
        if known is None:
            with _corruption(self.where(obj, name)):
                present = name in obj.attrs
        else:
            present = name in known
        if not present:
            if default is _MISSING:
                raise self.fail(obj, name, "missing")
            return default, True
        return (known[name] if known is not None else self._attr(obj, name)), False

    def text(self, obj: Any, name: str, default: Any = _MISSING, *,
             max_chars: int | None = None) -> Any:
        """A string attribute (``default`` when absent)."""
        v, absent = self._get(obj, name, default)
        if absent:
            return v
        if not isinstance(v, str):
            raise self.fail(obj, name, f"expected a string, found {_describe(v)}")
        if max_chars is not None and len(v) > max_chars:
            raise self.fail(obj, name, f"string of {len(v)} characters, more than {max_chars}")
        return v

    def number(self, obj: Any, name: str, default: Any = _MISSING) -> Any:
        """A real-number attribute as float (``default`` when absent); NaN and ±inf allowed."""
        v, absent = self._get(obj, name, default)
        if absent:
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.fail(obj, name, f"expected a number, found {_describe(v)}")
        return float(v)

    def integer(self, obj: Any, name: str, default: Any = _MISSING) -> Any:
        """An integer attribute (``default`` when absent)."""
        v, absent = self._get(obj, name, default)
        if absent:
            return v
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(obj, name, f"expected an integer, found {_describe(v)}")
        return v

    def boolean(self, obj: Any, name: str, default: Any = _MISSING) -> Any:
        """A boolean attribute (``default`` when absent)."""
        v, absent = self._get(obj, name, default)
        if absent:
            return v
        if not isinstance(v, bool):
            raise self.fail(obj, name, f"expected a boolean, found {_describe(v)}")
        return v

    def scalar(self, obj: Any, name: str) -> Any:
        """A number, boolean or string attribute (a metric or margin as the writer stores it)."""
        v, _ = self._get(obj, name, _MISSING)
        if not isinstance(v, (bool, int, float, str)):
            raise self.fail(obj, name, f"expected a number, found {_describe(v)}")
        return v

    def json(self, obj: Any, name: str, default: Any = _MISSING, *,
             check: Callable[[Any], str | None] | None = None) -> Any:
        """A JSON attribute parsed (``default`` when absent); ``check(value)`` returns what is
        wrong with it (None: nothing)."""
        text = self.text(obj, name, _MISSING if default is _MISSING else None)
        if text is None:
            return default
        value = parse_json(text, self.where(obj, name))
        problem = check(value) if check is not None else None
        if problem:
            raise self.fail(obj, name, problem)
        return value

    # -- arrays ----------------------------------------------------------------------------

    def array(self, ds: h5py.Dataset, *, ndim: int | None = None, kinds: str = "fiub",
              length: int | None = None, rows: slice | None = None) -> np.ndarray:
        """The values of ``ds`` (its first ``rows``), checked for rank, dtype kind and length
        (of the first axis), and read only when the file backs the bytes it declares."""
        if ndim is not None and ds.ndim != ndim:
            raise self.fail(ds, None, f"expected {ndim} dimension(s), found shape {ds.shape}")
        if ds.dtype.kind not in kinds or ds.dtype.subdtype is not None \
                or ds.dtype.names is not None:
            raise self.fail(ds, None, f"unexpected data type {ds.dtype}")
        if length is not None and (ds.ndim == 0 or ds.shape[0] != length):
            raise self.fail(ds, None, f"expected {length} values along its first axis, found "
                                      f"shape {ds.shape}")
        shape = list(ds.shape)
        if rows is not None and shape:
            shape[0] = len(range(*rows.indices(shape[0])))
        self._backed(ds, math.prod(shape) * ds.dtype.itemsize)
        sel: Any = () if rows is None or ds.ndim == 0 else rows
        try:
            if ds.dtype.kind in "OS":
                return ds.asstr(errors="strict")[sel]
            return ds[sel]
        except UnicodeDecodeError:
            raise self.fail(ds, None, "text is not valid UTF-8") from None
        except (OSError, ValueError, TypeError, RuntimeError) as err:
            raise self.fail(ds, None, f"unreadable: {err}") from None

    def time(self, ds: h5py.Dataset) -> np.ndarray:
        """A time vector (``t``, ``theta_t``, a sweep's decimated ``t``): 1-D, finite and
        strictly increasing, s."""
        t = np.asarray(self.array(ds, ndim=1, kinds="fi"), dtype=np.float64)
        if not np.all(np.isfinite(t)) or (t.size > 1 and not np.all(t[1:] > t[:-1])):
            raise self.fail(ds, None, "a time vector is finite and strictly increasing")
        return t

    def frequencies(self, ds: h5py.Dataset) -> np.ndarray:
        """A frequency grid (``omega``): 1-D, finite and positive, rad/s."""
        w = np.asarray(self.array(ds, ndim=1, kinds="fi"), dtype=np.float64)
        if not np.all(np.isfinite(w) & (w > 0)):
            raise self.fail(ds, None, "a frequency grid is finite and positive (rad/s)")
        return w

    def _backed(self, ds: h5py.Dataset, nbytes: int) -> None:
        if nbytes <= MAX_FILL_BYTES:
            return
        with _corruption(self.where(ds)):
            stored = ds.id.get_storage_size()
        if nbytes > MAX_INFLATE * stored:
            raise self.fail(ds, None, f"declares {nbytes} bytes but stores {stored}: not "
                                      f"backed by the file (more than {MAX_FILL_BYTES} bytes "
                                      f"of unwritten values, or a ratio above {MAX_INFLATE})")


# --------------------------------------------------------------------------------------------
# Opening
# --------------------------------------------------------------------------------------------

@contextlib.contextmanager
def open_checked(path: str | os.PathLike, what: str = "trace") -> Iterator[tuple[Any, Checker]]:
    """Open an HDF5 file read-only after checking its links and storage (see the module).

    Yields ``(h5py.File, Checker)``. Errors from h5py while the file is in use (OSError,
    KeyError, ValueError, TypeError) become :class:`TraceError` naming the file.

    Raises
    ------
    TraceError
        Missing, not a file, not HDF5, a link out of the file, external or virtual storage, an
        unknown filter or data type.
    """
    import h5py

    path = Path(path)
    if not path.exists():
        raise TraceError(f"{path}: no such {what} file")
    if not path.is_file():
        raise TraceError(f"{path}: not a file")
    try:
        is_hdf5 = h5py.is_hdf5(path)
    except OSError as err:
        raise TraceError(f"{path}: cannot read: {err}") from err
    if not is_hdf5:
        raise TraceError(f"{path}: not an HDF5 file (expected a delaycomp {what} file)")
    try:
        with h5py.File(path, "r") as f:
            checker = Checker(path)
            _check_objects(f, checker)
            yield f, checker
    except TraceError:
        raise
    except RecursionError:
        raise TraceError(f"{path}: malformed delaycomp {what} file: nested too deeply") from None
    except (OSError, KeyError, ValueError, TypeError, IndexError) as err:
        raise TraceError(f"{path}: malformed delaycomp {what} file: {err}") from err


def _check_objects(f: h5py.File, checker: Checker) -> None:
    """Every link and object of the file, without following any link and through h5py's
    low-level calls (a thousand datasets take milliseconds): hard links only, one per object
    (HDF5 visits each object once, so a hard-link loop shows as a second link), each dataset's
    storage and type checked."""
    from h5py import h5d, h5l, h5o

    def where(name: bytes) -> str:
        return f"{checker.path}: /{name.decode('utf-8', 'replace')}"

    links: list[tuple[bytes, int]] = []

    def on_link(name: bytes, info: Any) -> bool | None:
        links.append((name, info.type))
        return True if len(links) > MAX_LINKS else None

    with _corruption(f"{checker.path}: /"):
        f.id.links.visit(on_link, info=True)
    if len(links) > MAX_LINKS:
        raise TraceError(f"{checker.path}: more than {MAX_LINKS} links (groups and datasets)")
    for name, kind in links:
        if kind == h5l.TYPE_SOFT:
            target = f.get(name.decode("utf-8", "replace"), getlink=True)
            raise TraceError(f"{where(name)}: a soft link (to {getattr(target, 'path', '?')!r});"
                             " readers follow only hard links inside the file")
        if kind == h5l.TYPE_EXTERNAL:
            raise TraceError(f"{where(name)}: an external link (out of the file); readers never "
                             "follow links out of the file")
        if kind != h5l.TYPE_HARD:
            raise TraceError(f"{where(name)}: a link of unknown type; readers follow only hard "
                             "links")
    objects: list[tuple[bytes, int, int, int]] = []

    def on_object(name: bytes, info: Any) -> None:
        objects.append((name, info.type, info.rc, info.num_attrs))

    with _corruption(f"{checker.path}: /"):
        h5o.visit(f.id, on_object, info=True)
        root = h5o.get_info(f.id)
    if root.num_attrs > MAX_ATTRIBUTES:
        raise TraceError(f"{checker.path}: /: {root.num_attrs} attributes, more than "
                         f"{MAX_ATTRIBUTES}")
    if root.rc != 1 or len(objects) != len(links):
        alias = next((n for n, _, rc, _ in objects if rc != 1), None)
        at = where(alias) if alias is not None else f"{checker.path}: /"
        raise TraceError(f"{at}: an object under more than one name (a hard-link alias or "
                         "loop); every part of the layout has exactly one")
    for name, kind, rc, n_attrs in objects:
        if rc != 1:
            raise TraceError(f"{where(name)}: an object with {rc} names (hard links); every part"
                             " of the layout has exactly one")
        if n_attrs > MAX_ATTRIBUTES:
            raise TraceError(f"{where(name)}: {n_attrs} attributes, more than {MAX_ATTRIBUTES}")
        if kind == h5o.TYPE_DATASET:
            with _corruption(where(name)):
                _check_dataset(h5d.open(f.id, name), where(name))
        elif kind != h5o.TYPE_GROUP:
            raise TraceError(f"{where(name)}: a named datatype or other object, not a group or "
                             "dataset")


def _check_dataset(dsid: Any, where: str) -> None:
    from h5py import h5d

    dcpl = dsid.get_create_plist()
    if dcpl.get_layout() == h5d.VIRTUAL:
        raise TraceError(f"{where}: a virtual dataset (its data lives in other files); "
                         "readers refuse it")
    if dcpl.get_external_count():
        raise TraceError(f"{where}: external raw storage ({dcpl.get_external(0)[0]!r}); readers "
                         "never read data from outside the file")
    for k in range(dcpl.get_nfilters()):
        fid = dcpl.get_filter(k)[0]
        if fid not in _FILTERS:
            raise TraceError(f"{where}: HDF5 filter {fid}; readers accept "
                             f"{', '.join(_FILTERS.values())} only")
    dt = dsid.dtype
    ok = dt.subdtype is None and dt.names is None and (
        dt.kind in "fiub" or dt.kind == "S" or (dt.kind == "O" and _is_string(dt)))
    if not ok:
        raise TraceError(f"{where}: data type {dt} is not a number, boolean or string")


def _is_string(dt: np.dtype) -> bool:
    import h5py

    return h5py.check_string_dtype(dt) is not None


def complex_of(re: np.ndarray, im: np.ndarray) -> np.ndarray:
    """``re + j·im`` built part by part: ``re + 1j * im`` multiplies ``1j`` by an infinite
    ``im`` (0·inf: NaN, with a RuntimeWarning) and would turn ``inf`` into ``nan + inf j``."""
    out = np.empty(np.broadcast_shapes(re.shape, im.shape), dtype=np.complex128)
    out.real = re
    out.imag = im
    return out


def _kind(obj: Any) -> str:
    import h5py

    if isinstance(obj, h5py.Group):
        return "a group"
    if isinstance(obj, h5py.Dataset):
        return "a dataset"
    return f"a {type(obj).__name__}"


def _describe(v: Any) -> str:
    if isinstance(v, np.ndarray):
        return f"an array of shape {v.shape}"
    text = repr(v)
    return f"{type(v).__name__} {text[:60]}{'…' if len(text) > 60 else ''}"


# --------------------------------------------------------------------------------------------
# Checks of parsed JSON (each returns what is wrong, or None)
# --------------------------------------------------------------------------------------------

def list_of_str(v: Any) -> str | None:
    """A list of strings."""
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        return f"expected a JSON list of strings, found {_describe(v)}"
    return None


def signal_names(v: Any) -> str | None:
    """:func:`names_list` of signal names as the writer stores them: ``/``-separated parts
    (a block's ``dob/d_hat``), none empty, ``.`` or ``..`` — so a name is a path inside its
    case's group, never ``./y``, ``//cases/other/u`` or ``y/`` (one dataset under two names,
    or another case's)."""
    problem = names_list(v)
    if problem:
        return problem
    bad = [x for x in v if any(p in ("", ".", "..") for p in x.split("/"))]
    return (f"{bad[0][:60]!r}: a signal name is '/'-separated parts, none empty, '.' or '..'"
            if bad else None)


def names_list(v: Any) -> str | None:
    """A list of distinct names, each at most :data:`MAX_LABEL_CHARS` long."""
    problem = list_of_str(v)
    if problem:
        return problem
    if len(set(v)) != len(v):
        return "names listed twice"
    long = [x for x in v if len(x) > MAX_LABEL_CHARS or not x]
    return f"a name empty or longer than {MAX_LABEL_CHARS} characters" if long else None


#: Most items of a list or mapping in the figure section (signals, cases, panels, marks).
MAX_FIGURE_ITEMS = 1000


def small_texts(v: Any, where: str = "") -> str | None:
    """Every string in ``v`` (keys too) at most :data:`MAX_LABEL_CHARS` long and every list
    or mapping at most :data:`MAX_FIGURE_ITEMS` long: the figure section, whose texts are
    laid out by matplotlib (a 200 000-character title takes minutes)."""
    if isinstance(v, str):
        return (f"{where or 'text'}: {len(v)} characters, more than {MAX_LABEL_CHARS}"
                if len(v) > MAX_LABEL_CHARS else None)
    if isinstance(v, (list, dict)):
        if len(v) > MAX_FIGURE_ITEMS:
            return f"{where or 'value'}: {len(v)} items, more than {MAX_FIGURE_ITEMS}"
        items = v.items() if isinstance(v, dict) else enumerate(v)
        for k, x in items:
            at = f"{where}.{k}" if where else str(k)
            problem = small_texts(k, at) if isinstance(k, str) else None
            problem = problem or small_texts(x, at)
            if problem:
                return problem
    return None


def object_(v: Any) -> str | None:
    """A JSON object."""
    return None if isinstance(v, dict) else f"expected a JSON object, found {_describe(v)}"


def numbers(v: Any) -> str | None:
    """A JSON object of numbers (null: missing; a boolean is not a number: the writers store
    every metric and timing as a number, ``truncated`` as 0.0/1.0)."""
    if not isinstance(v, dict):
        return object_(v)
    bad = [k for k, x in v.items()
           if x is not None and (isinstance(x, bool) or not isinstance(x, (int, float)))]
    return f"{bad[0]!r}: expected a number, found {_describe(v[bad[0]])}" if bad else None


def polynomial_pair(v: Any) -> str | None:
    """``{"num": [...], "den": [...]}``: finite real coefficients, a nonzero denominator (a
    transfer function as every run records its plant's)."""
    if not isinstance(v, dict):
        return object_(v)
    for key in ("num", "den"):
        c = v.get(key)
        if not isinstance(c, list) or not c:
            return f"{key}: expected a non-empty list of coefficients, found {_describe(c)}"
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                   and math.isfinite(x) for x in c):
            return f"{key}: expected finite numbers, found {_describe(c)}"
    if not any(v["den"]):
        return "den: all coefficients are zero"
    return None


def versions(v: Any) -> str | None:
    """A JSON object of version strings (null: not installed)."""
    if not isinstance(v, dict):
        return object_(v)
    bad = [k for k, x in v.items() if x is not None and not isinstance(x, str)]
    return f"{bad[0]!r}: expected a version string, found {_describe(v[bad[0]])}" if bad else None
