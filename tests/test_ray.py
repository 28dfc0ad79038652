"""Evaluation on Ray (issue 12): the same results bit for bit as the serial evaluator and the
process pool, worker deaths retried once then "crashed", exact resume after kill -9 of the
driver, the opt-in wall-clock straggler rule (marked not reproducible), the version check, the
[cluster] configuration and the one-line errors.

One local Ray (2 CPUs, loopback only) serves the whole module; it is shut down at the end.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from bestiary.cli import app
from bestiary.cluster import ClusterConfig, ClusterError, RayEvaluator, chunks
from bestiary.compute import CRASHED, Check, Checked, Match, ProcessEvaluator, SerialEvaluator, crashed
from bestiary.contest import ContestConfig
from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.run import evolve, open_run, resume
from bestiary.genome.model import Genome, Node
from tests.evolution.test_run import SMALL, fake_task, snapshot

# Before Ray is imported: a single-machine Ray listens on the loopback interface only.
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
ray = pytest.importorskip("ray")
pytestmark = pytest.mark.xdist_group("ray")  # one worker of the suite runs them all: Ray starts once

ROOT = str(Path(__file__).resolve().parents[1])
TRACE = "BESTIARY_TEST_RAY_TRACE"


@pytest.fixture(scope="module")
def address(tmp_path_factory):
    """A local Ray of 2 CPUs on the loopback interface; its GCS address."""
    trace = tmp_path_factory.mktemp("ray-trace")
    saved = {k: os.environ.get(k) for k in ("PYTHONPATH", TRACE)}
    # The raylet's environment is its workers': they import this module's job functions and
    # write their traces where the tests read them.
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, saved["PYTHONPATH"]) if p)
    os.environ[TRACE] = str(trace)
    if ray.is_initialized():
        ray.shutdown()
    context = ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1",
                       object_store_memory=100 * 2**20, logging_level="ERROR", log_to_driver=False)
    try:
        yield context.address_info["gcs_address"]
    finally:
        ray.shutdown()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def box(size: float) -> Genome:
    return Genome((Node((size, 0.1, 0.1)),))


def sized(task):
    """A job function: the size of each creature, and a Check's parts from its size."""
    if isinstance(task, Check):
        return Checked(None, round(task.genome.nodes[0].dimensions[0] * 100))
    return (task.a.nodes[0].dimensions[0], None if task.b is None else task.b.nodes[0].dimensions[0])


def _trace(name: str) -> None:
    with open(Path(os.environ[TRACE]) / name, "a") as f:
        f.write("x")


def exiting_task(task):
    """Kills its worker for a box of size 0.5 (os._exit), after leaving a trace of the attempt."""
    if task.a.nodes[0].dimensions[0] == 0.5:
        _trace("exit")
        os._exit(1)
    return sized(task)


def segfaulting_task(task):
    """Crashes its worker in native code for a box of size 0.5 (a segmentation fault)."""
    if task.a.nodes[0].dimensions[0] == 0.5:
        _trace("segfault")
        ctypes.string_at(0)
    return sized(task)


def sleepy_task(task):
    """Sleeps a minute for a box of size 0.5: a straggler."""
    if isinstance(task, Match) and task.a.nodes[0].dimensions[0] == 0.5:
        time.sleep(60)
    return sized(task)


# --- pure parts ---


def test_chunks_cover_the_batch_in_order_and_shrink_to_single_jobs():
    parts = chunks(100, 2, most=8)
    assert [i for part in parts for i in part] == list(range(100))
    sizes = [len(p) for p in parts]
    assert max(sizes) == 8 and sizes == sorted(sizes, reverse=True) and sizes[-3:] == [1, 1, 1]
    assert [len(p) for p in chunks(5, 32)] == [1] * 5
    assert chunks(0, 2) == []


