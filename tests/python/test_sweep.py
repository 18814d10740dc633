"""Scenario sweeps (docs/SWEEP.md): the file format, the local and Ray
engines, resumption, error rows and a node dying mid-sweep.

The sweeps vary the sphere benchmark's obstacle position (4 × 3 = 12
variations, the fastest-trajectory stage off to keep the plans short). The
reference for every planned row is a plain loop over the same variations,
built by editing the benchmark's TOML text (not with the sweep code) and
planned with ``Scenario.plan(threads=1)``.
"""

import csv
import math
import os

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

import adjconf
from adjconf.cli import main
from adjconf.sweep_file import SweepError, load_sweep, parse_key_path, set_key_path, toml_dumps
from adjconf.sweep_run import TIMING_COLUMNS, read_table

XS = [0.46, 0.50, 0.54, 0.58]
YS = [-0.40, -0.36, -0.32]
SPHERE_LINE = "center = [0.54, -0.32, 0.57]"

SWEEP = {
    "name": "sphere-position",
    "base": "builtin:puma560_sphere",
    "options": {"fastest": False},
    "axis": [
        {"key": "obstacle[0].center[0]", "name": "x", "values": XS},
        {"key": "obstacle[0].center[1]", "name": "y", "values": YS},
    ],
}


def comparable(rows):
    """The table without the measured times (they differ run to run)."""
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


@pytest.fixture(scope="module")
def plain_loop():
    """(x, y) -> report or the exception's class name, by a plain loop."""
    text = adjconf.Scenario.builtin()["puma560_sphere"]
    assert SPHERE_LINE in text
    out = {}
    for x in XS:
        for y in YS:
            try:
                # The loader rejects a goal or start in collision.
                scenario = adjconf.Scenario.from_toml(text.replace(SPHERE_LINE, f"center = [{x!r}, {y!r}, 0.57]"))
                assert scenario.obstacles[0]["center"].tolist() == [x, y, 0.57]
                out[(x, y)] = scenario.plan(threads=1, fastest=False, progress=False).report
            except adjconf.errors.InfeasibleError as e:
                out[(x, y)] = type(e).__name__
    return out


@pytest.fixture(scope="module")
def local_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    result = adjconf.sweep(SWEEP, out, workers=2, progress=False)
    return result, read_table(out)


# ---------------------------------------------------------------------------
# The format


def test_key_paths():
    assert parse_key_path("obstacle[0].center[2]") == ["obstacle", 0, "center", 2]
    assert parse_key_path("robot.tau_max") == ["robot", "tau_max"]
    assert parse_key_path("task.weights.a") == ["task", "weights", "a"]
    for bad in ["", "a..b", "a[-1]", "a[x]", "[0]", "a.b[0", "1a"]:
        with pytest.raises(SweepError):
            parse_key_path(bad)
    doc = {"obstacle": [{"center": [1.0, 2.0, 3.0]}], "task": {}}
    set_key_path(doc, "obstacle[0].center[2]", 9.0)
    set_key_path(doc, "robot.tau_max", [1.0, 2.0])  # missing tables are created
    set_key_path(doc, "task.cells", [2, 2, 2])
    assert doc == {"obstacle": [{"center": [1.0, 2.0, 9.0]}], "task": {"cells": [2, 2, 2]},
                   "robot": {"tau_max": [1.0, 2.0]}}
    with pytest.raises(adjconf.errors.InvalidInputError, match=r"obstacle\[1\] does not exist"):
        set_key_path(doc, "obstacle[1].radius", 0.1)
    with pytest.raises(adjconf.errors.InvalidInputError, match="not a list"):
        set_key_path(doc, "task.cells[0][1]", 0)


