"""The TypedDicts of python/adjconf/_core.pyi against real results.

The stub names a TypedDict for every dict the extension returns
(``Plan.report``, ``Scenario.adjacent``, ``Robot.time_optimal_line``...).
Stubtest (test_stubs.py) checks names and signatures but cannot see inside
a dict, so this test reads the stub's TypedDicts (with ``ast``: a stub is
not importable), calls each method on real scenarios, and checks that the
keys are exactly the TypedDict's (a ``NotRequired`` key may be missing) and
that every value has the annotated type. A key added to, removed from or
retyped in a binding without the stub fails here.
"""

import ast
from pathlib import Path

import numpy as np
import pytest

import adjconf
from adjconf import _core, cmspace

STUB = Path(adjconf.__file__).with_name("_core.pyi")


def _parse_stub():
    tree = ast.parse(STUB.read_text())
    typed, aliases, returns = {}, {}, {}

    def fields_of_class(node):
        return {s.target.id: s.annotation for s in node.body if isinstance(s, ast.AnnAssign)}

    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            bases = [b.id for b in node.bases if isinstance(b, ast.Name)]
            if bases and all(b == "TypedDict" or b in typed for b in bases):
                fields = {}
                for b in bases:  # a TypedDict holds its bases' keys
                    fields.update(typed.get(b, {}))
                typed[node.name] = {**fields, **fields_of_class(node)}
                continue
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    returns[f"{node.name}.{item.name}"] = item.returns
        elif isinstance(node, ast.FunctionDef):
            returns[node.name] = node.returns
        elif isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            name, value = node.targets[0].id, node.value
            if isinstance(value, ast.Call) and isinstance(value.func, ast.Name) and value.func.id == "TypedDict":
                table = value.args[1]
                typed[name] = {k.value: v for k, v in zip(table.keys, table.values)}
            else:
                aliases[name] = value
    return typed, aliases, returns


TYPED, ALIASES, RETURNS = _parse_stub()
_SCALARS = {"int": int, "float": float, "str": str, "bool": bool}
_DTYPES = {"float64": np.float64, "int64": np.int64, "bool_": np.bool_}


def _name(node):
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def check(value, ann, where):
    """Asserts that ``value`` has the stub annotation ``ann`` (an ast node)."""
    if isinstance(ann, ast.Constant) and ann.value is None:
        assert value is None, f"{where}: {value!r} is not None"
        return
    if isinstance(ann, ast.BinOp) and isinstance(ann.op, ast.BitOr):
        _any_of(value, [ann.left, ann.right], where)
        return
    if isinstance(ann, ast.Subscript):
        head, arg = _name(ann.value), ann.slice
        args = list(arg.elts) if isinstance(arg, ast.Tuple) else [arg]
        if head == "Optional":
            _any_of(value, [ast.Constant(None), args[0]], where)
        elif head == "Union":
            _any_of(value, args, where)
        elif head == "NotRequired":
            check(value, args[0], where)
        elif head == "Literal":
            assert value in [a.value for a in args], f"{where}: {value!r} is not one of the Literal's values"
        elif head == "list":
            assert isinstance(value, list), f"{where}: {type(value).__name__} is not a list"
            for i, v in enumerate(value):
                check(v, args[0], f"{where}[{i}]")
        elif head == "tuple":
            assert isinstance(value, tuple) and len(value) == len(args), f"{where}: {value!r} is not {ast.unparse(ann)}"
            for i, (v, a) in enumerate(zip(value, args)):
                check(v, a, f"{where}[{i}]")
        elif head == "dict":
            assert isinstance(value, dict), f"{where}: {type(value).__name__} is not a dict"
            for k, v in value.items():
                check(k, args[0], f"{where} key")
                check(v, args[1], f"{where}[{k!r}]")
        elif head == "NDArray":
            assert isinstance(value, np.ndarray), f"{where}: {type(value).__name__} is not an array"
            dtype = _name(args[0])
            if dtype in _DTYPES:
                assert value.dtype == _DTYPES[dtype], f"{where}: dtype {value.dtype}, the stub says {dtype}"
        else:
            raise AssertionError(f"{where}: the test does not know the annotation {ast.unparse(ann)}")
        return
    name = _name(ann)
    if name == "Any":
        return
    if name in _SCALARS:
        kind = _SCALARS[name]
        # bool is an int to isinstance; a count must not be a flag.
        assert isinstance(value, kind) and (kind is bool or not isinstance(value, bool)), (
            f"{where}: {value!r} ({type(value).__name__}) is not {name}")
        return
    if name in TYPED:
        check_typed(value, name, where)
        return
    if name in ALIASES:
        check(value, ALIASES[name], where)
        return
    raise AssertionError(f"{where}: the test does not know the annotation {ast.unparse(ann)}")


def _any_of(value, options, where):
    errors = []
    for option in options:
        try:
            check(value, option, where)
            return
        except AssertionError as e:
            errors.append(str(e))
    raise AssertionError(" / ".join(errors))


def check_typed(value, name, where):
    fields = TYPED[name]
    assert isinstance(value, dict), f"{where}: {type(value).__name__} is not a dict ({name})"
    required = {k for k, a in fields.items() if not (isinstance(a, ast.Subscript) and _name(a.value) == "NotRequired")}
    assert set(value) <= set(fields), f"{where}: keys {sorted(set(value) - set(fields))} are not in {name}"
    assert required <= set(value), f"{where}: {name}'s keys {sorted(required - set(value))} are missing"
    for key, v in value.items():
        check(v, fields[key], f"{where}[{key!r}]")


