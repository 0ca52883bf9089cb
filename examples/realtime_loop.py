"""The adaptive Smith predictor of Fig 6.9 in real time: plant and controller in two processes.

The plant (the Tower Trainer 60 behind its 10 s input delay) and the controller (H∞ + the
adaptive SP with RLS) of configs/fig6_9.yaml's case `adaptive_sp` run as two processes on
localhost, exchanging y(k) and u(k) over UDP every 50 ms of wall-clock time, for 60 s; then
the report: deadline misses, tick jitter, datagrams, and the closed loop against the simulator
and against a replay of each process's recorded inputs. The same as

    delaycomp realtime configs/fig6_9.yaml --case adaptive_sp --t-end 60

Records and the report go into the folder given by --out, or ``$DELAYCOMP_EXAMPLE_OUT``, or a
new temporary folder.

Run: python examples/realtime_loop.py [--speed X] [--network-delay S] [--out DIR]
(--speed 20 runs 20 times faster than real time, 3 s instead of 60)
"""

import argparse
import os
import tempfile
from pathlib import Path

from delaycomp.realtime import run_realtime, steps_for

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "fig6_9.yaml"
DT, T_END = 0.05, 60.0  # s: the scenario's dt; one minute of the loop

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--speed", type=float, default=1.0, help="times faster than real time")
ap.add_argument("--network-delay", type=float, default=None,
                help="injected delay of the u datagrams, s of loop time (0.1: 2 steps)")
ap.add_argument("--out", type=Path, default=None)
args = ap.parse_args()
out = args.out or Path(os.environ.get("DELAYCOMP_EXAMPLE_OUT")
                       or tempfile.mkdtemp(prefix="delaycomp-"))

period = DT / args.speed
print(f"fig6_9 / adaptive_sp: {T_END:g} s of loop time at a {period * 1e3:g} ms period "
      f"({T_END / args.speed:g} s of wall time)", flush=True)
run = run_realtime(CONFIG, "adaptive_sp", steps_for(DT, T_END), out, period=period,
                   network_delay=args.network_delay)
print(run.report.text())
for what, path in run.files.items():
    print(f"{what}: {path}")
