"""The CLI's side of `bestiary.cluster`: --evaluator, --address and --straggler-seconds of
`bestiary evolve` and `resume`, and the checks made before a run directory is written."""

from __future__ import annotations

from enum import StrEnum
from typing import Any

from bestiary.cluster import AUTO, LOCAL, Evaluator, evaluator_for, import_ray, reachable
from bestiary.evolution.config import RunConfig


class EvaluatorKind(StrEnum):
    """Where a run's contests are played (the CLI's --evaluator)."""

    PROCESS = "process"
    RAY = "ray"


EVALUATOR_HELP = "Where contests run: the local process pool, or a Ray cluster (Ray comes with Bestiary's ray extra)."
ADDRESS_HELP = ("With --evaluator ray: local (a Ray of this machine's CPUs, on loopback), auto (the cluster "
                "`ray start` runs here) or HOST:PORT of a cluster's head.")


def cluster_options(data: dict[str, Any], evaluator: str | None, address: str | None,
                    straggler_seconds: float | None) -> None:
    """Apply the CLI's --evaluator, --address and --straggler-seconds to a configuration's plain
    data (as from `config.to_dict`), in place; a ConfigError for --address or
    --straggler-seconds without Ray."""
    from bestiary.evolution.config import ConfigError

    if evaluator == "process":
        data.pop("cluster", None)
    elif evaluator == "ray":
        data.setdefault("cluster", {})
    if "cluster" not in data:
        for name, value in (("--address", address), ("--straggler-seconds", straggler_seconds)):
            if value is not None:
                raise ConfigError(f"{name}: {value!r} needs --evaluator ray (or a [cluster] table in the config)")
        return
    if address is not None:
        data["cluster"]["address"] = address
    if straggler_seconds is not None:
        data["cluster"]["straggler_seconds"] = straggler_seconds


def resumed_evaluator(config: RunConfig, evaluator: str | None, address: str | None,
                      workers: int | None = None) -> Evaluator | None:
    """The evaluator `bestiary resume --evaluator/--address` asks for (None: the run's own).

    It serves this resumption only; the run's stored configuration keeps its own evaluator.
    """
    if evaluator is None and address is None:
        return None
    from bestiary.evolution import config as config_io

    data = config_io.to_dict(config)
    if workers is not None:
        data["workers"] = workers
    cluster_options(data, evaluator, address, None)
    return evaluator_for(config_io.from_dict(data))


def chosen_evaluator(evaluator: str | None, address: str | None) -> Evaluator | None:
    """The evaluator of `tournament`/`analyze --evaluator/--address` (None: the local process pool);
    a ClusterError for --address without Ray, Ray missing, or an address that does not answer."""
    from bestiary.cluster import ClusterError, RayEvaluator

    if evaluator != "ray":
        if address is not None:
            raise ClusterError(f"--address: {address!r} needs --evaluator ray")
        return None
    import_ray()
    if address not in (None, LOCAL, AUTO):
        reachable(address)
    return RayEvaluator(address or LOCAL)


def preflight(config: RunConfig) -> None:
    """Before anything is written: a one-line ClusterError if the run asks for Ray and Ray is not
    installed or its HOST:PORT address does not answer."""
    cluster = getattr(config, "cluster", None)
    if cluster is None:
        return
    import_ray()
    if cluster.address not in (LOCAL, AUTO):
        reachable(cluster.address)
