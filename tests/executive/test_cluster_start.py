"""A Cluster that starts Ray itself, none being up in this process: it shuts it down at the end, and
SIGTERM is taken as Ctrl-C (Ray's own handler replaced, the one from before Ray put back)."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from joinery.executive.cluster import Cluster, ClusterOptions
from joinery.executive.signals import Terminated
from tests.executive import sweep_calls

TWO = ClusterOptions(workers=2)


def test_a_cluster_that_started_ray_shuts_it_down():
    import ray

    assert not ray.is_initialized()
    with Cluster(ClusterOptions(workers=1)) as cluster:
        assert ray.is_initialized() and cluster.slots == 1
        assert dict(cluster.map_unordered(sweep_calls.square, [(3,)])) == {0: 9}
    assert not ray.is_initialized()


def test_sigterm_stops_the_calls_as_ctrl_c_does_and_the_handler_from_before_ray_is_put_back(tmp_path):
    before = signal.getsignal(signal.SIGTERM)

    def terminate_once_started() -> None:
        while not (tmp_path / "started").exists():
            time.sleep(0.1)
        os.kill(os.getpid(), signal.SIGTERM)

    with pytest.raises(Terminated), Cluster(TWO) as cluster:  # noqa: PT012 (the signal comes while calls run)
        threading.Thread(target=terminate_once_started, daemon=True).start()
        for _ in cluster.map_unordered(sweep_calls.wait_for_stop, [(str(tmp_path), 120.0)]):
            pass
    assert (tmp_path / "stopped").exists()  # the call got its KeyboardInterrupt and finished
    assert signal.getsignal(signal.SIGTERM) is before
