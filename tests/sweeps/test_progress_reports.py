"""What a sweep reports to a progress callback while it runs: a start-up note, the Dask
dashboard link, and a time-left estimate from finished samples only."""

from __future__ import annotations

import math

import pytest

from delaycomp.api import run_sweep
from delaycomp.sweeps.execute import Progress

SMALL = """
name: notes
time: {dt: 0.01, t_end: 1.0}
plant: {type: tf, num: [2], den: [1, 3, 2]}
controller: {type: tf, num: [1.5, 1], den: [1, 0]}
reference: {type: step}
sweep:
  n: 8
  seed: 5
  chunk: 2
  parameters:
    delay.tau: {dist: uniform, low: 0.0, high: 0.2}
"""


def _sweep(tmp_path, **kw) -> list[Progress]:
    cfg = tmp_path / "notes.yaml"
    cfg.write_text(SMALL, encoding="utf-8")
    seen: list[Progress] = []
    run_sweep(cfg, out_dir=tmp_path / "o", plot=False, progress=seen.append, **kw)
    return seen


def test_a_start_up_report_then_samples_with_a_rate_from_finished_chunks(tmp_path):
    seen = _sweep(tmp_path, workers=1)
    assert seen[0].phase == "starting"
    assert seen[0].done == 0
    samples = [p for p in seen if p.phase == "samples"]
    assert [p.done for p in samples] == [2, 4, 6, 8]
    # the first chunk has no rate yet (the time before it is start-up), the others do
    assert samples[0].rate == 0.0
    assert math.isinf(samples[0].eta_s)
    assert all(p.rate > 0 for p in samples[1:])
    assert samples[-1].eta_s == 0.0


def test_the_dask_dashboard_link_is_reported(tmp_path, local_cluster):
    pytest.importorskip("distributed")
    with local_cluster(n_workers=1, threads_per_worker=1, processes=False) as cluster:
        seen = _sweep(tmp_path, scheduler=cluster.scheduler_address)
    notes = [p.note for p in seen if p.note]
    assert len(notes) == 1
    assert notes[0].startswith("Dask dashboard: http")
    assert notes[0].endswith("/status")  # the client's view of the cluster's link
    assert all(p.phase == "starting" for p in seen if p.note)
