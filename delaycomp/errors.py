"""Exceptions raised by delaycomp.

Every error a user can cause derives from :class:`DelaycompError`; the CLI catches it, prints its
one-line message to stderr and exits with status 2. Anything else escaping is a bug.
"""

from __future__ import annotations

__all__ = [
    "DatagramError",
    "DelaycompError",
    "DesignError",
    "DesignInputError",
    "OnlineError",
    "PeerError",
    "RegistryError",
    "ResourceError",
    "ScenarioError",
    "SimulationError",
    "SweepError",
    "SweepFailed",
    "SweepInterrupted",
    "TooManyParametersError",
    "TopologyError",
    "TraceError",
]


class DelaycompError(Exception):
    """Base class of every error a user can cause; the CLI exits 2 on it."""


class ScenarioError(DelaycompError, ValueError):
    """A scenario file (or a ``--set`` override) is invalid.

    Parameters
    ----------
    message : str
        What was found and what was expected.
    file : str, optional
        The scenario file.
    key : str, optional
        Dotted key path inside the file, e.g. ``cases.tau10.delay.tau``.
    line : int, optional
        1-based line in the file, when the parser knows it.
    override : str, optional
        With ``file="--set"``: the ``--set key.path=value`` override the bad value came from,
        shown in place of a file and line (``--set sweep.n=0: sweep.n: …``).
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 line: int | None = None, override: str | None = None):
        self.message = message
        self.file = file
        self.key = key
        self.line = line
        self.override = override
        super().__init__(self.format())

    def format(self) -> str:
        where = self.file or "<scenario>"
        if self.override is not None:
            where = f"{where} {self.override}"
        if self.line is not None:
            where += f":{self.line}"
        if self.key:
            # a key with a line break or a control character stays on the message's one line
            where += ": " + "".join(c if c.isprintable() else repr(c)[1:-1] for c in self.key)
        return f"{where}: {self.message}"

    def located(self, *, file: str | None = None, key_prefix: str | None = None,
                line: int | None = None) -> ScenarioError:
        """Return a copy with the file, a key prefix or a line filled in."""
        key = self.key
        if key_prefix:
            key = f"{key_prefix}.{key}" if key else key_prefix
        return ScenarioError(self.message, file=file or self.file, key=key,
                             line=self.line if self.line is not None else line,
                             override=self.override)


class ResourceError(ScenarioError):
    """A case (or a sweep) would need more memory or disk than the limit allows
    (``--max-memory``, ``--max-file-size``); raised before anything is allocated.

    The message names the largest term of the estimate, its key path and how to shrink it.
    """


class RegistryError(DelaycompError, KeyError):
    """An unknown or duplicate block name."""

    def __str__(self) -> str:  # KeyError quotes its argument; we want the plain message
        return str(self.args[0]) if self.args else ""


class TopologyError(DelaycompError, ValueError):
    """The loop cannot be built: an algebraic loop through a nonlinear block, a missing slot."""


class DesignError(DelaycompError, RuntimeError):
    """A design step (H∞ synthesis, MP approximation, Q-filter) failed or timed out."""


class DesignInputError(DesignError, ValueError):
    """A design function (Q-filter, MP approximation, H∞ weights, polynomials, plants) was given
    an invalid argument: a value out of its range, a malformed polynomial.

    A :class:`DesignError` (what the loop builder reports at the block's key) and a
    :class:`ValueError`, so ``except ValueError`` callers keep working.

    Parameters
    ----------
    message : str
        What was found and what was expected.
    argument : str, optional
        The design function's argument that is wrong (``tau``, ``min_damping``).

    Attributes
    ----------
    param : str or None
        Set by the block that called the design: the key path of the wrong value inside the
        block's parameters (``q_tau``, ``optimise.min_damping``), so the loop builder reports it
        at ``compensators.0.q_tau``.
    """

    def __init__(self, message: str, *, argument: str | None = None):
        super().__init__(message)
        self.argument = argument
        self.param: str | None = None


class SimulationError(DelaycompError, RuntimeError):
    """The simulation could not run (not a divergence: divergence is a result)."""


class OnlineError(DelaycompError, RuntimeError):
    """A step object (:mod:`delaycomp.online`) cannot run this step: beyond its scenario's
    horizon, stopped by a divergence, or a saved state that is not one."""


class TraceError(DelaycompError, OSError):
    """A trace file is missing, unreadable or not a delaycomp trace."""


class TooManyParametersError(TopologyError):
    """An estimator needs more parameters (taps) than ``delaycomp.estimation.MAX_PARAMETERS``.

    The message names the size, the covariance memory and the slower estimator rate that fits.
    """


class SweepError(DelaycompError, RuntimeError):
    """A sweep cannot run or continue: a stale partial file, a missing optional dependency."""


class SweepFailed(SweepError):
    """The sweep failed while it ran (a worker process died), not because of its definition;
    the finished samples are in the partial file. The CLI exits 1 on it, not 2."""


class SweepInterrupted(SweepError):
    """The sweep stopped before its end; the finished samples are in the partial file."""


class DatagramError(DelaycompError, ValueError):
    """Bytes that are not a delaycomp real-time datagram (wrong size, magic, version or kind)."""


class PeerError(DelaycompError, ConnectionError):
    """The other process of a real-time loop did not answer, went silent or disagrees (another
    dt); a run-time failure: the CLI exits 1 on it, not 2."""
