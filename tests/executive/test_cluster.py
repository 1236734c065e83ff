"""Calls on a real local Ray (two CPUs, the module's): results, a call that raises, a worker that dies and is
retried, no more workers than cores, the environment the workers see, the Ray up in this process used and left
running (test_cluster_start: a Cluster that starts Ray itself)."""

from __future__ import annotations

import os
import signal
import socket

import pytest

from joinery.errors import ClusterError, ConfigError
from joinery.executive import cluster as cluster_module
from joinery.executive.cluster import CallFailure, Cluster, ClusterOptions, local_cores, run_calls
from tests.executive import sweep_calls

pytestmark = pytest.mark.usefixtures("module_ray")

TWO = ClusterOptions(workers=2)


def test_calls_come_back_in_call_order_on_ray_and_here():
    calls = [(x,) for x in range(6)]
    assert run_calls(sweep_calls.square, calls, TWO) == [0, 1, 4, 9, 16, 25]
    assert run_calls(sweep_calls.square, calls) == [0, 1, 4, 9, 16, 25]


def test_a_call_that_raises_comes_back_with_its_error_and_traceback():
    with Cluster(TWO) as cluster:
        results = dict(cluster.map_unordered(sweep_calls.refuse_two, [(1,), (2,), (3,)]))
    assert results[0] == 1 and results[2] == 3
    failure = results[1]
    assert isinstance(failure, CallFailure)
    assert failure.error == "ValueError: two is refused"
    assert 'sweep_calls.py", line' in failure.traceback and "in refuse_two" in failure.traceback
    assert "\x1b[" not in failure.traceback


def test_the_benchmarks_form_raises_a_failed_call_with_its_traceback_and_reports_each_result():
    seen = []
    with pytest.raises(ClusterError, match="(?s)refuse_two call 1 failed: ValueError: two is refused.*sweep_calls.py"):
        run_calls(sweep_calls.refuse_two, [(1,), (2,)], ClusterOptions(workers=1),
                  on_result=lambda index, result: seen.append(result))
    assert seen == [1]
    with pytest.raises(ValueError, match="two is refused"):
        run_calls(sweep_calls.refuse_two, [(2,)])


def test_a_worker_that_dies_is_retried(tmp_path):
    marker = tmp_path / "crashed"
    assert run_calls(sweep_calls.crash_once, [(str(marker), 7)], TWO) == [7]
    assert marker.exists()  # the first try died


def test_at_most_workers_calls_run_at_once():
    started = []
    with Cluster(ClusterOptions(workers=1)) as cluster:
        assert cluster.slots == 1 and cluster.start_seconds > 0
        for index, _ in cluster.map_unordered(sweep_calls.square, [(1,), (2,), (3,)], on_start=started.append):
            assert len(started) == index + 1  # the next is handed out only when one came back
    assert started == [0, 1, 2]


@pytest.mark.parametrize(("options", "problem"), [(ClusterOptions(workers=0), "--workers 0: must be at least 1"),
                                                  (ClusterOptions(address=" "), "--address: expected host:port")])
def test_bad_options_are_refused_before_ray_starts(options, problem):
    with pytest.raises(ConfigError, match=problem):
        Cluster(options)


def test_more_local_workers_than_cores_are_refused_and_a_cluster_caps_calls_in_flight():
    cores = local_cores()
    assert ClusterOptions(workers=1000).problems() == [
        f"--workers 1000: this machine has {cores} cores and a local Ray runs one call per core, so at most "
        f"--workers {cores} (more runs on a cluster: --address)"]
    assert ClusterOptions(workers=cores).problems() == []
    assert ClusterOptions(workers=1000, address="head:6379").problems() == []


def test_an_address_where_nothing_answers_is_refused_at_once():
    with socket.socket() as free:  # a port nothing listens on
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    with pytest.raises(ConfigError, match=f"--address 127.0.0.1:{port}: nothing answers there"):
        Cluster(ClusterOptions(address=f"127.0.0.1:{port}")).__enter__()


def test_the_workers_see_the_sessions_hermetic_caches():
    for name in ("JOINERY_MODELS", "JOINERY_CACHE"):
        assert run_calls(sweep_calls.environment, [(name,)], TWO) == [os.environ[name]]


def test_a_cluster_uses_the_ray_up_in_this_process_and_leaves_it_running():
    import ray

    context = ray.get_runtime_context()
    job, address, handler = context.get_job_id(), context.gcs_address, signal.getsignal(signal.SIGTERM)
    for options in (ClusterOptions(workers=1), ClusterOptions(), ClusterOptions(address=address)):
        with Cluster(options) as cluster:
            assert cluster.slots == (1 if options.workers else 2)
            assert dict(cluster.map_unordered(sweep_calls.square, [(3,)])) == {0: 9}
        assert ray.is_initialized() and ray.get_runtime_context().get_job_id() == job
        assert signal.getsignal(signal.SIGTERM) is handler


def test_a_ray_up_in_this_process_with_too_few_cpus_or_at_another_address_is_refused(monkeypatch):
    import ray

    monkeypatch.setattr(cluster_module, "local_cores", lambda: 64)  # a machine with cores to spare
    with pytest.raises(ConfigError, match="--workers 3: the Ray already running in this process has 2 CPUs"):
        Cluster(ClusterOptions(workers=3)).__enter__()
    with socket.socket() as other:  # something that answers, not this process's Ray
        other.bind(("127.0.0.1", 0))
        other.listen()
        address = f"127.0.0.1:{other.getsockname()[1]}"
        with pytest.raises(ConfigError, match=f"--address {address}: this process is connected to the Ray at "):
            Cluster(ClusterOptions(address=address)).__enter__()
    assert ray.is_initialized()
