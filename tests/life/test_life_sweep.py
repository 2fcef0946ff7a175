"""camdrum sweep: sampling, hashes, resume, a worker killed mid-sweep, determinism, bad files."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed", reason="camdrum sweep needs dask[distributed] (the test extra installs it)")
pq = pytest.importorskip("pyarrow.parquet", reason="camdrum sweep needs pyarrow (the test extra installs it)")

from life.sweep import SweepFileError, SweepSpec, evaluate, load_spec, payloads, run_sweep, sample  # noqa: E402

from .conftest import EXAMPLES  # noqa: E402

PROGRAM = "name: tiny\nsteps:\n  - {speed_kmh: 12, rotations: 30}\n  - {speed_kmh: 35, rotations: 30}\n"


def _thread_cluster(_scheduler, _workers):
    """A one-thread in-process Dask cluster for sweep.make_client: monkeypatched code reaches its worker."""
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    return Client(cluster), cluster


def _sweep(tmp_path: Path, values=(600, 900), extra: str = "") -> Path:
    (tmp_path / "tiny.yaml").write_text(PROGRAM)
    f = tmp_path / "sweep.yaml"
    f.write_text(f"name: test\nrun: {EXAMPLES / 'quarter_car.yaml'}\nprograms: [tiny.yaml]\n"
                 f"parameters:\n  rig.damper.c_compression_Ns_per_m: {{values: {list(values)}}}\n"
                 f"  life.cooling.limit_c: {{values: [30, 45]}}\nout: res.parquet\n{extra}")
    return f


def test_grid_random_and_latin_hypercube():
    par = {"a": {"low": 0.0, "high": 1.0, "n": 3}, "b": {"values": [1, 2]}}
    grid = sample(SweepSpec(run="r", programs=["p"], parameters=par))
    assert len(grid) == 6 and {g["b"] for g in grid} == {1, 2} and {g["a"] for g in grid} == {0.0, 0.5, 1.0}
    lhs = SweepSpec(run="r", programs=["p"], sampling={"method": "lhs", "n": 10, "seed": 3},
                    parameters={"a": {"low": 10.0, "high": 20.0}, "c": {"low": 1.0, "high": 100.0, "log": True}})
    s1, s2 = sample(lhs), sample(lhs)
    assert s1 == s2  # seeded
    a = np.array([s["a"] for s in s1])
    # one sample in each tenth of the range: what makes it a Latin hypercube
    assert sorted(np.floor((a - 10.0) / 1.0).astype(int).tolist()) == list(range(10))
    c = np.array([s["c"] for s in s1])
    assert sorted(np.floor(np.log10(c) / 0.2).astype(int).tolist()) == list(range(10))
    rnd = sample(lhs.model_copy(update={"sampling": lhs.sampling.model_copy(update={"method": "random"})}))
    assert len(rnd) == 10 and all(10.0 <= s["a"] <= 20.0 for s in rnd)


def test_hash_keys_the_configuration(tmp_path):
    f = _sweep(tmp_path)
    tasks = payloads(load_spec(f), tmp_path)
    assert len(tasks) == 4 and len({t["hash"] for t in tasks}) == 4
    again = payloads(load_spec(f), tmp_path)
    assert [t["hash"] for t in tasks] == [t["hash"] for t in again]
    assert tasks[0]["run"]["rig"]["damper"]["c_compression_Ns_per_m"] == 600
    assert tasks[1]["settings"]["cooling"]["limit_c"] == 45


@pytest.fixture(scope="module")
def threads_client():
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_resume_skips_what_is_done_and_rows_are_deterministic(tmp_path, threads_client):
    f = _sweep(tmp_path)
    tasks = payloads(load_spec(f), tmp_path)
    out = tmp_path / "res.parquet"
    first = run_sweep(tasks[:2], threads_client, out, progress=False)
    assert first["computed"] == 2 and first["rows"] == 2
    # the restarted (whole) sweep computes only the two missing configurations
    second = run_sweep(tasks, threads_client, out, progress=False)
    assert second["already_done"] == 2 and second["computed"] == 2 and second["rows"] == 4
    rows = pq.read_table(out).to_pylist()
    assert [r["config_index"] for r in rows] == [0, 1, 2, 3]
    assert len({r["config_hash"] for r in rows}) == 4
    # each row is exactly what the configuration gives when evaluated here
    assert rows[3] == evaluate(tasks[3])
    # the damping changes the loads; the cooling limit changes the cooling duty only
    assert rows[2]["out:energy_damper_J"] != rows[0]["out:energy_damper_J"]
    assert rows[0]["out:damage_damper"] == rows[1]["out:damage_damper"]
    assert rows[0]["out:cooling_duty"] > rows[1]["out:cooling_duty"]
    assert not (tmp_path / "res.parquet.parts").exists()


def test_a_killed_worker_loses_and_duplicates_nothing(tmp_path):
    """Two worker processes; one is killed (SIGKILL) while it runs a task; the scheduler reruns it."""
    from dask.distributed import Client, LocalCluster

    f = _sweep(tmp_path, values=(500, 700, 900))
    tasks = payloads(load_spec(f), tmp_path)
    out = tmp_path / "res.parquet"
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    try:
        client.run(lambda: __import__("life.steady"))  # load the kernel everywhere before the clock starts
        result: dict = {}
        runner = threading.Thread(target=lambda: result.update(run_sweep(tasks, client, out, progress=False)))
        runner.start()
        killed = None
        deadline = time.monotonic() + 60
        while killed is None and time.monotonic() < deadline:
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed = pid
            time.sleep(0.05)
        assert killed is not None, "no worker ever got a task"
        runner.join(timeout=180)
        assert not runner.is_alive(), "the sweep did not finish after the kill"
    finally:
        client.close()
        cluster.close()
    assert result["failed"] == [] and result["computed"] == len(tasks)
    rows = pq.read_table(out).to_pylist()
    assert len(rows) == len(tasks) == 6
    assert sorted(r["config_hash"] for r in rows) == sorted(t["hash"] for t in tasks)
    assert rows[0] == evaluate(tasks[0])


def test_evaluate_simulate_gives_the_plain_simulation_summary(tmp_path):
    """evaluate: simulate (the shorter run) puts simulate()'s summary in the row."""
    from drive_sim.plant.config import load_run
    from drive_sim.plant.simulate import simulate

    f = tmp_path / "s.yaml"
    f.write_text(f"run: {EXAMPLES / 'quarter_car.yaml'}\nevaluate: simulate\nduration_s: 0.5\n"
                 "parameters:\n  drum.speed_kmh: {values: [18]}\n")
    (task,) = payloads(load_spec(f), tmp_path)
    row = evaluate(task)
    ref = simulate(load_run(EXAMPLES / "quarter_car.yaml").with_values({"drum.speed_kmh": 18}), 0.5).summary
    assert row["out:peak_compression_m"] == ref.peak_compression_m and row["in:drum.speed_kmh"] == 18


