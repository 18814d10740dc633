"""Sweep files: a base scenario and the axes that vary it (docs/SWEEP.md).

``load_sweep`` reads a sweep (a TOML file or the dict it parses to) and
``Sweep.variations`` expands it into one :class:`Variation` per scenario to
plan: the Cartesian product of the axes' values, or ``samples`` random
draws from them with a ``seed``. Each variation is the base scenario's
document with the axis values written at their key paths
(``obstacle[0].center``, ``task.cells``, ``robot.tau_max``...), serialised
back to TOML so that it loads exactly like a scenario file
(``Scenario.from_toml``). A value that cannot be written (an index past the
end of a list) makes that variation an error, not the sweep.

The module needs nothing beyond the standard library; planning the
variations is :mod:`adjconf.sweep_run`'s job.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import random
import re
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

try:  # Python >= 3.11
    import tomllib as _toml
except ModuleNotFoundError:  # pragma: no cover - Python 3.9 / 3.10
    import tomli as _toml  # type: ignore[no-redef]

from adjconf.errors import InvalidInputError, ParseError

__all__ = ["Axis", "Sweep", "SweepError", "Variation", "load_sweep", "parse_key_path", "set_key_path", "toml_dumps"]

#: The largest number of variations a sweep may expand to (checked before
#: anything is allocated).
MAX_VARIATIONS = 1_000_000

_TOP_KEYS = ("name", "base", "kind", "metric", "samples", "seed", "options", "axis")
_AXIS_KEYS = ("key", "name", "values", "linspace", "range", "uniform")
_SOURCES = ("values", "linspace", "range", "uniform")
_KINDS = ("plan", "cm")
_BUILTIN_PREFIX = "builtin:"


class SweepError(InvalidInputError):
    """A sweep file or sweep argument is malformed (the message names the key)."""


# ---------------------------------------------------------------------------
# Key paths


_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


def parse_key_path(path: str) -> List[Union[str, int]]:
    """``"obstacle[0].center[2]"`` → ``["obstacle", 0, "center", 2]``.

    A path is dot-separated names, each followed by any number of
    ``[index]`` (non-negative integers). Anything else raises
    :class:`SweepError` naming the path."""
    if not isinstance(path, str) or not path:
        raise SweepError(f"axis key: expected a key path such as 'obstacle[0].center', got {path!r}")
    steps: List[Union[str, int]] = []
    for part in path.split("."):
        m = _SEGMENT.fullmatch(part)
        if m is None:
            raise SweepError(
                f"axis key '{path}': '{part}' is not a name optionally followed by [index] "
                "(names are letters, digits, '_' and '-'; indices are non-negative integers)"
            )
        steps.append(m.group(1))
        steps.extend(int(i) for i in _INDEX.findall(m.group(2)))
    return steps


def _describe(steps: Sequence[Union[str, int]]) -> str:
    out = ""
    for s in steps:
        out += f"[{s}]" if isinstance(s, int) else (f".{s}" if out else s)
    return out


def set_key_path(document: Dict[str, Any], path: str, value: Any) -> None:
    """Writes ``value`` at ``path`` into ``document`` (in place).

    Missing tables on the way and a missing last key are created (an axis may
    add ``robot.tau_max`` to a base that has none); a list index must exist
    (``obstacle[1]`` of a base with one obstacle is an error: the sweep
    cannot guess the second obstacle's other keys). Raises
    :class:`InvalidInputError` naming the path."""
    steps = parse_key_path(path)
    node: Any = document
    for k, step in enumerate(steps):
        last = k == len(steps) - 1
        where = _describe(steps[: k + 1])
        if isinstance(step, int):
            if not isinstance(node, list):
                raise InvalidInputError(f"{path}: {_describe(steps[:k])} is not a list, cannot take [{step}]")
            if step >= len(node):
                raise InvalidInputError(
                    f"{path}: {where} does not exist ({_describe(steps[:k])} has {len(node)} entries)"
                )
            if last:
                node[step] = copy.deepcopy(value)
            else:
                node = node[step]
        else:
            if not isinstance(node, dict):
                raise InvalidInputError(f"{path}: {_describe(steps[:k])} is not a table, cannot take '{step}'")
            if last:
                node[step] = copy.deepcopy(value)
            else:
                if step not in node:
                    if isinstance(steps[k + 1], int):
                        raise InvalidInputError(f"{path}: {where} does not exist in the base scenario")
                    node[step] = {}
                node = node[step]


# ---------------------------------------------------------------------------
# TOML output (the standard library reads TOML but does not write it)


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE_KEY.fullmatch(k) else json.dumps(k)


def _inline(value: Any, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        # JSON string escapes (\", \\, \n, \uXXXX) are TOML basic-string escapes.
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_inline(v, where) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(str(k))} = {_inline(v, where)}" for k, v in value.items()) + " }"
    raise SweepError(f"{where}: a {type(value).__name__} cannot be written to TOML")


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and len(value) > 0 and all(isinstance(v, dict) for v in value)


def _emit(table: Dict[str, Any], prefix: List[str], lines: List[str]) -> None:
    nested = []
    for k, v in table.items():
        if isinstance(v, dict) or _is_table_array(v):
            nested.append((k, v))
        else:
            lines.append(f"{_key(str(k))} = {_inline(v, '.'.join(prefix + [str(k)]))}")
    for k, v in nested:
        header = ".".join(_key(str(p)) for p in prefix + [str(k)])
        if isinstance(v, dict):
            lines.append("")
            lines.append(f"[{header}]")
            _emit(v, prefix + [str(k)], lines)
        else:
            for item in v:
                lines.append("")
                lines.append(f"[[{header}]]")
                _emit(item, prefix + [str(k)], lines)


def toml_dumps(document: Dict[str, Any]) -> str:
    """A TOML text that parses back to ``document`` (tables as ``[section]``,
    lists of tables as ``[[section]]``, floats written exactly)."""
    lines: List[str] = []
    _emit(document, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"


# ---------------------------------------------------------------------------
# Axes and variations


@dataclass
class Axis:
    """One axis: the key path it writes, its column name, and either the
    list of its values or, for ``uniform``, the interval it draws from."""

    key: str
    name: str
    values: Optional[List[Any]] = None
    uniform: Optional[Tuple[float, float]] = None

    def count(self) -> int:
        """The number of listed values (product mode)."""
        return len(self.values) if self.values is not None else 0


@dataclass
class Variation:
    """One scenario of the sweep: its position ``index`` in the expansion,
    the stable ``id`` (a hash of the base document, the values written, the
    kind and the plan options: rerunning the same sweep gives the same ids),
    the axis ``values`` (one per axis), and either the scenario's TOML
    ``text`` or the ``error`` that made it unbuildable."""

    index: int
    id: str
    values: List[Any]
    text: Optional[str] = None
    error: Optional[str] = None


@dataclass
class Sweep:
    """A loaded sweep file (see :func:`load_sweep`)."""

    name: str
    base: Dict[str, Any]
    base_dir: str
    kind: str
    axes: List[Axis]
    options: Dict[str, Any] = field(default_factory=dict)
    samples: Optional[int] = None
    seed: int = 0
    metric: Optional[str] = None

    def size(self) -> int:
        """The number of variations: ``samples``, or the product of the axes' counts."""
        if self.samples is not None:
            return self.samples
        n = 1
        for a in self.axes:
            n *= a.count()
        return n

    def _points(self) -> List[List[Any]]:
        if self.samples is None:
            points: List[List[Any]] = [[]]
            for a in self.axes:
                assert a.values is not None
                points = [p + [v] for p in points for v in a.values]
            return points
        # Only random.random() is used: the standard library promises its
        # sequence for a given integer seed across Python versions.
        rng = random.Random(self.seed)
        points = []
        for _ in range(self.samples):
            point = []
            for a in self.axes:
                u = rng.random()
                if a.uniform is not None:
                    lo, hi = a.uniform
                    point.append(lo + (hi - lo) * u)
                else:
                    assert a.values is not None
                    point.append(a.values[min(int(u * len(a.values)), len(a.values) - 1)])
            points.append(point)
        return points

    def variations(self) -> List[Variation]:
        """Every variation, in expansion order (the last axis varies fastest)."""
        out = []
        base_json = json.dumps(self.base, sort_keys=True, separators=(",", ":"))
        options_json = json.dumps(self.options, sort_keys=True, separators=(",", ":"))
        for index, point in enumerate(self._points()):
            assignments = [[a.key, v] for a, v in zip(self.axes, point)]
            digest = hashlib.sha256(
                json.dumps([base_json, self.kind, options_json, assignments], separators=(",", ":")).encode()
            ).hexdigest()[:16]
            document = copy.deepcopy(self.base)
            try:
                for a, v in zip(self.axes, point):
                    set_key_path(document, a.key, v)
                out.append(Variation(index, digest, point, text=toml_dumps(document)))
            except InvalidInputError as e:
                out.append(Variation(index, digest, point, error=str(e)))
        return out


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SweepError(f"{where}: expected a finite number, got {value!r}")
    return value


def _axis(i: int, raw: Any, random_mode: bool) -> Axis:
    where = f"axis[{i}]"
    if not isinstance(raw, dict):
        raise SweepError(f"{where}: expected a table with key and values/linspace/range/uniform")
    for k in raw:
        if k not in _AXIS_KEYS:
            raise SweepError(f"{where}.{k}: unknown key; keys are {', '.join(_AXIS_KEYS)}")
    if "key" not in raw:
        raise SweepError(f"{where}.key: missing (the key path the axis varies, e.g. 'obstacle[0].center')")
    key = raw["key"]
    parse_key_path(key)
    name = raw.get("name", key)
    if not isinstance(name, str) or not name:
        raise SweepError(f"{where}.name: expected a non-empty string")
    sources = [s for s in _SOURCES if s in raw]
    if len(sources) != 1:
        raise SweepError(f"{where} ('{key}'): give exactly one of {', '.join(_SOURCES)}, got {sources or 'none'}")
    src = sources[0]
    spec = raw[src]
    if src == "values":
        if not isinstance(spec, list) or not spec:
            raise SweepError(f"{where}.values: expected a non-empty list")
        if len(spec) > MAX_VARIATIONS:
            raise SweepError(f"{where}.values: {len(spec)} values, more than {MAX_VARIATIONS}")
        return Axis(key, name, values=list(spec))
    if not isinstance(spec, list) or len(spec) != (2 if src == "uniform" else 3):
        shape = {"linspace": "[start, stop, count]", "range": "[start, stop, step]", "uniform": "[low, high]"}[src]
        raise SweepError(f"{where}.{src}: expected {shape}, got {spec!r}")
    if src == "uniform":
        if not random_mode:
            raise SweepError(f"{where}.uniform: only with samples = N (random sampling); list values instead")
        lo, hi = (_number(f"{where}.uniform[{j}]", spec[j]) for j in range(2))
        if not lo <= hi:
            raise SweepError(f"{where}.uniform: low {lo} is above high {hi}")
        return Axis(key, name, uniform=(float(lo), float(hi)))
    if src == "linspace":
        start, stop = (_number(f"{where}.linspace[{j}]", spec[j]) for j in range(2))
        n = spec[2]
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_VARIATIONS:
            raise SweepError(f"{where}.linspace[2]: the count must be an integer in 1..{MAX_VARIATIONS}, got {n!r}")
        values = [float(start)] if n == 1 else [start + (stop - start) * j / (n - 1) for j in range(n)]
        return Axis(key, name, values=[_tidy(v) for v in values])
    start, stop, step = (_number(f"{where}.range[{j}]", spec[j]) for j in range(3))
    if step == 0 or (stop - start) / step < 0:
        raise SweepError(f"{where}.range: step {step} never goes from {start} to {stop}")
    # Python's range: stop excluded; a small tolerance keeps float steps from
    # adding or dropping the last value by rounding.
    n = math.ceil((stop - start) / step - 1e-9)
    if n > MAX_VARIATIONS:
        raise SweepError(f"{where}.range: {n} values, more than {MAX_VARIATIONS}")
    if n < 1:
        raise SweepError(f"{where}.range: no value from {start} to {stop} (stop is excluded)")
    integral = all(isinstance(x, int) for x in (start, stop, step))
    return Axis(key, name, values=[start + j * step if integral else _tidy(start + j * step) for j in range(n)])


def _tidy(x: float) -> float:
    """``x`` to 15 significant digits: 0.05 + 0.01 is 0.06, not
    0.060000000000000005, in the table (a change below 1e-15 relative)."""
    return float(f"{x:.15g}")


def load_sweep(source: Union[str, os.PathLike, Dict[str, Any]], base_dir: Optional[str] = None) -> Sweep:
    """Reads a sweep from a TOML file path or from the dict such a file
    parses to (then relative paths resolve against ``base_dir``, default the
    current folder). Malformed sweeps raise :class:`SweepError` naming the
    key; an unreadable file raises :class:`ParseError`."""
    if isinstance(source, dict):
        raw = source
        here = os.path.abspath(base_dir or os.getcwd())
        default_name = "sweep"
    else:
        path = os.fspath(source)
        try:
            with open(path, "rb") as f:
                raw = _toml.load(f)
        except OSError as e:
            raise ParseError(f"sweep file '{path}': {e.strerror or e}") from None
        except _toml.TOMLDecodeError as e:
            raise ParseError(f"sweep file '{path}': {e}") from None
        here = os.path.dirname(os.path.abspath(path))
        default_name = os.path.splitext(os.path.basename(path))[0]
    for k in raw:
        if k not in _TOP_KEYS:
            raise SweepError(f"{k}: unknown key of a sweep; keys are {', '.join(_TOP_KEYS)}")
    name = raw.get("name", default_name)
    if not isinstance(name, str):
        raise SweepError("name: expected a string")
    base_doc, scenario_dir = _base(raw.get("base"), here)
    kind = raw.get("kind", "cm" if "cm_task" in base_doc else "plan")
    if kind not in _KINDS:
        raise SweepError(f"kind: expected one of {', '.join(_KINDS)}, got {kind!r}")
    options = raw.get("options", {})
    if not isinstance(options, dict):
        raise SweepError("options: expected a table (the plan options)")
    samples = raw.get("samples")
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int)
                                or not 1 <= samples <= MAX_VARIATIONS):
        raise SweepError(f"samples: expected an integer in 1..{MAX_VARIATIONS}, got {samples!r}")
    seed = raw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise SweepError(f"seed: expected an integer, got {seed!r}")
    if "seed" in raw and samples is None:
        raise SweepError("seed: only with samples = N (random sampling)")
    metric = raw.get("metric")
    if metric is not None and not isinstance(metric, str):
        raise SweepError("metric: expected a column name")
    raw_axes = raw.get("axis", [])
    if not isinstance(raw_axes, list) or not raw_axes:
        raise SweepError("axis: a sweep needs at least one [[axis]]")
    axes = [_axis(i, a, samples is not None) for i, a in enumerate(raw_axes)]
    names = [a.name for a in axes]
    for n in names:
        if names.count(n) > 1:
            raise SweepError(f"axis: two axes are named '{n}' (give one a different name)")
    sweep = Sweep(name, base_doc, scenario_dir, kind, axes, options, samples, seed, metric)
    if samples is None:
        product = 1
        for a in axes:
            product *= a.count()
            if product > MAX_VARIATIONS:
                raise SweepError(f"axis: the product of the axes has more than {MAX_VARIATIONS} variations")
    return sweep


def _base(base: Any, here: str) -> Tuple[Dict[str, Any], str]:
    """The base scenario's document and the folder its paths resolve against."""
    if isinstance(base, dict):
        return copy.deepcopy(base), here
    if not isinstance(base, str) or not base:
        raise SweepError("base: expected a scenario file path, 'builtin:NAME', or an inline table")
    if base.startswith(_BUILTIN_PREFIX):
        from adjconf import Scenario

        builtin = Scenario.builtin()
        name = base[len(_BUILTIN_PREFIX):]
        if name not in builtin:
            raise SweepError(f"base: unknown built-in scenario '{name}'; built-ins are {', '.join(sorted(builtin))}")
        return _toml.loads(builtin[name]), here
    path = base if os.path.isabs(base) else os.path.join(here, base)
    try:
        with open(path, "rb") as f:
            return _toml.load(f), os.path.dirname(os.path.abspath(path))
    except OSError as e:
        raise ParseError(f"base: scenario file '{path}': {e.strerror or e}") from None
    except _toml.TOMLDecodeError as e:
        raise ParseError(f"base: scenario file '{path}': {e}") from None
