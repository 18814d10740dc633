"""Planning every variation of a sweep and writing the results table.

:func:`sweep` runs on a local process pool by default (``forkserver``
workers with adjconf preloaded, ``spawn`` where there is no fork server;
each planning with one thread; with one worker, in this process) or on Ray (``backend="ray"``: one Ray task
per chunk of variations, retried by Ray when its worker or node dies,
results streamed back to the driver with ``ray.wait``). Either way the
driver alone writes ``DIR/results.csv``, one row as each variation
finishes, with the full report beside it in ``DIR/reports/ID.json`` (and
the variation's scenario in ``DIR/reports/ID.toml``); ``results.parquet``
(when pyarrow is installed) and the summary plots are written from the
whole table at the end. A rerun on the same folder plans only the
variations whose ``id`` is not in the table yet. See docs/SWEEP.md.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Generator, List, Optional, Sequence, Tuple, Union

from adjconf._json import json_safe
from adjconf.errors import InfeasibleError, InvalidInputError
from adjconf.sweep_file import Sweep, SweepError, Variation, load_sweep

__all__ = ["PLAN_COLUMNS", "CM_COLUMNS", "TIMING_COLUMNS", "SweepResult", "read_table", "sweep"]

# The report's columns, with their types, for each kind of task. Every row
# starts with ``index`` and ``id``, then the axes, then these.
PLAN_COLUMNS: List[Tuple[str, type]] = [
    ("status", str),
    ("error", str),
    ("goal_reached", bool),
    ("convergence_percent", float),
    ("attempts", int),
    ("converged", int),
    ("nodes", int),
    ("nodes_configured", int),
    ("connections", int),
    ("path_edges", int),
    ("path_time", float),
    ("smoothed_path_time", float),
    ("fastest_time", float),
    ("planning_seconds", float),
    ("time_limit_reached", bool),
    ("smoothing_status", str),
    ("fastest_status", str),
    ("seconds", float),
    ("cpu_seconds", float),
    ("report", str),
]
_CM_STRATEGIES = ("elbow-up", "elbow-down", "inner", "outer")
CM_COLUMNS: List[Tuple[str, type]] = (
    [("status", str), ("error", str), ("feasible", bool), ("best", str), ("peak_force", float)]
    + [(f"peak_force_{s.replace('-', '_')}", float) for s in _CM_STRATEGIES]
    + [("seconds", float), ("cpu_seconds", float), ("report", str)]
)
#: Columns that are measured times: they differ between two runs of the
#: same sweep; every other column is a function of the variation.
TIMING_COLUMNS = ("planning_seconds", "seconds", "cpu_seconds")

_CSV = "results.csv"
_PARQUET = "results.parquet"
_REPORTS = "reports"


# ---------------------------------------------------------------------------
# Worker side: plan one chunk of variations (runs in a pool or Ray process)


def _init_worker() -> None:
    # One thread per worker process: the pool has one process per core.
    for var in ("RAYON_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def _init_pool_worker() -> None:
    _init_worker()
    # Ctrl-C reaches the whole process group: the default action ends a
    # worker at once, inside a plan too (a Python handler would only run
    # after the plan returned), and prints no traceback per worker.
    signal.signal(signal.SIGINT, signal.SIG_DFL)



def _plan_adjacent(scenario: Any, options: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    plan = scenario.plan(**{"threads": 1, **options, "progress": False})
    r = plan.report
    fields = {k: r[k] for k, _ in PLAN_COLUMNS if k in r}
    fields["status"] = "ok" if r["goal_reached"] else "no path"
    report = dict(r)
    report["scenario"] = scenario.name
    report["path"] = plan.path
    report["path_edge_times"] = plan.path_edge_times
    report["smoothed_knot_times"] = plan.smoothed_knot_times
    report["smoothing"] = plan.smoothing
    report["fastest"] = plan.fastest
    report["failed_attempts"] = [
        {k: a[k] for k in ("from", "to", "level", "status", "iterations")} for a in plan.attempts if not a["converged"]
    ]
    return fields, report


def _plan_cm(scenario: Any, options: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    from adjconf import cmspace

    result = cmspace.plan(scenario, options=options or None)
    best = result.best
    fields: Dict[str, Any] = {
        "status": "ok" if best is not None else "infeasible",
        "feasible": best is not None,
        "best": best.name if best is not None else "",
        "peak_force": best.peak_force if best is not None else float("nan"),
    }
    for s in result.strategies:
        fields[f"peak_force_{s.name.replace('-', '_')}"] = s.peak_force
    report = result.summary()
    report["scenario"] = scenario.name
    return fields, report


def _plan_chunk(kind: str, options: Dict[str, Any], tasks: List[Tuple[int, str, str]]) -> List[Tuple[int, Dict[str, Any], Optional[str]]]:
    """Plans ``tasks`` (``(index, scenario TOML, base folder)``) in a worker
    process (a pool's or Ray's) and returns ``(index, row fields, report
    JSON text or None)`` for each. An exception of a variation (it does not
    load, or its plan fails) becomes its row's ``error``; only the process
    dying ends the chunk."""
    _init_worker()
    return _plan_tasks(kind, options, tasks)


def _plan_tasks(kind: str, options: Dict[str, Any], tasks: List[Tuple[int, str, str]]) -> List[Tuple[int, Dict[str, Any], Optional[str]]]:
    """:func:`_plan_chunk`'s work, in whichever process calls it."""
    import adjconf

    out = []
    for index, text, base_dir in tasks:
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            scenario = adjconf.Scenario.from_toml(text, base_dir)
            fields, report = (_plan_cm if kind == "cm" else _plan_adjacent)(scenario, options)
            report_text: Optional[str] = json.dumps(json_safe(report), indent=1)
        except InfeasibleError as e:
            # A task without a solution (a goal in collision) is a result.
            fields, report_text = {"status": "infeasible", "error": f"{type(e).__name__}: {e}"}, None
        except Exception as e:  # noqa: BLE001 - a bad variation is a row, not a crash
            fields, report_text = {"status": "error", "error": f"{type(e).__name__}: {e}"}, None
        fields["seconds"] = time.perf_counter() - t0
        fields["cpu_seconds"] = time.process_time() - c0
        out.append((index, fields, report_text))
    return out


