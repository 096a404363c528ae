# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""idmatte.jobs.extract_sequence and graph_sequence on a dask.distributed LocalCluster with 2
worker processes give the same files and the same report as the local thread pool.

Dask is optional for idmatte, but not for its tests: `make test` installs Debian's
python3-distributed, and without it these tests fail (never skip). The cluster runs in a child
process, so its scheduler and workers never touch the test process."""

import dataclasses
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

from idmatte import jobs

RUN_TIMEOUT = 300

CLUSTER_SCRIPT = r'''
import dataclasses, json, sys

def main():
    from dask.distributed import Client, LocalCluster
    from idmatte import jobs
    job, source, out_pattern, result_path = sys.argv[1:5]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.wait_for_workers(2, timeout=120)
        workers = len(client.scheduler_info()["workers"])
        if job == "graph":  # source: a graph file
            report = jobs.graph_sequence(source, "1-5", out_pattern, client=client)
        else:  # source: the sequence pattern
            report = jobs.extract_sequence(source, "1-5", "CryptoObject", ["bunny1:*"],
                                           out_pattern, client=client)
    with open(result_path, "w") as f:
        json.dump({"workers": workers,
                   "report": [dataclasses.asdict(r) for r in report],
                   "type": type(report).__name__}, f)

if __name__ == "__main__":  # worker processes are spawned and re-import this file
    main()
'''


def require_dask():
    # Found without importing it: the test process stays free of dask.
    assert importlib.util.find_spec("distributed") is not None, (
        "dask.distributed is not installed: install python3-distributed (`make test` does)")


def package_path():
    import idmatte

    return str(Path(idmatte.__file__).resolve().parent.parent)


def run_cluster(tmp_path, job, source, out_pattern):
    """CLUSTER_SCRIPT's report (FrameResults) of `job` ("matte" or "graph") on 2 workers."""
    require_dask()
    script = tmp_path / "run_cluster.py"
    script.write_text(CLUSTER_SCRIPT)
    result_path = tmp_path / "result.json"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (package_path(), env.get("PYTHONPATH", "")) if p)
    run = subprocess.run(
        [sys.executable, str(script), job, str(source), str(out_pattern), str(result_path)],
        capture_output=True, text=True, timeout=RUN_TIMEOUT, env=env, cwd=str(tmp_path))
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(result_path.read_text())
    assert result["workers"] == 2
    assert result["type"] == "SequenceReport"
    return [jobs.FrameResult(**r) for r in result["report"]]


def assert_same_run(remote, local, local_dir, dask_dir, written):
    assert [r.frame for r in remote] == [1, 2, 3, 4, 5]
    assert [r.status for r in remote] == [r.status for r in local]
    # Our part of a message (file, layer, what failed) must agree; the decoder's own detail after
    # "cannot read pixels:" depends on which of OpenEXR's threads meets the damaged block first.
    def ours(message):
        return message.split("cannot read pixels:")[0]

    assert [ours(r.message) for r in remote] == [ours(r.message) for r in local]
    assert all(r.message for r in remote if not r.ok)
    assert [r.frame for r in remote if r.ok] == [1, 2, 5]

    # The same files, byte for byte, and nothing else (no partial or temporary files).
    assert sorted(os.listdir(dask_dir)) == sorted(os.listdir(local_dir)) == written
    for name in os.listdir(local_dir):
        assert (dask_dir / name).read_bytes() == (local_dir / name).read_bytes(), name


def test_local_cluster_gives_the_same_files(render_sequence, tmp_path):
    local_dir, dask_dir = tmp_path / "local", tmp_path / "dask"
    local_dir.mkdir()
    dask_dir.mkdir()
    local = jobs.extract_sequence(render_sequence, "1-5", "CryptoObject", ["bunny1:*"],
                                  str(local_dir / "matte.####.exr"))
    remote = run_cluster(tmp_path, "matte", render_sequence,
                         dask_dir / "matte.####.exr")
    assert_same_run(remote, local, local_dir, dask_dir,
                    ["matte.0001.exr", "matte.0002.exr", "matte.0005.exr"])


def test_local_cluster_runs_a_graph_as_the_local_pool(render_sequence, tmp_path):
    from idmatte import nodes

    src = nodes.CryptoSource(file=render_sequence, layer="CryptoObject", name="src")
    key = nodes.Keyer(src, name="key", matte_list="bunny1:*")
    grade = nodes.MatteGrade(src, key, name="grade",
                             transform={"type": "cdl", "slope": [1.5, 1.0, 0.5]})
    graph_path = tmp_path / "comp.json"
    nodes.Graph([src, key, grade], output="grade").save(graph_path)
    local_dir, dask_dir = tmp_path / "local", tmp_path / "dask"
    local_dir.mkdir()
    dask_dir.mkdir()
    local = jobs.graph_sequence(graph_path, "1-5", str(local_dir / "out.####.exr"))
    remote = run_cluster(tmp_path, "graph", graph_path, dask_dir / "out.####.exr")
    assert_same_run(remote, local, local_dir, dask_dir,
                    ["out.0001.exr", "out.0002.exr", "out.0005.exr"])


def test_frame_results_pickle():
    # What a Dask worker sends back must survive pickling.
    import pickle

    r = jobs.FrameResult(3, "in.exr", "out.exr", "failed", "in.exr: no such file", 0.5)
    assert pickle.loads(pickle.dumps(r)) == r
    assert dataclasses.asdict(r)["message"] == "in.exr: no such file"