def test_cli_bad_sweep_files_exit_2_naming_the_field(tmp_path):
    f = _sweep(tmp_path, extra="sampling: {method: lhs}\n")
    p = subprocess.run([sys.executable, "-m", "camdrum.cli", "sweep", str(f)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and "sampling" in p.stderr and "needs n" in p.stderr and "Traceback" not in p.stderr
    good = _sweep(tmp_path).read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(good.replace("rig.damper.c_compression_Ns_per_m", "rig.damper.nonsense"))
    p = subprocess.run([sys.executable, "-m", "camdrum.cli", "sweep", str(bad)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and "parameters.rig.damper.nonsense: names no parameter" in p.stderr
    neg = tmp_path / "neg.yaml"
    neg.write_text(good.replace("values: [600, 900]", "values: [-5]"))
    p = subprocess.run([sys.executable, "-m", "camdrum.cli", "sweep", str(neg)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and "c_compression_Ns_per_m" in p.stderr and "Traceback" not in p.stderr


def test_spec_errors_name_the_line(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("run: r.yaml\nprograms: [p]\nparameters:\n  a: {low: 3}\n")
    with pytest.raises(SweepFileError, match=r"s.yaml:4: parameters.a: .*low: and high:"):
        load_spec(f)


def test_sweep_on_a_cluster_started_as_the_docs_say(tmp_path):
    """`dask scheduler` and `dask worker tcp://…` in their own processes; `camdrum sweep --scheduler` uses them."""
    import socket

    # `dask …` through this interpreter: a `dask` script found on PATH may belong to another Python
    dask_cli = [sys.executable, "-m", "dask"]
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([*dask_cli, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen([*dask_cli, "worker", address, "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        f = _sweep(tmp_path, values=(800,))
        p = subprocess.run([sys.executable, "-m", "camdrum.cli", "sweep", str(f), "--scheduler", address, "-q"],
                           capture_output=True, text=True, timeout=240)
        assert p.returncode == 0, p.stderr
        assert "2 computed" in p.stdout
        rows = pq.read_table(tmp_path / "res.parquet").to_pylist()
        assert [r["in:life.cooling.limit_c"] for r in rows] == [30, 45]
    finally:
        for proc in reversed(procs):
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()


def test_ctrl_c_keeps_the_rows_done_and_the_same_command_resumes(tmp_path, monkeypatch, capsys):
    """Ctrl-C after the first row: a message and exit 130, not a traceback; the row is in OUT, and it is skipped."""
    import dask.distributed

    import life.sweep as sweep

    real_as_completed = dask.distributed.as_completed

    def first_then_ctrl_c(futures):
        yield next(iter(real_as_completed(futures)))
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "make_client", _thread_cluster)
    monkeypatch.setattr(dask.distributed, "as_completed", first_then_ctrl_c)
    f = _sweep(tmp_path)
    assert sweep.main([str(f), "-q"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    assert len(pq.read_table(tmp_path / "res.parquet").to_pylist()) == 1
    assert sweep.main([str(f), "--dry-run"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert [line.split()[2] for line in listing].count("done") == 1 and len(listing) == 4


def test_a_results_path_that_cannot_be_written_is_refused_before_any_worker_starts(tmp_path, capsys):
    import life.sweep as sweep

    f = _sweep(tmp_path)
    assert sweep.main([str(f), "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    (tmp_path / "taken").write_text("")
    assert sweep.main([str(f), "--out", str(tmp_path / "taken" / "res.parquet")]) == 2
    assert "cannot write the results there" in capsys.readouterr().err
    assert sweep.main([str(f), "--scheduler", "nonsense"]) == 2
    assert "not a scheduler address" in capsys.readouterr().err


def test_without_out_the_results_go_under_camdrum_out(tmp_path, monkeypatch, capsys):
    """Issue 27 item 6: a sweep file without `out:` writes camdrum-out/FILE.parquet in the working folder."""
    from life import sweep

    f = _sweep(tmp_path)
    f.write_text(f.read_text().replace("out: res.parquet\n", ""))
    work = tmp_path / "work"
    (work / "camdrum-out" / "sweep.parquet").mkdir(parents=True)    # in the way, so the refusal names the path
    monkeypatch.chdir(work)
    assert sweep.main([str(f), "--dry-run"]) == 2
    assert "camdrum-out/sweep.parquet: is a folder" in capsys.readouterr().err


def test_a_run_the_engine_cannot_honour_is_refused_before_any_work_is_sent(tmp_path, capsys):
    """Issue 26 item 3: what the life engine would refuse never reaches a worker (exit 2, no cluster)."""
    import life.sweep as sweep

    run = tmp_path / "forced.yaml"
    run.write_text((EXAMPLES / "quarter_car.yaml").read_text() + "forces:\n  - {column: f_N}\n")
    f = _sweep(tmp_path)
    f.write_text(f.read_text().replace(str(EXAMPLES / "quarter_car.yaml"), str(run)))
    with pytest.raises(SweepFileError, match=r"configuration 0 .*forces are not supported by the life engine"):
        payloads(load_spec(f), tmp_path)
    assert sweep.main([str(f), "--dry-run"]) == 2  # refused before the listing, so before any cluster
    assert "forces are not supported" in capsys.readouterr().err
    # evaluate: simulate takes the run as it is
    f.write_text(f.read_text().replace("out: res.parquet", "evaluate: simulate\nout: res.parquet"))
    assert len(payloads(load_spec(f), tmp_path)) == 4


def test_temperature_fade_is_a_parameter_the_engine_honours(tmp_path):
    """It was refused on the workers and written as a row holding only `error`; now life solves it."""
    f = _sweep(tmp_path)
    f.write_text(f.read_text().replace("parameters:\n", "parameters:\n"
                 "  effects.temperature_fade.alpha_per_K: {values: [0.003]}\n"
                 "  effects.temperature_fade.C_J_per_K: {values: [400]}\n"
                 "  effects.temperature_fade.G_W_per_K: {values: [2]}\n"))
    tasks = payloads(load_spec(f), tmp_path)
    assert len(tasks) == 4 and tasks[0]["run"]["effects"]["temperature_fade"]["alpha_per_K"] == 0.003


def test_a_failed_configuration_is_a_failure_retried_on_resume(tmp_path, monkeypatch, capsys):
    """Issue 26 item 3: reported with its error, counted as failed, no row, retried; exit 1 unless --keep-going."""
    import life.steady
    import life.sweep as sweep
    from life.mechanics import LifeError

    real = life.steady.run_life

    def refuses_900(run, program, settings=None, shortcut=True):
        if run.rig.damper.c_compression_Ns_per_m == 900:
            raise LifeError("planted: the engine refuses this damper")
        return real(run, program, settings, shortcut)

    monkeypatch.setattr(sweep, "make_client", _thread_cluster)
    monkeypatch.setattr(life.steady, "run_life", refuses_900)
    f = _sweep(tmp_path)
    assert sweep.main([str(f), "-q"]) == 1
    cap = capsys.readouterr()
    assert "2 computed, 2 failed" in cap.out
    failed = [line for line in cap.err.splitlines() if line.startswith("failed:")]
    assert len(failed) == 2 and all("900" in x and "LifeError: planted" in x for x in failed)
    rows = pq.read_table(tmp_path / "res.parquet").to_pylist()
    assert [r["in:rig.damper.c_compression_Ns_per_m"] for r in rows] == [600, 600]
    assert all("error" not in r for r in rows)
    # --keep-going: still reported, still no row, but exit 0; only the failed two are tried again
    assert sweep.main([str(f), "-q", "--keep-going"]) == 0
    cap = capsys.readouterr()
    assert "2 already done, 0 computed, 2 failed" in cap.out and "failed: configuration" in cap.err
    # the engine fixed: the resume computes exactly the failed configurations
    monkeypatch.setattr(life.steady, "run_life", real)
    assert sweep.main([str(f), "-q"]) == 0
    assert "2 already done, 2 computed, 0 failed" in capsys.readouterr().out
    assert len(pq.read_table(tmp_path / "res.parquet").to_pylist()) == 4


def test_rows_holding_an_error_from_earlier_versions_are_not_done(tmp_path):
    import pyarrow as pa

    from life.sweep import done_hashes, gather

    out = tmp_path / "old.parquet"
    pq.write_table(pa.Table.from_pylist([
        {"config_hash": "a", "config_index": 0, "error": ""},
        {"config_hash": "b", "config_index": 1, "error": "LifeError: temperature_fade"}]), out)
    assert done_hashes(out) == {"a"}
    assert gather(out) == 1
