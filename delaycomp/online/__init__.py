"""Compensators and controllers a real loop can run: stateful step objects built from a case.

>>> from delaycomp.online import Controller, Plant
>>> c = Controller.from_scenario("configs/fig6_9.yaml", case="adaptive_sp")
>>> p = Plant.from_scenario("configs/fig6_9.yaml", case="adaptive_sp")
>>> for _ in range(100):
...     y = p.measure()                  # y_meas(k): your sensor
...     u = c.step(c.reference(), y)     # the controller's step k
...     p.apply(u)                       # your actuator
>>> text = c.to_json()                   # state and coefficients; Controller.from_json(text)

Both run the simulation kernel one step at a time on the case's own elements, cut at the
plant (:func:`delaycomp.loop.cut_loop`): the same updates as :func:`delaycomp.simulate`.

Method: docs/methods/online.md
"""

from __future__ import annotations

from .stepper import FORMAT, Controller, Plant, pair

__all__ = ["FORMAT", "Controller", "Plant", "pair"]
