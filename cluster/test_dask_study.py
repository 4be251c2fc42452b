#!/usr/bin/env python3
"""Test of the Dask driver: a LocalCluster with 2 workers gives a metrics.json byte-identical to one tsbench run,
also when one worker is killed mid-study. Run by .ci/run inside a virtual environment with
cluster/requirements.txt; skips with a message if dask is not importable."""

import os
import signal
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dask_study  # noqa: E402

try:
    from dask.distributed import Client, LocalCluster
except ImportError:
    print("SKIP: dask.distributed is not installed (pip install -r cluster/requirements.txt)")
    sys.exit(0)

EXP = os.path.join(dask_study.ROOT, "experiments", "planar4r_scenarios.toml")
SETS = ["scenarios.count=3", 'methods=["ns","ts_hd","constant"]']


def main():
    binary = dask_study.tsbench_binary()
    tmp = tempfile.mkdtemp(prefix="tsbench-dask-test-")
    single = os.path.join(tmp, "single")
    args = [binary, "run", EXP, "--out", single, "--quiet"]
    for s in SETS:
        args += ["--set", s]
    subprocess.run(args, check=True)
    expected = open(os.path.join(single, "metrics.json"), "rb").read()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            out = os.path.join(tmp, "dask")
            dask_study.run_study(client, [EXP], SETS, out, batches=6, binary=binary)
            assert open(os.path.join(out, "metrics.json"), "rb").read() == expected, "LocalCluster differs"
            # kill one worker process as the first batch arrives: its tasks are rescheduled
            pids = list(client.run(os.getpid).values())
            killed = []

            def kill_one(_):
                if not killed:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])

            out2 = os.path.join(tmp, "dask-killed")
            dask_study.run_study(client, [EXP], SETS, out2, batches=6, binary=binary, on_result=kill_one)
            assert killed, "no worker was killed"
            assert open(os.path.join(out2, "metrics.json"), "rb").read() == expected, "differs after a kill"
    print("dask study: 2 workers and a killed worker give the single run's metrics.json")


if __name__ == "__main__":
    main()
