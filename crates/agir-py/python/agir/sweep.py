"""The experiments of ``agir repro`` spread over a Ray cluster.

Each (method, seed) run of the experiment is one Ray task, in a worker process of its own,
training through the Rust trainer with the GIL released; the experiment definitions (methods,
presets, scales, run directories) come from agir's experiments library, the one ``agir repro``
uses. Runs resume: a finished run is only read back, a stopped one continues from its
checkpoint. When every run has finished, the driver writes the same ``summary.json`` and
figures as ``agir repro`` (the same code reads the same runs).

From the command line::

    python -m agir.sweep dowham --methods dowham,count --seeds 3 --scale paper \\
        --out /shared/runs/fig3.7
    python -m agir.sweep higher --seeds 2 --address ray://head:10001 --out /shared/runs/higher

or from Python, ``agir.sweep.run("dowham", methods=["count", "none"], seeds=2,
out="runs/sweep")``. Run directories must be on a path every node sees (a shared file system);
with ``gather=True`` each task instead trains in a temporary directory of its node and sends its
run directory back to the driver, which unpacks it under ``out`` before the report (a run
stopped midway then starts again from its beginning: checkpoints stay on the node).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shutil
import sys
import tarfile
import tempfile
from typing import Any, Iterable

from agir import _agir


def _request(experiment: str, **options: Any) -> str:
    request = {"experiment": experiment}
    for key, value in options.items():
        if value is None:
            continue
        if key == "out":
            # Every node must read the same path: a relative one would be each worker's own.
            value = os.path.abspath(value)
        if key == "methods" and isinstance(value, str):
            value = [m for m in value.split(",") if m]
        request[key] = value
    return json.dumps(request)


def plan(experiment: str, **options: Any) -> "_agir.Sweep":
    """The experiment's runs, checked (nothing is created): ``.runs()`` lists
    ``(method, seed, directory)``."""
    return _agir.Sweep(_request(experiment, **options), _command(experiment, options))


def _command(experiment: str, options: dict) -> str:
    parts = [f"agir.sweep.run({experiment!r}"]
    parts += [f"{k}={v!r}" for k, v in sorted(options.items()) if v is not None]
    return ", ".join(parts) + ")"


def _train_one(request: str, command: str, index: int, gather: bool):
    """The body of one Ray task: trains run ``index`` in this process. With ``gather`` the run
    trains in a directory of this node's own (``out`` may not exist here) and comes back to the
    driver as a gzipped tar of its run directory."""
    if not gather:
        _agir.Sweep(request, command).train(index)
        return None
    staging = tempfile.mkdtemp(prefix="agir-sweep-")
    try:
        local = json.loads(request)
        local["out"] = staging
        sweep = _agir.Sweep(json.dumps(local), command)
        sweep.train(index)
        _method, _seed, directory = sweep.runs()[index]
        buffer = io.BytesIO()
        with tarfile.open(fileobj=buffer, mode="w:gz") as tar:
            tar.add(directory, arcname=os.path.relpath(directory, staging))
        return buffer.getvalue()
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _unpack(archive: bytes, out: str) -> None:
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
        try:
            tar.extractall(out, filter="data")
        except TypeError:  # Python without extraction filters (before 3.9.17 / 3.11.4)
            tar.extractall(out)


def run(
    experiment: str,
    *,
    address: str | None = None,
    gather: bool = False,
    cpus_per_run: float = 1.0,
    ray_init: dict | None = None,
    **options: Any,
) -> list[str]:
    """Trains every unfinished run of ``experiment`` as a Ray task, then writes the report;
    returns the lines ``agir repro`` prints.

    ``options`` are ``agir repro``'s: ``scale``, ``seeds``, ``out``, ``methods`` (a list or a
    comma-separated string), ``frames``, ``env`` and ``rewardless`` (dowham), ``sets``.
    ``address``: an existing cluster (``ray://host:10001`` or ``auto``); default: a local Ray
    on this machine. ``cpus_per_run``: the CPUs Ray reserves for each run.
    """
    import ray

    request = _request(experiment, **options)
    command = _command(experiment, options)
    sweep = _agir.Sweep(request, command)
    runs = sweep.runs()
    todo = [i for i, done in enumerate(sweep.finished()) if not done]
    started_here = False
    if not ray.is_initialized():
        ray.init(address=address, **(ray_init or {}))
        started_here = True
    try:
        # max_calls=1: each run in a fresh worker process of its own.
        task = ray.remote(num_cpus=cpus_per_run, max_retries=0, max_calls=1)(_train_one)
        pending = {task.remote(request, command, i, gather): i for i in todo}
        failures = []
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            index = pending.pop(ready[0])
            method, seed, _directory = runs[index]
            try:
                archive = ray.get(ready[0])
            except Exception as e:  # a failed run: report all failures together
                failures.append(f"{method} seed {seed}: {e}")
                continue
            if archive is not None:
                _unpack(archive, sweep.out)
            print(f"{method} seed {seed}: finished", file=sys.stderr, flush=True)
        if failures:
            raise RuntimeError("runs failed:\n" + "\n".join(failures))
    finally:
        if started_here:
            ray.shutdown()
    return sweep.report()


def main(argv: Iterable[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m agir.sweep",
        description="Run an agir repro experiment's runs as Ray tasks, then its report.",
    )
    parser.add_argument("experiment", choices=["dowham", "higher"])
    parser.add_argument("--scale", default="smoke")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--out", default="runs/repro")
    parser.add_argument("--methods")
    parser.add_argument("--frames", type=int)
    parser.add_argument("--env")
    parser.add_argument("--rewardless", action="store_true", default=None)
    parser.add_argument("--set", dest="sets", action="append", metavar="KEY=VALUE")
    parser.add_argument("--address", help="an existing Ray cluster (default: a local one)")
    parser.add_argument("--cpus-per-run", type=float, default=1.0)
    parser.add_argument(
        "--gather",
        action="store_true",
        help="send each run directory back to the driver (no shared file system)",
    )
    args = parser.parse_args(list(argv) if argv is not None else None)
    options = {
        k: getattr(args, k)
        for k in ("scale", "seeds", "out", "methods", "frames", "env", "rewardless", "sets")
    }
    try:
        lines = run(
            args.experiment,
            address=args.address,
            gather=args.gather,
            cpus_per_run=args.cpus_per_run,
            **options,
        )
    except (ValueError, RuntimeError, ConnectionError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    for line in lines:
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
