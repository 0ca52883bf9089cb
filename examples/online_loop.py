"""The adaptive Smith predictor of Fig 6.9 stepped in your own loop, against the simulator.

A `Controller` (the compensator and the H∞ controller) and a `Plant` (the 10 s input delay and
the plant) built from the scenario case, stepped alternately as a real loop would: y from the
"sensor", u to the "actuator". The state is saved half-way and the loop continues from the
saved text. The result is the simulator's run of the same case, bit for bit.

Run: python examples/online_loop.py
"""

from pathlib import Path

import numpy as np

from delaycomp import simulate
from delaycomp.online import Controller, Plant

config = Path(__file__).resolve().parents[1] / "configs" / "fig6_9.yaml"
over = ["time.t_end=60"]
c = Controller.from_scenario(config, case="adaptive_sp", overrides=over)
p = Plant.from_scenario(config, case="adaptive_sp", overrides=over)

n = round(60.0 / c.dt) + 1
u, y, tau_hat = np.empty(n), np.empty(n), np.empty(n)
for k in range(n):
    if k == n // 2:  # save, and go on with the reloaded copy
        c = Controller.from_json(c.to_json())
    y[k] = p.measure()                 # read the sensor: y_meas(k)
    u[k] = c.step(c.reference(), y[k])  # the controller's step k
    p.apply(u[k])                      # write the actuator
    tau_hat[k] = c.signals["smith/tau_hat"]

run = simulate(config, overrides=over).cases["adaptive_sp"]
print(f"steps: {n}, dt = {c.dt} s, delay estimate at t = 60 s: {tau_hat[-1]:.2f} s")
print(f"max |u - u_sim| = {np.max(np.abs(u - run.signals['u'])):.2e}, "
      f"max |y - y_sim| = {np.max(np.abs(y - run.signals['y_meas'])):.2e}")