def test_toml_dumps_round_trips_every_builtin_scenario():
    for name, text in adjconf.Scenario.builtin().items():
        doc = tomllib.loads(text)
        again = toml_dumps(doc)
        assert tomllib.loads(again) == doc, name
        a, b = adjconf.Scenario.from_toml(text), adjconf.Scenario.from_toml(again)
        assert a.name == b.name and len(a.obstacles) == len(b.obstacles)
        for oa, ob in zip(a.obstacles, b.obstacles):
            assert oa.keys() == ob.keys()
            for k in oa:
                assert str(oa[k]) == str(ob[k]), (name, k)
    tricky = {"s": 'quote " backslash \\ newline \n é', "f": [0.1, 1e-300, -0.0, 3.0], "b": True,
              "t": {"inline": {"a": 1}}, "rows": [{"k": 1, "sub": {"x": 2}}, {"k": 2}], "empty": []}
    assert tomllib.loads(toml_dumps(tricky)) == tricky


def test_expansion_product_linspace_range_and_random():
    grid = {"base": "builtin:puma560_sphere", "axis": [
        {"key": "obstacle[0].radius", "linspace": [0.05, 0.08, 4]},
        {"key": "task.cells[0]", "range": [2, 8, 2]},
    ]}
    s = load_sweep(grid)
    vs = s.variations()
    assert s.size() == len(vs) == 12
    # The last axis varies fastest; linspace includes both ends; range excludes stop.
    assert [v.values for v in vs[:4]] == [[0.05, 2], [0.05, 4], [0.05, 6], [0.06, 2]]
    assert [v.values[0] for v in vs[::3]] == pytest.approx([0.05, 0.06, 0.07, 0.08], abs=1e-15)
    assert len({v.id for v in vs}) == 12
    # Ids are stable: the same sweep loaded again gives the same ids.
    assert [v.id for v in load_sweep(grid).variations()] == [v.id for v in vs]
    doc = tomllib.loads(vs[5].text)
    assert doc["obstacle"][0]["radius"] == vs[5].values[0] and doc["task"]["cells"] == [vs[5].values[1], 3, 3]

    spec = {"base": "builtin:puma560_sphere", "samples": 50, "seed": 7, "axis": [
        {"key": "obstacle[0].center[0]", "uniform": [0.4, 0.6]},
        {"key": "task.cells", "values": [[4, 3, 3], [2, 2, 2]]},
    ]}
    a, b = load_sweep(spec).variations(), load_sweep(spec).variations()
    c = load_sweep(dict(spec, seed=8)).variations()
    assert [v.values for v in a] == [v.values for v in b] != [v.values for v in c]
    assert all(0.4 <= v.values[0] <= 0.6 for v in a)
    assert {tuple(v.values[1]) for v in a} == {(4, 3, 3), (2, 2, 2)}


@pytest.mark.parametrize("spec, match", [
    ({"axis": [{"key": "task.goal", "values": [1]}]}, "base"),
    ({"base": "builtin:nope", "axis": [{"key": "a", "values": [1]}]}, "unknown built-in"),
    ({"base": "builtin:puma560_sphere"}, "at least one"),
    ({"base": "builtin:puma560_sphere", "axes": []}, "axes: unknown key"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "value": [1]}]}, r"axis\[0\].value: unknown key"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "values": []}]}, "non-empty"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "values": [1], "linspace": [0, 1, 2]}]},
     "exactly one"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "uniform": [0, 1]}]}, "only with samples"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "range": [0, 1, 0]}]}, "step"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "linspace": [0, 1, 0]}]}, "count"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a b", "values": [1]}]}, "axis key"),
    ({"base": "builtin:puma560_sphere", "axis": [{"key": "a", "values": list(range(1001))},
                                                 {"key": "b", "values": list(range(1001))}]}, "more than"),
    ({"base": "builtin:puma560_sphere", "kind": "rrt", "axis": [{"key": "a", "values": [1]}]}, "kind"),
])
def test_malformed_sweeps_raise_naming_the_key(spec, match):
    with pytest.raises(SweepError, match=match):
        load_sweep(spec)


def test_sweep_file_and_relative_base(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "sphere.toml").write_text(adjconf.Scenario.builtin()["puma560_sphere"])
    (tmp_path / "s.toml").write_text('base = "scenes/sphere.toml"\n[[axis]]\nkey = "task.goal[0]"\n'
                                     'values = [-0.1, -0.2]\n')
    s = load_sweep(tmp_path / "s.toml")
    assert s.name == "s" and s.kind == "plan" and s.base_dir == str(tmp_path / "scenes")
    with pytest.raises(adjconf.errors.ParseError, match="missing.toml"):
        load_sweep({"base": "missing.toml", "axis": [{"key": "a", "values": [1]}]}, base_dir=str(tmp_path))