def check_return(api, value):
    """``value`` against the return annotation of ``api`` (``Class.method``) in the stub."""
    ann = RETURNS[api]
    assert not ast.unparse(ann).startswith("dict["), f"{api} still returns {ast.unparse(ann)} in the stub"
    check(value, ann, api)


# ---------------------------------------------------------------------------


def test_the_checker_rejects_what_the_stub_does_not_say():
    good = {"used": True, "status": "used", "candidate_time": 1.0, "torque_ratio": 0.9, "clearance": 0.1,
            "seconds": 0.2}
    check_typed(good, "Smoothing", "s")
    for bad in [dict(good, extra=1), {k: v for k, v in good.items() if k != "status"}, dict(good, used=1),
                dict(good, seconds="0.2"), dict(good, seconds=None)]:
        with pytest.raises(AssertionError):
            check_typed(bad, "Smoothing", "s")
    with pytest.raises(AssertionError):
        check({"kind": "sphere", "center": np.zeros(3, dtype=np.int64), "radius": 1.0}, ast.Name("_Obstacle"), "o")


def test_no_result_is_an_untyped_dict():
    untyped = [api for api, ann in RETURNS.items() if ann is not None and "dict[str, Any]" in ast.unparse(ann)]
    # adjconf.optimize replaces _minimize's dict with one of its own when a
    # callback stops the solve; its users get an OptimizeResult.
    assert untyped == ["_minimize"]


@pytest.fixture(scope="module")
def sphere():
    return adjconf.Scenario.from_toml(adjconf.Scenario.builtin()["puma560_sphere"])


@pytest.fixture(scope="module")
def sphere_plan(sphere):
    return sphere.plan(threads=1, progress=False)


def test_plan_results(sphere_plan):
    plan = sphere_plan
    assert plan.report["goal_reached"] and plan.report["fastest_used"]
    check_return("Plan.report", plan.report)
    check_return("Plan.attempts", plan.attempts)
    assert any(not a["converged"] for a in plan.attempts)  # both kinds of attempt (failure str / None)
    check_return("Plan.smoothing", plan.smoothing)
    check_return("Plan.fastest", plan.fastest)
    for kind in ("chain", "smoothed", "fastest"):
        check_return("Plan.trajectory", plan.trajectory(dt=0.01, kind=kind))


def test_plan_results_without_a_path(sphere):
    # Stopped before the goal: the path times are None, the stages not computed (NaN).
    plan = sphere.plan(threads=1, progress=False, time_limit=0.01)
    assert not plan.report["goal_reached"] and plan.report["path_time"] is None
    check_return("Plan.report", plan.report)
    check_return("Plan.smoothing", plan.smoothing)
    check_return("Plan.fastest", plan.fastest)


def test_scenario_and_robot_results(sphere):
    q = np.zeros(sphere.robot.dof)
    check_return("Scenario.adjacent", sphere.adjacent(q, [0.5, 0.0, 0.5]))
    check_return("Scenario.clearances", sphere.clearances(q))
    check_return("Scenario.clearances", sphere.clearances(np.zeros((3, sphere.robot.dof))))
    check_return("Scenario.motion_clearance", sphere.motion_clearance(q, q + 0.1))
    check_return("Robot.capsules", sphere.robot.capsules)
    check_return("Robot.time_optimal_line", sphere.robot.time_optimal_line(q, q + 0.3))
    free = adjconf.Scenario.from_toml(adjconf.Scenario.builtin()["puma560_free"])
    check_return("Scenario.motion_clearance", free.motion_clearance(q, q + 0.1))  # no pair: None


def test_every_builtin_scenarios_sections():
    kinds = set()
    for name, text in adjconf.Scenario.builtin().items():
        scenario = adjconf.Scenario.from_toml(text)
        check_return("Scenario.obstacles", scenario.obstacles)
        check_return("Scenario.cm_task", scenario.cm_task)
        check_return("Scenario.planar2r", scenario.planar2r)
        kinds |= {o["kind"] for o in scenario.obstacles}
    assert kinds == {"sphere", "cylinder", "plate", "box", "polygon"}
    capsule = adjconf.Scenario.from_toml(adjconf.Scenario.builtin()["puma560_free"].replace(
        "[task]", '[[obstacle]]\nkind = "capsule"\nfrom = [0.6, 0.6, 0.0]\nto = [0.6, 0.6, 0.4]\nradius = 0.05\n\n[task]'))
    assert [o["kind"] for o in capsule.obstacles] == ["capsule"]
    check_return("Scenario.obstacles", capsule.obstacles)


def test_planar2r_with_torque_limits():
    text = adjconf.Scenario.builtin()["doggett_table"]
    robot = text[text.index("[robot]"):].split("\n\n")[0]
    with_tau = adjconf.Scenario.from_toml(text.replace(robot, robot + "\ntau_max = [400.0, 200.0]"))
    assert with_tau.planar2r["tau_max"] == [400.0, 200.0]
    check_return("Scenario.planar2r", with_tau.planar2r)


def test_the_cm_planners_raw_result(monkeypatch):
    seen = []
    real = _core._cm_plan

    def capture(*args, **kwargs):
        seen.append(real(*args, **kwargs))
        return seen[-1]

    monkeypatch.setattr(_core, "_cm_plan", capture)
    scenario = adjconf.Scenario.from_toml(adjconf.Scenario.builtin()["doggett_table"])
    assert cmspace.plan(scenario).best is not None
    (raw,) = seen
    assert any(s["switch"] is not None for s in raw["strategies"]) and any(s["search"] for s in raw["strategies"])
    assert any(s["search"] is None for s in raw["strategies"])
    check_return("_cm_plan", raw)
