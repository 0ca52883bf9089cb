"""The machinery behind ``delaycomp sweep`` (run one with :func:`delaycomp.run_sweep`).

* :mod:`.plan` — the ``sweep:`` section resolved against a scenario: designs frozen for the
  nominal plant, swept parameters, every sample's values (:class:`~.plan.SweepPlan`);
* :mod:`.samples` — one sample of one case, as a worker process evaluates it;
* :mod:`.execute` — in-process, local worker processes or a Dask cluster; progress;
* :mod:`.frequency` — batched frequency-domain sweeps (Nyquist curves, margins, stability);
* :mod:`.store` — the HDF5 sweep file: partial file, resume, atomic rename, reading back.

Nothing here is imported by ``import delaycomp``; Dask is imported only for ``--scheduler``.
"""

from __future__ import annotations

__all__: list[str] = []