# ---------------------------------------------------------------------------
# The local engine


def test_local_sweep_rows_are_the_plain_loops_reports(local_table, plain_loop, tmp_path):
    result, table = local_table
    assert result.planned == 12 and result.skipped == 0 and len(result.rows) == 12
    assert [r["index"] for r in result.rows] == list(range(12))
    planned = 0
    for row in result.rows:
        expected = plain_loop[(row["x"], row["y"])]
        if isinstance(expected, str):
            assert row["status"] == "infeasible" and expected in row["error"]
            continue
        planned += 1
        assert row["status"] == ("ok" if expected["goal_reached"] else "no path")
        for key in ("goal_reached", "attempts", "converged", "nodes", "nodes_configured", "connections",
                    "path_edges", "path_time", "smoothed_path_time", "fastest_time", "convergence_percent"):
            assert row[key] == expected[key], key
        # The report and the variation's scenario are written beside the table.
        report_path = os.path.join(result.out, row["report"])
        assert os.path.exists(report_path)
        scenario = adjconf.Scenario.load(report_path.replace(".json", ".toml"))
        assert scenario.obstacles[0]["center"].tolist() == [row["x"], row["y"], 0.57]
    assert planned >= 6  # most positions leave the goal free
    # The CSV and the Parquet file hold the same rows.
    import pyarrow.parquet as pq

    parquet = pq.read_table(result.parquet).to_pylist()
    assert [p["id"] for p in parquet] == [r["id"] for r in result.rows]
    for p, r in zip(parquet, result.rows):
        for k, v in r.items():
            assert (v == p[k]) or (isinstance(v, float) and math.isnan(v) and math.isnan(p[k])), k
    assert sorted(os.path.basename(p) for p in result.plots) == ["heatmap_fastest_time.png", "heatmap_feasible.png"]


@pytest.mark.parametrize("workers", [2, 1])  # a pool, and the rows planned in this process
def test_resume_after_interruption(local_table, tmp_path, workers):
    class Interrupted(Exception):
        pass

    def stop_after_three(state):
        if state["done"] == 3:
            raise Interrupted()

    with pytest.raises(Interrupted):
        adjconf.sweep(SWEEP, tmp_path, workers=workers, progress=stop_after_three)
    with open(tmp_path / "results.csv", newline="") as f:
        first = list(csv.DictReader(f))
    assert len(first) == 3
    # A torn last line, as a kill during a write leaves it.
    with open(tmp_path / "results.csv", "a") as f:
        f.write("7,abc,0.5")
    result = adjconf.sweep(SWEEP, tmp_path, workers=workers, progress=False)
    assert result.skipped == 3 and result.planned == 9
    table = read_table(tmp_path)
    assert comparable(table) == comparable(local_table[1])
    # The three finished rows were kept, not planned again (same measured times).
    seconds = {r["id"]: r["seconds"] for r in table}
    assert all(seconds[r["id"]] == r["seconds"] for r in first)
    # A third run has nothing left to do.
    again = adjconf.sweep(SWEEP, tmp_path, workers=workers, progress=False, plots=False)
    assert again.planned == 0 and again.skipped == 12