# ---------------------------------------------------------------------------
# Driver side: the table


def _axis_cell(value: Any) -> Any:
    """An axis value as a table cell: scalars as they are, lists and tables as JSON."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return json.dumps(value, separators=(",", ":"))


def _csv_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _parse(text: str, kind: type) -> Any:
    if text == "":
        return float("nan") if kind is float else None
    if kind is bool:
        if text not in ("True", "False"):
            raise ValueError(text)
        return text == "True"
    return kind(text)


@dataclass
class SweepResult:
    """What :func:`sweep` did: ``rows`` (one dict per variation, in
    expansion order, typed), how many were ``planned`` now and ``skipped``
    (already in the table), how many ``failed`` (status other than ``ok``),
    and the files written."""

    out: str
    columns: List[str]
    rows: List[Dict[str, Any]]
    planned: int
    skipped: int
    failed: int
    csv: str
    parquet: Optional[str]
    plots: List[str] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)


class _Table:
    """``results.csv``, appended one row at a time (flushed), and the rows
    in memory. Opening it keeps the finished rows of the same sweep and
    drops a torn last line of an interrupted run."""

    def __init__(self, out: str, sweep: Sweep, variations: Sequence[Variation]) -> None:
        self.axis_names = [a.name for a in sweep.axes]
        report_columns = CM_COLUMNS if sweep.kind == "cm" else PLAN_COLUMNS
        self.types: Dict[str, type] = dict(report_columns)
        self.columns = ["index", "id"] + self.axis_names + [c for c, _ in report_columns]
        overlap = set(self.axis_names) & (set(self.types) | {"index", "id"})
        if overlap:
            raise SweepError(f"axis name: {', '.join(sorted(overlap))} is a column of the results; name the axis")
        self.path = os.path.join(out, _CSV)
        self.by_id = {v.id: v for v in variations}
        self.rows: Dict[int, Dict[str, Any]] = {}
        if os.path.exists(self.path):
            self._resume()
        fresh = not os.path.exists(self.path)
        self.file = open(self.path, "a", newline="", encoding="utf-8")
        self.writer = csv.writer(self.file)
        if fresh:
            self.writer.writerow(self.columns)
            self.file.flush()

    def _resume(self) -> None:
        with open(self.path, newline="", encoding="utf-8") as f:
            text = f.read()
        # Every row is written with its line end last: a file that does not
        # end with one ends with the torn row of an interrupted write.
        if not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]
        lines: List[List[str]] = []
        try:
            for cells in csv.reader(io.StringIO(text, newline="")):
                lines.append(cells)
        except csv.Error:
            pass  # what is left of a torn row: an unterminated quote
        if lines and lines[0] != self.columns:
            raise SweepError(
                f"{self.path}: holds the table of another sweep (its columns differ); choose another output folder"
            )
        foreign = 0
        for cells in lines[1:]:
            if len(cells) != len(self.columns):
                continue  # a torn row cut inside a quoted message
            record = dict(zip(self.columns, cells))
            variation = self.by_id.get(record["id"])
            if variation is None:
                foreign += 1
                continue
            try:
                self.rows[variation.index] = self._typed(variation, record)
            except ValueError as e:
                raise SweepError(f"{self.path}: the row of variation {record['id']} does not parse ({e}); "
                                 "the table was edited: remove that row to plan it again") from None
        if foreign:
            raise SweepError(
                f"{self.path}: {foreign} row(s) are not variations of this sweep (its base scenario, options "
                "or values changed); choose another output folder, or remove the table to start over"
            )
        # Rewrite without a torn line, with the rows' current indices (values
        # added to an axis move the old variations), atomically.
        tmp = self.path + ".tmp"
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(self.columns)
            w.writerows([_csv_text(row[c]) for c in self.columns] for _, row in sorted(self.rows.items()))
        os.replace(tmp, self.path)

    def _typed(self, variation: Variation, record: Dict[str, str]) -> Dict[str, Any]:
        row: Dict[str, Any] = {"index": variation.index, "id": variation.id}
        for name, value in zip(self.axis_names, variation.values):
            row[name] = _axis_cell(value)
        for c, kind in self.types.items():
            row[c] = _parse(record[c], kind)
        return row

    def add(self, variation: Variation, fields: Dict[str, Any], report: str) -> Dict[str, Any]:
        row: Dict[str, Any] = {"index": variation.index, "id": variation.id}
        for name, value in zip(self.axis_names, variation.values):
            row[name] = _axis_cell(value)
        for c, kind in self.types.items():
            v = fields.get(c)
            row[c] = (float("nan") if v is None else float(v)) if kind is float else v
        row["report"] = report or None
        self.writer.writerow([_csv_text(row[c]) for c in self.columns])
        self.file.flush()
        self.rows[variation.index] = row
        return row

    def close(self) -> None:
        self.file.close()

    def sorted_rows(self) -> List[Dict[str, Any]]:
        return [self.rows[i] for i in sorted(self.rows)]


def read_table(out: str) -> List[Dict[str, str]]:
    """The rows of ``DIR/results.csv`` as dicts of strings, sorted by index."""
    with open(os.path.join(out, _CSV), newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return sorted(rows, key=lambda r: int(r["index"]))


def _write_report(out: str, variation: Variation, report_text: Optional[str]) -> str:
    """Writes the variation's scenario and report (atomically, before its row)."""
    folder = os.path.join(out, _REPORTS)
    toml_path = os.path.join(folder, f"{variation.id}.toml")
    if variation.text is not None:
        with open(toml_path + ".tmp", "w", encoding="utf-8") as f:
            f.write(variation.text)
        os.replace(toml_path + ".tmp", toml_path)
    if report_text is None:
        return ""
    rel = os.path.join(_REPORTS, f"{variation.id}.json")
    path = os.path.join(out, rel)
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.write(report_text)
    os.replace(path + ".tmp", path)
    return rel


