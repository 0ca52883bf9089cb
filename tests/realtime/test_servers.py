"""Each server alone against a scripted peer in a thread: lost, duplicated and reordered
datagrams are handled by the stated rules (docs/methods/realtime.md, "Protocol")."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
from realtime_doubles import FirstOrderPlant, PIController

from delaycomp.realtime import Datagram, Kind, Link, replay_controller, run_controller, run_plant

DT = 0.05


def test_the_controller_fills_a_lost_y_and_drops_an_overtaken_one():
    replies: list[Datagram] = []
    with Link() as server, Link() as plant:
        def script():  # the plant's side, by hand: y(1) overtaken by y(2), a duplicate y(2)
            session = 12345
            plant.session = session
            plant.send(Datagram(Kind.HELLO, session, 5, DT, 0.01), ("127.0.0.1", server.port))
            assert plant.receive(time.monotonic() + 5)[0].datagram.kind == Kind.WELCOME
            for k, y in ((0, 0.1), (2, 0.3), (1, 0.2), (2, 0.3), (3, 0.4), (4, 0.5)):
                plant.send(Datagram(Kind.MEASUREMENT, session, k, y), ("127.0.0.1", server.port))
                time.sleep(0.01)
            plant.send(Datagram(Kind.END, session, 5, math.nan), ("127.0.0.1", server.port))
            give_up = time.monotonic() + 2
            while time.monotonic() < give_up:
                replies.extend(g.datagram for g in plant.receive(give_up))

        th = threading.Thread(target=script)
        th.start()
        rec = run_controller(PIController(), server, connect_timeout=5)
        th.join(10)
    assert rec.error is None
    assert rec.steps == 5
    # step 1 ran on the last y received, y(0); y(1) came after step 2 and was dropped
    assert rec.y_index.tolist() == [0, 0, 2, 3, 4]
    assert rec.y.tolist() == [0.1, 0.1, 0.3, 0.4, 0.5]
    assert rec.sent.tolist() == [True, False, True, True, True]
    assert rec.counts["received"] == 6
    assert rec.counts["out_of_order"] == 2  # y(1) late, y(2) again
    assert [d.k for d in replies] == [0, 2, 3, 4]
    assert [d.value for d in replies] == rec.u[[0, 2, 3, 4]].tolist()
    assert np.array_equal(replay_controller(PIController(), rec), rec.u)


def test_the_plant_holds_over_lost_u_and_drops_duplicates_and_stale_ones():
    period = 0.2  # s: a deadline of 100 ms, which a loaded machine's threads keep
    with Link() as controller:
        def script():  # the controller's side: no u(1), u(2) twice, u(3) after u(4)
            got = controller.receive(time.monotonic() + 5)
            hello = got[0]
            session, plant = hello.datagram.session, hello.sender
            controller.session = session
            controller.send(Datagram(Kind.WELCOME, session, 6, DT, period), plant)
            for _ in range(6):
                y = next(g for g in controller.receive(time.monotonic() + 5)
                         if g.datagram.kind == Kind.MEASUREMENT).datagram
                k = y.k
                if k == 1:
                    continue
                if k == 3:
                    continue  # sent with u(4), after it
                controller.send(Datagram(Kind.CONTROL, session, k, 10.0 + k), plant)
                if k == 2:
                    controller.send(Datagram(Kind.CONTROL, session, k, 10.0 + k), plant)
                if k == 4:
                    controller.send(Datagram(Kind.CONTROL, session, 3, 13.0), plant)

        th = threading.Thread(target=script)
        th.start()
        rec = run_plant(FirstOrderPlant(), ("127.0.0.1", controller.port), 6, period=period,
                        connect_timeout=5)
        th.join(10)
    assert rec.error is None
    assert rec.u_index.tolist() == [0, 0, 2, 2, 4, 5]
    assert rec.u.tolist() == [10.0, 10.0, 12.0, 12.0, 14.0, 15.0]
    assert rec.misses.tolist() == [False, True, False, True, False, False]
    assert rec.counts["duplicates"] == 1
    assert rec.counts["out_of_order"] == 1      # u(3), older than u(4) already applied
    assert rec.counts["undelivered"] == 1       # u(1)
    assert rec.counts["received"] == 6
