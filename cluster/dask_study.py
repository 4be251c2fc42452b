#!/usr/bin/env python3
"""Run a tsbench study on a Dask cluster.

The driver lists the study's cases with `tsbench cases --json`, deals them into cost-balanced batches (longest
first onto the least loaded batch), runs each batch as one Dask task — `tsbench run FILES --only <ids> --out
<worker-local dir>` — and ships the batch's output directory back as a tar archive. Dask retries a failed task
and reschedules the tasks of a lost worker. Finally `tsbench merge` combines the batches into exactly what one
`tsbench run` writes (byte-identical metrics.json).

    python cluster/dask_study.py FILES [--set KEY=VALUE ...] --out DIR (--local-workers N | --scheduler ADDRESS
                                 | --slurm-jobs N) [--batches B] [--tsbench BIN]

The tsbench binary is TSBENCH_BIN, --tsbench, or target/release/tsbench; the experiment files must be readable
at the same path on every worker (a shared file system, or a LocalCluster).
"""

import argparse
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import uuid

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def tsbench_binary(given=None):
    return given or os.environ.get("TSBENCH_BIN") or os.path.join(ROOT, "target", "release", "tsbench")


def list_cases(binary, files, sets):
    args = [binary, "cases", *files]
    for s in sets:
        args += ["--set", s]
    out = subprocess.run(args + ["--json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def batches_of(cases, count):
    """Longest first onto the least loaded batch (deterministic; ties by position)."""
    count = max(1, min(count, len(cases)))
    load = [0.0] * count
    groups = [[] for _ in range(count)]
    order = sorted(range(len(cases)), key=lambda i: (-cases[i]["cost"], i))
    for i in order:
        b = min(range(count), key=lambda k: (load[k], k))
        load[b] += cases[i]["cost"]
        groups[b].append(cases[i]["id"])
    return [g for g in groups if g]


def run_batch(binary, files, sets, ids, index):
    """One Dask task: run the batch into a worker-local directory, return it as a tar archive (bytes)."""
    work = tempfile.mkdtemp(prefix=f"tsbench-batch-{index}-")
    try:
        out = os.path.join(work, "out")
        args = [binary, "run", *files, "--out", out, "--quiet", "--only", *ids]
        for s in sets:
            args += ["--set", s]
        env = dict(os.environ, RAYON_NUM_THREADS=os.environ.get("RAYON_NUM_THREADS", "1"))
        done = subprocess.run(args, capture_output=True, text=True, env=env)
        if done.returncode != 0:
            raise RuntimeError(f"batch {index}: {done.stderr.strip()}")
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode="w") as tar:
            for name in ("study.json", "results"):
                tar.add(os.path.join(out, name), arcname=name)
        return buf.getvalue()
    finally:
        shutil.rmtree(work, ignore_errors=True)


def run_study(client, files, sets, out, batches=None, binary=None, on_result=None, retries=3):
    """Run the study on `client` and merge it into `out`. `on_result(i)` is called as batch i arrives."""
    from dask.distributed import as_completed

    binary = tsbench_binary(binary)
    files = [os.path.abspath(f) for f in files]
    cases = list_cases(binary, files, sets)
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    groups = batches_of(cases, batches or 2 * workers)
    study = uuid.uuid4().hex[:12]
    futures = [
        client.submit(
            run_batch, binary, files, sets, ids, i, key=f"tsbench-{study}-batch-{i}", retries=retries, pure=False
        )
        for i, ids in enumerate(groups)
    ]
    index = {f.key: i for i, f in enumerate(futures)}
    staging = tempfile.mkdtemp(prefix="tsbench-merge-")
    try:
        dirs = []
        for future in as_completed(futures):
            i = index[future.key]
            d = os.path.join(staging, f"batch-{i}")
            os.makedirs(d)
            with tarfile.open(fileobj=io.BytesIO(future.result()), mode="r") as tar:
                tar.extractall(d)
            dirs.append(d)
            if on_result:
                on_result(i)
        dirs.sort()
        subprocess.run([binary, "merge", *dirs, "--out", out], check=True)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return len(cases), len(groups)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", required=True)
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--local-workers", type=int)
    where.add_argument("--scheduler")
    where.add_argument("--slurm-jobs", type=int, help="workers as Slurm jobs through dask_jobqueue.SLURMCluster")
    p.add_argument("--batches", type=int)
    p.add_argument("--tsbench")
    a = p.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    if a.local_workers:
        cluster = LocalCluster(n_workers=a.local_workers, threads_per_worker=1, processes=True)
    elif a.slurm_jobs:
        from dask_jobqueue import SLURMCluster

        cluster = SLURMCluster(cores=1, processes=1, memory="2GB", walltime="02:00:00")
        cluster.scale(jobs=a.slurm_jobs)
    else:
        cluster = a.scheduler
    with Client(cluster) as client:
        if a.slurm_jobs:
            client.wait_for_workers(1)
        n, b = run_study(client, a.files, a.set, a.out, a.batches, a.tsbench)
    print(f"{n} cases in {b} batches; wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