def test_bad_variations_become_error_rows(tmp_path):
    spec = {"base": "builtin:puma560_sphere", "options": {"fastest": False}, "axis": [
        {"key": "task.cells", "values": [[0, 3, 3], "three", [4, 3, 3]]},
        {"key": "obstacle[1].radius", "values": [0.1]},
    ]}
    result = adjconf.sweep(spec, tmp_path / "a", workers=1, progress=False)
    assert [r["status"] for r in result.rows] == ["error"] * 3
    assert all("obstacle[1] does not exist" in r["error"] for r in result.rows)

    spec["axis"] = spec["axis"][:1] + [{"key": "task.r_min", "values": [0.16]}]
    result = adjconf.sweep(spec, tmp_path / "b", workers=2, progress=False)
    assert [r["status"] for r in result.rows] == ["error", "error", "ok"]
    assert "cells" in result.rows[0]["error"] and "cells" in result.rows[1]["error"]
    assert result.failed == 2 and result.rows[2]["goal_reached"] is True
    # The command line: exit 1 when a row is an error, the table written all the same.
    assert main(["sweep", str(_write_sweep(tmp_path, spec)), "--out", str(tmp_path / "c"), "--no-plots",
                 "--workers", "1"]) == 1
    assert [r["status"] for r in read_table(tmp_path / "c")] == ["error", "error", "ok"]


def _write_sweep(folder, spec):
    path = folder / "sweep.toml"
    path.write_text(toml_dumps(spec))
    return path


def test_sweep_refuses_another_sweeps_folder(tmp_path, local_table):
    other = dict(SWEEP, axis=[{"key": "obstacle[0].radius", "values": [0.08]}])
    with pytest.raises(SweepError, match="another sweep"):
        adjconf.sweep(other, local_table[0].out, progress=False)
    # Same columns, other variations (the options changed every id).
    with pytest.raises(SweepError, match="12 row.s. are not variations of this sweep"):
        adjconf.sweep(dict(SWEEP, options={}), local_table[0].out, progress=False)
    (tmp_path / "file").write_text("")
    with pytest.raises(SweepError, match="not a folder"):
        adjconf.sweep(SWEEP, tmp_path / "file", progress=False)
    with pytest.raises(SweepError, match="metric"):
        adjconf.sweep(SWEEP, tmp_path / "m", progress=False, metric="status")


# ---------------------------------------------------------------------------
# Ray


def test_ray_gives_the_local_table(local_table, tmp_path):
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    result = adjconf.sweep(SWEEP, tmp_path, backend="ray", workers=2, chunk=2, progress=False, plots=False)
    assert not ray.is_initialized()  # the sweep shut down the instance it started
    assert result.planned == 12
    assert comparable(read_table(tmp_path)) == comparable(local_table[1])


def test_ray_cluster_with_a_node_killed_halfway(local_table, tmp_path):
    ray = pytest.importorskip("ray")
    from ray.cluster_utils import Cluster

    # The head schedules nothing; two worker nodes of one CPU plan.
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    victim = cluster.add_node(num_cpus=1)
    cluster.add_node(num_cpus=1)
    killed_at = []
    try:
        ray.init(address=cluster.address, log_to_driver=False)
        cluster.wait_for_nodes()

        def kill_halfway(state):
            if state["done"] == 6 and not killed_at:
                cluster.remove_node(victim, allow_graceful=False)
                killed_at.append(state["done"])

        result = adjconf.sweep(SWEEP, tmp_path, backend="ray", chunk=1, progress=kill_halfway, plots=False)
        # Its processes are gone: the plan it was running when it died ran again on the other node.
        assert killed_at == [6] and not victim.any_processes_alive()
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert result.planned == 12
    assert comparable(read_table(tmp_path)) == comparable(local_table[1])


def test_values_added_to_an_axis_keep_the_finished_rows(tmp_path):
    # Goals in collision: every row is "infeasible" at load, nothing to plan.
    spec = {"base": "builtin:puma560_sphere", "axis": [
        {"key": "obstacle[0].center[0]", "name": "x", "values": [0.62, 0.66]},
        {"key": "obstacle[0].center[1]", "name": "y", "values": [-0.26]},
    ]}
    first = adjconf.sweep(spec, tmp_path, workers=1, progress=False, plots=False)
    assert [r["status"] for r in first.rows] == ["infeasible"] * 2
    spec["axis"][0]["values"] = [0.58, 0.62, 0.66]
    second = adjconf.sweep(spec, tmp_path, workers=1, progress=False, plots=False)
    assert second.skipped == 2 and second.planned == 1
    table = read_table(tmp_path)
    assert [(r["index"], r["x"]) for r in table] == [("0", "0.58"), ("1", "0.62"), ("2", "0.66")]
    assert {r["id"]: r["seconds"] for r in table if r["x"] != "0.58"} == {
        r["id"]: repr(r["seconds"]) for r in first.rows}