def test_cluster_table_in_run_toml_round_trips_and_bad_values_are_named(tmp_path):
    config = config_io.loads('[cluster]\naddress = "10.0.0.1:6379"\nstraggler_seconds = 30\n')
    assert config.cluster == ClusterConfig("10.0.0.1:6379", 30)
    assert config_io.loads(config_io.dumps(config)) == config
    assert config_io.loads("seed = 1\n").cluster is None
    for text, message in [('[cluster]\naddress = "nowhere"', "cluster.address: 'nowhere' is not local, auto or HOST:PORT"),
                          ('[cluster]\naddress = "h:70000"', "cluster.address: 'h:70000'"),
                          ("[cluster]\nstraggler_seconds = 0", "cluster.straggler_seconds: 0 is outside (0, 86400]"),
                          ("[cluster]\nstragglers = 1", "cluster.stragglers: unknown key")]:
        with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("[", r"\[")):
            config_io.loads(text)


def _cli(*args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


def test_address_without_ray_is_a_one_line_usage_error(tmp_path):
    result = _cli("evolve", "--out", tmp_path / "run", "--address", "auto")
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        "error: --address: 'auto' needs --evaluator ray (or a [cluster] table in the config)"]
    assert not (tmp_path / "run").exists()


def test_other_commands_never_import_ray():
    code = ("import sys; import bestiary.cli, bestiary.evolution.run, bestiary.cluster; "
            "from bestiary.cli import app; print('ray' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_without_ray_installed_evaluator_ray_is_one_line_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now fails, as when not installed
    result = _cli("evolve", "--out", tmp_path / "run", "--evaluator", "ray", "--population", 2)
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines() == [
        "error: --evaluator ray: Ray is not installed; install it with pip install 'bestiary[ray]' "
        "(on every node of the cluster)"]
    assert not (tmp_path / "run").exists()


def test_an_unreachable_address_is_one_line_and_writes_nothing(tmp_path):
    with socket_free_port() as port:
        result = _cli("evolve", "--out", tmp_path / "run", "--evaluator", "ray", "--address", f"127.0.0.1:{port}")
    assert result.exit_code == 1
    line, = result.stderr.strip().splitlines()
    assert line.startswith(f"error: --address 127.0.0.1:{port}: cannot reach a Ray cluster there (connection refused)")
    assert not (tmp_path / "run").exists()


class not_ray:
    """A TCP server on 127.0.0.1 that is not Ray: it answers each connection with `reply` (an
    HTTP/1.1 server, say) or, for None, with silence until the client gives up."""

    def __init__(self, reply: bytes | None) -> None:
        self.reply = reply

    def __enter__(self) -> int:
        import socket
        import threading

        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        threading.Thread(target=self._serve, daemon=True).start()
        return self.sock.getsockname()[1]

    def _serve(self) -> None:
        while True:
            try:
                connection, _ = self.sock.accept()
            except OSError:
                return
            with connection:
                connection.recv(1024)
                if self.reply is not None:
                    connection.sendall(self.reply)
                else:
                    connection.settimeout(30)
                    with contextlib.suppress(OSError):
                        connection.recv(1024)  # until the client closes

    def __exit__(self, *exc: object) -> None:
        self.sock.close()


@pytest.mark.parametrize("reply, said", [(b"HTTP/1.1 400 Bad Request\r\n\r\n", "not as Ray's GCS (gRPC) does"),
                                         (None, "nothing in 0.5 s")])
def test_an_address_that_is_not_ray_is_one_line_writes_nothing_and_never_calls_ray(
        tmp_path, monkeypatch, reply, said):
    from bestiary import cluster

    monkeypatch.setattr(cluster, "_CONNECT_SECONDS", 0.5)

    def init(*args, **kwargs):  # noqa: ANN002, ANN003
        raise AssertionError("ray.init was called: it would wait half a minute")

    monkeypatch.setattr(ray, "init", init)
    with not_ray(reply) as port:
        result = _cli("evolve", "--out", tmp_path / "run", "--evaluator", "ray", "--address", f"127.0.0.1:{port}")
    assert result.exit_code == 1
    line, = result.stderr.strip().splitlines()
    assert line == (f"error: --address 127.0.0.1:{port}: something listens there but answers {said}: not a Ray "
                    "cluster's address (`ray start --head` prints it)")
    assert not (tmp_path / "run").exists()


def test_a_cluster_that_refuses_the_connection_leaves_no_run_directory(tmp_path, monkeypatch):
    from bestiary import cluster

    monkeypatch.setattr(cluster, "reachable", lambda address: None)  # it answered; ray.init then fails
    monkeypatch.setattr("bestiary.commands.cluster.reachable", lambda address: None)

    def init(*args, **kwargs):  # noqa: ANN002, ANN003
        raise ConnectionError("the GCS went away")

    monkeypatch.setattr(ray, "init", init)
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    result = _cli("evolve", "--out", tmp_path / "run", "--evaluator", "ray", "--address", "127.0.0.1:9")
    assert result.exit_code == 1
    line, = result.stderr.strip().splitlines()
    assert line == "error: --address 127.0.0.1:9: cannot connect to Ray (the GCS went away)"
    assert not (tmp_path / "run").exists()


class socket_free_port:
    """A port on 127.0.0.1 that nothing listens on (bound, never listening, while in use)."""

    def __enter__(self) -> int:
        import socket

        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        return self.sock.getsockname()[1]

    def __exit__(self, *exc: object) -> None:
        self.sock.close()


# --- on the module's Ray ---

JOBS = [Match(box(0.1 + 0.08 * i), box(0.9 - 0.08 * i) if i % 3 else None, None) for i in range(10)]


def test_results_come_back_in_job_order_with_progress(address):
    calls = []
    with RayEvaluator(address, sized, chunk_most=3) as evaluator:
        results = evaluator.evaluate(JOBS + [Check(box(0.5), None)], lambda done, total: calls.append((done, total)))
        again = evaluator.evaluate(JOBS[:2])
        assert evaluator.evaluate([]) == []
    assert results == SerialEvaluator(sized).evaluate(JOBS + [Check(box(0.5), None)])
    assert again == results[:2]
    assert calls[-1] == (11, 11) and [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert ray.is_initialized()  # a connection it did not make is left open
    with pytest.raises(RuntimeError, match="closed"):
        evaluator.evaluate(JOBS)


def test_a_real_run_on_ray_equals_the_serial_and_process_pool_runs(address, tmp_path):
    config = RunConfig(species=2, population=4, generations=2, seed=1, contest=ContestConfig(seconds=1.0))
    serial = evolve(config, tmp_path / "serial", evaluator=SerialEvaluator())
    with ProcessEvaluator(2) as pool:
        parallel = evolve(config, tmp_path / "pool", evaluator=pool)
    with RayEvaluator(address) as evaluator:
        on_ray = evolve(config, tmp_path / "ray", evaluator=evaluator)
    assert snapshot(on_ray.path) == snapshot(serial.path) == snapshot(parallel.path)
    assert any(c["ended"] in ("time", "still") for c in on_ray.contests())
    assert on_ray.reproducible


def test_a_fake_run_on_ray_with_small_chunks_equals_the_serial_run(address, tmp_path):
    serial = evolve(SMALL, tmp_path / "serial", evaluator=SerialEvaluator(fake_task))
    with RayEvaluator(address, fake_task, chunk_most=2) as evaluator:
        on_ray = evolve(SMALL, tmp_path / "ray", evaluator=evaluator)
    assert snapshot(on_ray.path) == snapshot(serial.path)


@pytest.mark.parametrize("function, name", [(exiting_task, "exit"), (segfaulting_task, "segfault")])
def test_a_job_whose_worker_dies_is_retried_once_then_crashed(address, function, name):
    jobs = [Match(box(0.1 * i), box(0.2), None) for i in range(1, 8)]  # the fifth kills its worker
    with RayEvaluator(address, function, chunk_most=4) as evaluator:
        results = evaluator.evaluate(jobs)
        again = evaluator.evaluate(jobs[:2])  # the cluster still serves
    expected = SerialEvaluator(sized).evaluate(jobs)
    assert results[:4] + results[5:] == expected[:4] + expected[5:]
    assert results[4] == crashed(jobs[4]) and results[4].disqualified == (CRASHED, CRASHED)
    assert again == expected[:2]
    assert (Path(os.environ[TRACE]) / name).read_text() == "xx"  # run twice: in its chunk, then alone


def test_the_wall_clock_rule_cancels_stragglers_and_cuts_them(address):
    jobs = [Match(box(0.1 * i), box(0.2), None) for i in range(1, 8)]
    with RayEvaluator(address, sleepy_task, straggler_seconds=3.0, chunk_most=1) as evaluator:
        results = evaluator.evaluate(jobs)
        checks = evaluator.evaluate([Check(box(0.3), None)])  # checks are never cut
        assert "wall-clock" in evaluator.not_reproducible
    expected = SerialEvaluator(sized).evaluate(jobs)
    assert results[:4] + results[5:] == expected[:4] + expected[5:]
    assert results[4].ended == "cut" and results[4].fitness == (0.0, 0.0) and results[4].disqualified == (None, None)
    assert checks == [Checked(None, 30)]


def test_a_run_with_the_wall_clock_rule_is_recorded_not_reproducible_and_status_says_so(address, tmp_path):
    out = tmp_path / "run"
    result = _cli("evolve", "--out", out, "--evaluator", "ray", "--address", address, "--straggler-seconds", 600,
                  "--population", 2, "--generations", 1, "--seconds", 0.2, "--initial-rounds", 1)
    assert result.exit_code == 0, result.output
    run = open_run(out)
    assert run.config.cluster == ClusterConfig(address, 600.0)
    assert not run.reproducible and "wall-clock straggler rule" in run.reproducibility_note
    status = _cli("status", out)
    assert "Not reproducible: generations from 0 were run with the wall-clock straggler rule" in status.stdout
    # without the rule, a run on Ray is as reproducible as any
    with RayEvaluator(address, fake_task) as evaluator:
        assert evolve(replace(SMALL, generations=1), tmp_path / "plain", evaluator=evaluator).reproducible


def test_a_node_with_other_versions_is_refused_in_one_line(address, monkeypatch):
    from bestiary import versions

    real = versions.environment
    monkeypatch.setattr(versions, "environment", lambda: {**real(), "mujoco": "9.9.9"})  # the driver only
    with pytest.raises(ClusterError) as caught:
        RayEvaluator(address, sized)
    message = str(caught.value)
    assert "\n" not in message
    assert f"mujoco 9.9.9 -> {real()['mujoco']}" in message and "127.0.0.1" in message


def test_driver_killed_mid_run_resumes_on_ray_exactly(address, tmp_path, kill_mid_run):
    config = replace(SMALL, generations=6)
    whole = evolve(config, tmp_path / "whole", evaluator=SerialEvaluator(fake_task))
    config_io.save(config, tmp_path / "config.toml")
    out = tmp_path / "killed"
    script = (
        "import sys; sys.path.insert(0, sys.argv[1])\n"
        "from tests.evolution.test_run import slow_fake_task\n"
        "from bestiary.cluster import RayEvaluator\n"
        "from bestiary.evolution import config, run\n"
        "run.evolve(config.load(sys.argv[2]), sys.argv[3], evaluator=RayEvaluator(sys.argv[4], slow_fake_task, chunk_most=1))\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script, ROOT, str(tmp_path / "config.toml"), str(out), address],
                             stderr=subprocess.PIPE)
    kill_mid_run(child, out, timeout=90, settle=0.1)  # into the next generation
    assert 2 <= open_run(out).generations < config.generations
    with RayEvaluator(address, fake_task) as evaluator:
        resumed = resume(out, evaluator=evaluator)
    assert snapshot(resumed.path) == snapshot(whole.path)


def test_a_tournament_on_ray_equals_the_serial_one(address):
    from bestiary import tournament

    field = [f"example:{name}" for name in ("reacher", "still", "worm")]
    config = ContestConfig(seconds=0.5)
    serial = tournament(field, config, evaluator=SerialEvaluator(), heatmap=None)
    with RayEvaluator(address) as evaluator:
        on_ray = tournament(field, config, evaluator=evaluator, heatmap=None)
    assert on_ray.fitness == serial.fitness and on_ray.standings == serial.standings
    assert on_ray.played == serial.played == 6