def _write_parquet(path: str, columns: List[str], rows: List[Dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = {}
    for c in columns:
        values = [r.get(c) for r in rows]
        present = [v for v in values if v is not None]
        if present and all(isinstance(v, bool) for v in present):
            arrays[c] = pa.array(values, type=pa.bool_())
        elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
            arrays[c] = pa.array(values, type=pa.int64())
        elif present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
            arrays[c] = pa.array([None if v is None else float(v) for v in values], type=pa.float64())
        else:
            arrays[c] = pa.array([None if v is None else str(v) for v in values], type=pa.string())
    tmp = path + ".tmp"
    pq.write_table(pa.table(arrays), tmp)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------
# Progress


class _Progress:
    """``done/total, failures, rate, time left`` on one stderr line (or a
    callable that gets the same numbers as a dict)."""

    def __init__(self, how: Union[bool, Callable[[Dict[str, Any]], None]], total: int, done: int, failed: int) -> None:
        self.how = how
        self.total = total
        self.done = done
        self.failed = failed
        self.start_done = done
        self.t0 = time.perf_counter()

    def row(self, row: Dict[str, Any]) -> None:
        self.done += 1
        self.failed += row["status"] != "ok"
        self.show()

    def show(self) -> None:
        if not self.how:
            return
        elapsed = time.perf_counter() - self.t0
        now = self.done - self.start_done
        rate = now / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        state = {"done": self.done, "total": self.total, "failed": self.failed, "rate": rate,
                 "seconds_left": left, "elapsed": elapsed}
        if callable(self.how):
            self.how(state)
            return
        left_text = "?" if not math.isfinite(left) else (f"{left:.0f} s" if left < 120 else f"{left / 60:.1f} min")
        sys.stderr.write(f"\rsweep: {self.done}/{self.total} done, {self.failed} failed, "
                         f"{rate:.2f} plans/s, {left_text} left   ")
        sys.stderr.flush()

    def end(self) -> None:
        if self.how is True:
            sys.stderr.write("\n")
            sys.stderr.flush()


# ---------------------------------------------------------------------------
# Backends: both yield (index, fields, report text) as variations finish


Task = Tuple[int, str, str]


def _chunks(tasks: List[Task], size: int) -> List[List[Task]]:
    return [tasks[i:i + size] for i in range(0, len(tasks), size)]


def _run_in_process(kind: str, options: Dict[str, Any], tasks: List[Task]) -> Generator[Any, None, None]:
    """One worker: the variations are planned here, one at a time, each row
    yielded (and so written) as it finishes. No process to start and no
    adjconf to import again: a pool of one process would plan the same
    variations one after the other, with the same ``threads = 1``."""
    for task in tasks:
        yield from _plan_tasks(kind, options, [task])


def _pool_context() -> Any:
    """``forkserver`` where the OS has it (Linux, macOS), with this module
    preloaded: the server (a fresh interpreter, like a ``spawn`` worker)
    imports adjconf once and every worker is a fork of it, so N workers
    cost one import instead of N. ``spawn`` elsewhere. Neither forks this
    process, whose threads (the extension's, the caller's) a fork would
    not carry. The main script is not preloaded: the workers import it, as
    ``spawn`` workers do."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    # Read when the server starts (the first pool of this process); a
    # server already running keeps its list.
    context.set_forkserver_preload([__name__])
    return context


def _run_local(kind: str, options: Dict[str, Any], chunks: List[List[Task]], workers: int) -> Generator[Any, None, None]:
    # Imported here: a sweep in this process, and a plain `import adjconf`,
    # need none of it.
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context(), initializer=_init_pool_worker)
    interrupted = True
    try:
        pending = {pool.submit(_plan_chunk, kind, options, c) for c in chunks}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                try:
                    chunk_results = fut.result()
                except BrokenProcessPool as e:
                    raise SweepError(
                        f"a worker process died ({e}); the rows finished so far are in the table: rerun the "
                        "sweep on the same folder to plan the others. (If no row was planned: workers are "
                        "started with 'forkserver' or 'spawn' and import the main script, so a script must "
                        "call adjconf.sweep under `if __name__ == \"__main__\":`.)"
                    ) from None
                yield from chunk_results
        interrupted = False
    finally:
        pool.shutdown(wait=not interrupted, cancel_futures=True)


def _run_ray(kind: str, options: Dict[str, Any], tasks: List[Task], chunk: Optional[int], workers: Optional[int],
             address: Optional[str], max_retries: int, lost: List[str]) -> Generator[Any, None, None]:
    try:
        import ray
    except ImportError:
        raise InvalidInputError("backend 'ray': ray is not installed (pip install 'adjconf[ray]')") from None
    started = False
    if not ray.is_initialized():
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        started = True
    try:
        # About four tasks per CPU (so the last ones do not leave CPUs
        # idle), at most 8 variations each (what a retry repeats).
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        size = chunk or max(1, min(8, len(tasks) // (4 * cpus)))
        remote = ray.remote(num_cpus=1, max_retries=max_retries)(_plan_chunk)
        pending = {remote.remote(kind, options, c): c for c in _chunks(tasks, size)}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                done_chunk = pending.pop(ref)
                try:
                    results = ray.get(ref)
                except ray.exceptions.RayError as e:
                    # Ray has retried the task max_retries times; leave its
                    # rows out so that a rerun plans them again.
                    lost.append(f"variations {', '.join(str(t[0]) for t in done_chunk)}: {type(e).__name__}")
                    continue
                yield from results
    finally:
        if started:
            ray.shutdown()


# ---------------------------------------------------------------------------
# Plots


def _numeric_axes(sweep: Sweep, rows: List[Dict[str, Any]]) -> List[str]:
    out = []
    for a in sweep.axes:
        vals = [r[a.name] for r in rows]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out.append(a.name)
    return out


def _plots(out: str, sweep: Sweep, rows: List[Dict[str, Any]], metric: str, notes: List[str]) -> List[str]:
    if not rows:
        return []
    numeric = _numeric_axes(sweep, rows)
    if len(numeric) not in (1, 2) or len(numeric) != len(sweep.axes):
        notes.append(f"plots: skipped (they need one or two axes, all numeric; this sweep has {len(sweep.axes)} "
                     f"axes, {len(numeric)} numeric)")
        return []
    # The object API with the Agg canvas: no pyplot (its import and backend
    # selection cost more than drawing the plots), no global figure state.
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def figure(right: float) -> Any:
        # Fixed margins (inches of a 7 x 5 figure: tick labels and an axis
        # name left and below, the title above, a colorbar's labels to the
        # right): a layout engine measures every text first, which costs
        # as much as drawing the figure.
        fig = Figure(figsize=(7, 5), dpi=110)
        fig.subplots_adjust(left=1.05 / 7, right=1 - right / 7, bottom=0.6 / 5, top=1 - 0.4 / 5)
        return fig

    def save(fig: Any, path: str) -> None:
        FigureCanvasAgg(fig)  # attaches itself to the figure
        # zlib level 1: two thirds of the default level's (6) encoding time
        # (18 against 28 ms for a 770 x 550 heat map), the same pixels, a
        # file a quarter larger.
        fig.savefig(path, pil_kwargs={"compress_level": 1})

    def value(r: Dict[str, Any]) -> float:
        v = r.get(metric)
        return float(v) if isinstance(v, (int, float)) and r["status"] == "ok" else float("nan")

    written = []
    folder = os.path.join(out, "plots")
    os.makedirs(folder, exist_ok=True)
    if len(numeric) == 1:
        x = numeric[0]
        pts = sorted(rows, key=lambda r: r[x])
        xv = np.array([r[x] for r in pts], dtype=float)
        fig = figure(right=0.25)
        a1, a2 = fig.subplots(2, 1, sharex=True)
        a1.plot(xv, [value(r) for r in pts], "o-")
        a1.set_ylabel(metric)
        a2.step(xv, [1.0 if r["status"] == "ok" else 0.0 for r in pts], "o-", where="mid")
        a2.set_ylabel("feasible (status ok)")
        a2.set_xlabel(x)
        a1.set_title(f"{sweep.name}: {metric} by {x}")
        path = os.path.join(folder, f"line_{metric}.png")
        save(fig, path)
        return [path]
    x, y = numeric
    xs = sorted({r[x] for r in rows})
    ys = sorted({r[y] for r in rows})
    for name, fn, cmap in [(metric, value, "viridis"),
                           ("feasible", lambda r: 1.0 if r["status"] == "ok" else 0.0, "RdYlGn")]:
        fig = figure(right=0.15)
        ax = fig.subplots()
        im: Any
        if sweep.samples is None:
            grid = np.full((len(ys), len(xs)), np.nan)
            for r in rows:
                grid[ys.index(r[y]), xs.index(r[x])] = fn(r)
            # Cell edges halfway between values: listed values need not be evenly spaced.
            im = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(grid), cmap=cmap,
                               vmin=0.0 if name == "feasible" else None, vmax=1.0 if name == "feasible" else None)
        else:
            im = ax.scatter([r[x] for r in rows], [r[y] for r in rows], c=[fn(r) for r in rows], cmap=cmap)
        fig.colorbar(im, ax=ax, label=name)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"{sweep.name}: {name}")
        path = os.path.join(folder, f"heatmap_{name}.png")
        save(fig, path)
        written.append(path)
    return written


def _edges(values: List[float]) -> List[float]:
    """Cell edges around sorted values: halfway between neighbours, half a
    gap beyond the ends (a single value gets a cell of width 1)."""
    if len(values) == 1:
        return [values[0] - 0.5, values[0] + 0.5]
    mids = [(a + b) / 2 for a, b in zip(values, values[1:])]
    return [values[0] - (mids[0] - values[0])] + mids + [values[-1] + (values[-1] - mids[-1])]


# ---------------------------------------------------------------------------
# The entry point


def sweep(
    spec: Union[str, "os.PathLike[str]", Dict[str, Any], Sweep],
    out: Union[str, "os.PathLike[str]"],
    *,
    backend: str = "local",
    workers: Optional[int] = None,
    address: Optional[str] = None,
    chunk: Optional[int] = None,
    max_retries: int = 3,
    progress: Union[bool, Callable[[Dict[str, Any]], None]] = True,
    plots: bool = True,
    metric: Optional[str] = None,
) -> SweepResult:
    """Plans every variation of a sweep and writes its results table.

    ``spec``: a sweep file path, the dict it parses to, or a
    :class:`~adjconf.sweep_file.Sweep`. ``out``: the output folder; a folder
    that already holds this sweep's ``results.csv`` is resumed (finished
    variations are skipped). ``backend``: ``"local"`` (a process pool of
    ``workers`` processes, default one per core; with one worker the
    variations are planned in this process, no pool) or ``"ray"`` (Ray at
    ``address``, default a new local instance with ``workers`` CPUs, or the
    instance this process is already connected to); ``chunk`` variations
    per task (default 1 locally; on Ray about four tasks per CPU, at most
    8 variations each); ``max_retries``: Ray's retries of a task whose
    worker died. ``progress``: a stderr line, ``False``, or a callable that
    gets ``{done, total, failed, rate, seconds_left, elapsed}`` after every
    row. ``metric``: the column the plots show (default the sweep file's
    ``metric``, else ``fastest_time``, or ``peak_force`` for CM tasks).

    Each worker plans with one thread (``threads = 1`` unless the sweep's
    ``[options]`` sets ``threads``). Local workers are started with
    ``forkserver`` (or ``spawn``) and import the main script: a script must call ``sweep``
    under ``if __name__ == "__main__":``. Bad variations become rows with
    ``status = "error"`` and the message in ``error``. Raises
    :class:`~adjconf.sweep_file.SweepError` for a malformed sweep or folder,
    and, after writing every other row, when Ray lost tasks past their
    retries (rerun to plan those).
    """
    s = spec if isinstance(spec, Sweep) else load_sweep(spec)
    if backend not in ("local", "ray"):
        raise SweepError(f"backend: expected 'local' or 'ray', got {backend!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers: expected a positive integer, got {workers!r}")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise SweepError(f"chunk: expected a positive integer, got {chunk!r}")
    if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
        raise SweepError(f"max_retries: expected a non-negative integer, got {max_retries!r}")
    if address is not None and backend != "ray":
        raise SweepError("address: only with backend 'ray'")
    columns = CM_COLUMNS if s.kind == "cm" else PLAN_COLUMNS
    metric = metric or s.metric or ("peak_force" if s.kind == "cm" else "fastest_time")
    if metric not in dict(columns) or dict(columns)[metric] not in (float, int):
        numeric = [c for c, t in columns if t in (float, int)]
        raise SweepError(f"metric: '{metric}' is not a numeric column; numeric columns are {', '.join(numeric)}")
    out = os.fspath(out)
    if os.path.exists(out) and not os.path.isdir(out):
        raise SweepError(f"out: '{out}' exists and is not a folder")
    os.makedirs(os.path.join(out, _REPORTS), exist_ok=True)

    variations = s.variations()
    table = _Table(out, s, variations)
    skipped = len(table.rows)
    failed_before = sum(r["status"] != "ok" for r in table.rows.values())
    todo = [v for v in variations if v.index not in table.rows]
    by_index = {v.index: v for v in variations}
    bar = _Progress(progress, len(variations), skipped, failed_before)
    lost: List[str] = []
    planned = 0
    try:
        # Variations that could not be built are rows at once: nothing to plan.
        for v in todo:
            if v.error is not None:
                _write_report(out, v, None)
                bar.row(table.add(v, {"status": "error", "error": v.error, "seconds": 0.0, "cpu_seconds": 0.0}, ""))
                planned += 1
        tasks = [(v.index, v.text or "", s.base_dir) for v in todo if v.error is None]
        if tasks:
            if backend == "local":
                cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
                n_workers = min(workers or cores, len(tasks))
                if n_workers == 1:
                    results = _run_in_process(s.kind, s.options, tasks)
                else:
                    results = _run_local(s.kind, s.options, _chunks(tasks, chunk or 1), n_workers)
            else:
                results = _run_ray(s.kind, s.options, tasks, chunk, workers, address, max_retries, lost)
            bar.show()
            try:
                for index, fields, report_text in results:
                    v = by_index[index]
                    rel = _write_report(out, v, report_text)
                    bar.row(table.add(v, fields, rel))
                    planned += 1
            finally:
                results.close()
    finally:
        bar.end()
        table.close()
        rows = table.sorted_rows()
        parquet = None
        notes: List[str] = []
        try:
            import pyarrow  # noqa: F401

            parquet = os.path.join(out, _PARQUET)
            _write_parquet(parquet, table.columns, rows)
        except ImportError:
            notes.append("results.parquet: not written (pyarrow is not installed: pip install 'adjconf[parquet]')")
    written = _plots(out, s, rows, metric, notes) if plots else []
    result = SweepResult(out, table.columns, rows, planned, skipped,
                         sum(r["status"] != "ok" for r in rows), table.path, parquet, written, notes)
    if lost:
        raise SweepError(f"{len(lost)} Ray task(s) failed past {max_retries} retries and their rows are missing "
                         f"({'; '.join(lost)}); rerun the sweep on the same folder to plan them")
    return result