def test_cm_task_sweep_row_is_the_direct_plan(tmp_path):
    from adjconf import cmspace

    options = {"starts": 1, "budget": 100}
    spec = {"base": "builtin:doggett_table", "options": options, "axis": [
        {"key": "cm_task.duration", "values": [1.0, -1.0]},
    ]}
    result = adjconf.sweep(spec, tmp_path, workers=2, progress=False)
    ok, bad = result.rows
    assert bad["status"] == "error" and "duration" in bad["error"]
    direct = cmspace.plan(adjconf.Scenario.from_toml(adjconf.Scenario.builtin()["doggett_table"]), options=options)
    assert ok["status"] == "ok" and ok["feasible"] is True and ok["best"] == direct.best.name
    assert ok["peak_force"] == direct.best.peak_force
    for s in direct.strategies:
        got = ok[f"peak_force_{s.name.replace('-', '_')}"]
        assert got == s.peak_force or (math.isnan(got) and math.isnan(s.peak_force)), s.name
    assert [os.path.basename(p) for p in result.plots] == ["line_peak_force.png"]


def test_one_worker_plans_in_this_process_and_gives_the_pools_table(local_table, tmp_path):
    import multiprocessing

    children = []
    result = adjconf.sweep(SWEEP, tmp_path, workers=1,
                           progress=lambda state: children.append(len(multiprocessing.active_children())))
    assert children == [0] * 13  # the first line, then one per row: no worker process
    assert result.planned == 12
    assert comparable(read_table(tmp_path)) == comparable(local_table[1])
    import pyarrow.parquet as pq

    assert [p["id"] for p in pq.read_table(result.parquet).to_pylist()] == [r["id"] for r in result.rows]
    assert sorted(os.path.basename(p) for p in result.plots) == ["heatmap_fastest_time.png", "heatmap_feasible.png"]


def test_a_killed_local_worker_is_an_error_and_the_rerun_completes(tmp_path):
    import multiprocessing
    import signal

    spec = dict(SWEEP, axis=[{"key": "obstacle[0].center[0]", "name": "x", "values": [0.40, 0.44, 0.48, 0.52]},
                             {"key": "obstacle[0].center[1]", "name": "y", "values": [-0.46]}])

    def kill_the_workers(state):
        if state["done"] == 1:
            for child in multiprocessing.active_children():
                os.kill(child.pid, signal.SIGKILL)

    with pytest.raises(SweepError, match="a worker process died"):
        adjconf.sweep(spec, tmp_path, workers=2, progress=kill_the_workers, plots=False)
    # The first row, and the other worker's if it finished at the same time.
    kept = len(read_table(tmp_path))
    assert 1 <= kept <= 2
    result = adjconf.sweep(spec, tmp_path, workers=2, progress=False, plots=False)
    assert result.skipped == kept and result.planned == 4 - kept
    assert [r["status"] for r in result.rows] == ["ok"] * 4


@pytest.mark.parametrize("workers", [1, 2])  # planned in the CLI's process, and by a pool
def test_ctrl_c_of_a_cli_sweep_keeps_the_rows_and_the_rerun_completes(local_table, tmp_path, workers):
    import signal
    import subprocess
    import sys
    import time

    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text(toml_dumps(SWEEP))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "adjconf", "sweep", str(sweep_file), "--out", str(out), "--workers", str(workers)]
    # SIGINT as the default action in the child: a suite started in the
    # background inherits it ignored (see test_robustness).
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and child.poll() is None:
        if (out / "results.csv").exists() and len(read_table(out)) >= 2:
            break
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    kept = len(read_table(out))
    assert 2 <= kept < 12
    assert os.path.exists(out / "results.parquet")  # written from the rows finished
    result = adjconf.sweep(sweep_file, out, workers=workers, progress=False, plots=False)
    assert result.skipped == kept and result.planned == 12 - kept
    assert comparable(read_table(out)) == comparable(local_table[1])
