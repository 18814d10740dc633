"""Bad input is an adjconf error naming the argument, never a panic, an
abort, a NaN or a silent accept; Ctrl-C stops long calls; the CLI fails
cleanly. Calls that used to abort the process run in a child process."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import adjconf
from adjconf import cmspace, errors
from conftest import ROOT, SCENARIOS

OBSTACLE = [[[5, -1], [8, -1], [8, -0.2], [5, -0.2]]]
CM_TASK = dict(obstacles=OBSTACLE, start=(-1.04, 1.43), goal_point=(6.0, 0.6), goal_parity="elbow-up")
ZERO_DOF_URDF = '<robot name="point"><link name="base"/></robot>'


def isolated(code, timeout=120):
    """Runs `code` (with adjconf, numpy and cmspace imported) in a child
    process; returns (status, the error's class name or None, message)."""
    script = textwrap.dedent(
        """
        import json, numpy as np, adjconf
        from adjconf import cmspace
        try:
        {body}
            print(json.dumps([None, ""]))
        except BaseException as e:
            print(json.dumps([type(e).__name__, str(e)]))
        """
    ).format(body=textwrap.indent(textwrap.dedent(code), "    "))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        return done.returncode, None, done.stderr[-500:]
    name, message = json.loads(done.stdout.strip().splitlines()[-1])
    return 0, name, message


FREE = "sc = adjconf.Scenario.load({!r})\n".format(str(SCENARIOS / "puma560_free.toml"))
PUMA = "r = adjconf.Robot.preset('puma560')\n"


@pytest.mark.parametrize(
    "code, error, names",
    [
        (FREE + "sc.plan(cells=[10000] * 3)", "InvalidInputError", "cells"),
        (FREE + "sc.plan(cells=[2**62] * 3)", "InvalidInputError", "cells"),
        (FREE + "sc.plan(torque_samples=10**7)", "InvalidInputError", "torque_samples"),
        (FREE + "sc.adjacent(sc.robot.joint_limits.mean(1), [0.5, 0, 0.5], torque_samples=10**7)",
         "InvalidInputError", "torque_samples"),
        (FREE + "sc.plan(threads=10**6)", "InvalidInputError", "threads"),
        (FREE + "sc.plan(threads=-1)", "InvalidInputError", "threads"),
        (FREE + "sc.plan(max_iterations=-1)", "InvalidInputError", "max_iterations"),
        (PUMA + "r.time_optimal_line(np.zeros(6), np.full(6, 0.5), dt=1e-12)", "InvalidInputError", "dt"),
        (PUMA + "r.time_optimal_line(np.zeros(6), np.full(6, 0.5), dt=1e-300)", "InvalidInputError", "dt"),
        (PUMA + "r.time_optimal_line(np.zeros(6), np.full(6, 0.5), grid_points=10**12)", "InvalidInputError",
         "grid_points"),
        (PUMA + "r.time_optimal_line(np.zeros(6), np.full(6, 0.5), grid_points=-1)", "InvalidInputError",
         "grid_points"),
        (PUMA + "r.time_optimal_line(np.zeros(6), np.full(6, 0.5), check_per_interval=10**9)",
         "InvalidInputError", "check_per_interval"),
        (PUMA + "r.frames(np.zeros((10**7, 6)))", "InvalidInputError", "q"),
        ("cmspace.plan(**{!r}, duration=1.0, options={{'grid': 10**6}})".format(CM_TASK), "InvalidInputError",
         "options.grid"),
        ("cmspace.plan(**{!r}, duration=1.0, options={{'samples': 10**9}})".format(CM_TASK), "InvalidInputError",
         "options.samples"),
        ("cmspace.plan(**{!r}, duration=1.0, options={{'scan': [10**4] * 3}})".format(CM_TASK),
         "InvalidInputError", "options.scan"),
    ],
)
def test_sizes_are_checked_before_allocating(code, error, names):
    status, name, message = isolated(code)
    assert status == 0, f"the process died (status {status}): {message}"
    assert name == error, message
    assert names in message


def test_a_trajectory_with_too_many_samples_is_an_error(tmp_path):
    status, name, message = isolated(FREE + "sc.plan().trajectory(dt=1e-9)")
    assert (status, name) == (0, "InvalidInputError"), message
    assert "dt" in message and "2000000" in message


@pytest.mark.parametrize("duration", [1e-9, 1e-7])
def test_a_tiny_cmspace_duration_is_a_named_error(duration):
    status, name, message = isolated("cmspace.plan(**{!r}, duration={!r})".format(CM_TASK, duration))
    assert (status, name) == (0, "InvalidInputError"), message
    assert "duration" in message


def test_a_panic_becomes_an_internal_error():
    # The binding's last line of defence, not a cause: any Rust panic that
    # gets through is an adjconf error, not pyo3's BaseException.
    assert issubclass(errors.InternalError, errors.AdjconfError)
    assert issubclass(errors.CancelledError, errors.AdjconfError)


def test_a_zero_dof_robot_is_accepted_or_rejected_by_every_method():
    robot = adjconf.Robot.from_urdf_string(ZERO_DOF_URDF)
    assert robot.dof == 0
    q = np.zeros(0)
    frames = robot.frames(q)
    assert frames.shape == (1, 4, 4) and np.allclose(frames[0], np.eye(4))
    assert robot.rnea(q, q, q).shape == (0,)
    by_q, by_qd = robot.rnea_derivatives(q, q, q)
    assert by_q.shape == (0, 0) and by_qd.shape == (0, 0)
    by_q, _ = robot.rnea_derivatives(np.zeros((4, 0)), np.zeros((4, 0)), np.zeros((4, 0)))
    assert by_q.shape == (4, 0, 0)
    assert robot.gravity(q).shape == (0,)
    assert robot.mass_matrix(q).shape == (0, 0)
    assert robot.point_jacobian(0, [0, 0, 0], q).shape == (3, 0)
    assert np.allclose(robot.point(0, [1, 2, 3], q), [1, 2, 3])
    # A motion of no joints takes no time: one sample of no columns.
    line = robot.time_optimal_line(q, q)
    assert line["duration"] == 0.0 and line["q"].shape == (1, 0)
    with pytest.raises(errors.InvalidInputError, match="no mass"):  # the base alone has no moving mass
        robot.com(q)
    assert robot.com_jacobian(q).shape == (3, 0)


def test_an_empty_dh_table_is_rejected():
    with pytest.raises(errors.InvalidInputError, match="rows"):
        adjconf.Robot.from_dh([])


@pytest.mark.parametrize("bad", [np.zeros(6) + 1j, ["0"] * 6, [True] * 6, np.zeros(6, dtype=object),
                                 [[0.0] * 6, [0.0]]])
def test_non_real_arrays_are_type_errors(bad):
    robot = adjconf.Robot.preset("puma560")
    with pytest.raises(TypeError, match="q: must be an array of real numbers"):
        robot.gravity(bad)


def test_numpy_integer_and_float32_arrays_are_still_numbers():
    robot = adjconf.Robot.preset("puma560")
    expected = robot.gravity(np.zeros(6))
    assert np.array_equal(robot.gravity(np.zeros(6, dtype=np.int32)), expected)
    assert np.array_equal(robot.gravity(np.zeros(6, dtype=np.float32)), expected)
    assert np.array_equal(robot.gravity([0] * 6), expected)


def test_overflowing_dynamics_is_an_error_not_nan():
    robot = adjconf.Robot.preset("puma560")
    with pytest.raises(errors.NonFiniteError, match="rnea"):
        robot.rnea(np.zeros(6), np.full(6, 1e200), np.zeros(6))
    q = np.zeros((3, 6))
    qd = np.zeros((3, 6))
    qd[2] = 1e200
    with pytest.raises(errors.NonFiniteError, match="state 2"):
        robot.rnea(q, qd, q)


def test_time_optimal_line_rejects_targets_outside_the_joint_limits():
    robot = adjconf.Robot.preset("puma560")
    with pytest.raises(errors.InvalidInputError, match=r"q_end\[0\].*outside the limits"):
        robot.time_optimal_line(np.zeros(6), np.full(6, 50.0))


def test_an_infinite_torque_limit_is_rejected_at_load():
    text = (SCENARIOS / "puma560_free.toml").read_text().replace(
        'preset = "puma560"', 'preset = "puma560"\ntau_max = [97.6, inf, 89.4, 24.2, 20.1, 21.3]')
    with pytest.raises(errors.InvalidInputError, match=r"robot.tau_max\[1\]"):
        adjconf.Scenario.from_toml(text)


def test_preset_parameters_name_the_argument():
    with pytest.raises(errors.SizeMismatchError, match="lengths"):
        adjconf.Robot.preset("planar2r", lengths=[1.0, 2.0, 3.0])
    with pytest.raises(errors.NonFiniteError, match=r"masses\[1\]"):
        adjconf.Robot.preset("planar2r", masses=[1.0, float("nan")])


def test_motion_clearance_does_not_stop_silently_at_its_pose_budget():
    sc = adjconf.Scenario.load(str(SCENARIOS / "puma560_sphere.toml"))
    q0 = np.array([-0.50, 1.07, -3.21, 0.0, 0.3, 0.0])
    q1 = np.array([-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6])
    fine = sc.motion_clearance(q0, q1)
    assert fine["poses"] < 100_000
    with pytest.raises(errors.InvalidInputError, match="tolerance"):
        sc.motion_clearance(q0, q1, tolerance=1e-15)


def test_collision_queries_take_batches():
    sc = adjconf.Scenario.load(str(SCENARIOS / "puma560_sphere.toml"))
    rng = np.random.default_rng(3)
    limits = sc.robot.joint_limits
    q = rng.uniform(limits[:, 0], limits[:, 1], size=(5, 6))
    hits = sc.in_collision(q)
    assert hits.shape == (5,) and hits.dtype == bool
    assert list(hits) == [sc.in_collision(row) for row in q]
    many = sc.clearances(q)
    grad = sc.clearance_gradient(q)
    for k, row in enumerate(q):
        one = sc.clearances(row)
        for key, value in one.items():
            assert np.array_equal(many[key][k], value), key
        assert np.array_equal(grad[k], sc.clearance_gradient(row))
    assert isinstance(sc.in_collision(q[0]), bool)


def _default_sigint():
    """Runs in each interrupted child before it starts: a test suite started
    in the background (``cmd &``, as a CI job may be) inherits SIGINT
    ignored, and Python keeps an ignored SIGINT ignored, so the child would
    never see the Ctrl-C the test sends."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt(code, after=1.0, timeout=60):
    """Starts `code` in a child, sends SIGINT after `after` s; returns
    (status, stdout, stderr, seconds from the signal to the exit)."""
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=_default_sigint)
    time.sleep(after)
    sent = time.perf_counter()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=timeout)
    return child.returncode, out, err, time.perf_counter() - sent


# Plans of 13 x 10 x 10 cells repeated until interrupted (one takes about a
# second on a quiet machine, less than the wait before the signal): a
# Ctrl-C that is not honoured shows as the communicate() timeout.
LONG_PLAN = FREE + ("print('started', flush=True)\nfor _ in range(1000):\n"
                    "    sc.plan(cells=[12, 9, 9], fastest=False)\nprint('finished')")


def test_ctrl_c_interrupts_a_plan():
    code = "import adjconf\ntry:\n" + textwrap.indent(LONG_PLAN, "    ") + (
        "\nexcept KeyboardInterrupt:\n    print('interrupted')\n")
    status, out, err, _ = _interrupt(code, after=2.0)
    assert "interrupted" in out and "finished" not in out, (out, err)
    assert "PanicException" not in err


def test_ctrl_c_during_the_fastest_stage_interrupts_the_plan():
    # The child times one plan's stages, then plans again; the signal is
    # aimed at the middle of the fastest stage (its SQP polls the plan's
    # token each iteration). benches/bench_interrupt.py measures how soon.
    code = textwrap.dedent(
        """
        import time, adjconf
        sc = adjconf.Scenario.load(%r)
        r = sc.plan().report
        print(r["planning_seconds"] + r["smoothing_seconds"] + 0.5 * r["fastest_seconds"], flush=True)
        try:
            for _ in range(100):
                sc.plan()
            print('finished')
        except KeyboardInterrupt:
            print('interrupted')
        """ % (str(SCENARIOS / "puma560_sphere.toml"),))
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=_default_sigint)
    time.sleep(float(child.stdout.readline()))
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    assert out.split() == ["interrupted"], (out, err)
    assert "PanicException" not in err and "Traceback" not in err


def test_ctrl_c_interrupts_cmspace_and_topp():
    # Each phase repeats its call until interrupted and announces itself on
    # stdout first, so the signal lands inside the phase however fast the
    # machine is.
    code = textwrap.dedent(
        """
        import sys, numpy as np, adjconf
        from adjconf import cmspace
        r = adjconf.Robot.preset('puma560')
        print('topp', flush=True)
        try:
            for _ in range(100000):
                r.time_optimal_line(np.zeros(6), np.full(6, 0.3), grid_points=100000, check_per_interval=2)
            print('finished')
        except KeyboardInterrupt:
            print('interrupted')
        print('cm', flush=True)
        try:
            for _ in range(100000):
                cmspace.plan(**%r, duration=1.0, options={'budget': 2000, 'starts': 50})
            print('finished')
        except KeyboardInterrupt:
            print('interrupted')
        """ % (CM_TASK,))
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=_default_sigint)
    lines = []
    for phase in ("topp", "cm"):
        line = child.stdout.readline().strip()
        while line != phase and line:
            lines.append(line)
            line = child.stdout.readline().strip()
        assert line == phase, (lines, child.stderr.read())
        time.sleep(1.0)
        child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    assert lines + out.split() == ["interrupted", "interrupted"], (lines, out, err)
    assert "PanicException" not in err


def test_cli_ctrl_c_exits_130_without_traceback(tmp_path):
    scenario = tmp_path / "long.toml"
    # 25 x 19 x 19 cells: several seconds of planning, so the signal lands
    # mid-plan on a fast machine too.
    scenario.write_text((SCENARIOS / "puma560_free.toml").read_text().replace("cells = [4, 3, 3]",
                                                                               "cells = [24, 18, 18]"))
    child = subprocess.Popen([sys.executable, "-m", "adjconf", "plan", str(scenario), "--out", str(tmp_path / "o")],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=_default_sigint)
    time.sleep(2.5)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err


@pytest.mark.parametrize("threads", ["-1", "1000000", "x"])
def test_cli_rejects_bad_thread_counts(threads, tmp_path):
    done = subprocess.run([sys.executable, "-m", "adjconf", "plan", str(SCENARIOS / "puma560_free.toml"),
                           "--threads", threads, "--out", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "--threads" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize("command", ["plan", "cm", "demo"])
def test_cli_checks_its_output_folder_before_planning(command, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    args = {"plan": ["plan", str(SCENARIOS / "puma560_free.toml")],
            "cm": ["cm", str(SCENARIOS / "doggett_table.toml")], "demo": ["demo"]}[command]
    done = subprocess.run([sys.executable, "-m", "adjconf", *args, "--out", str(blocker / "out")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert "--out" in done.stderr and "Traceback" not in done.stderr
    assert "planning" not in done.stderr  # demo announces each plan: none started


def test_fuzz_run_finds_no_panic_abort_or_traceback(tmp_path):
    # A fixed seed and a small budget; benches/fuzz_inputs.py runs longer.
    out = tmp_path / "fuzz.json"
    done = subprocess.run([sys.executable, str(ROOT / "benches" / "fuzz_inputs.py"), "--seed", "7", "--budget", "300",
                           "--cli", "6", "--json", str(out)], capture_output=True, text=True, timeout=900)
    summary = json.loads(out.read_text())
    assert summary["aborted"] is None, summary.get("stderr")
    assert summary["findings"] == [], summary["findings"][:5]
    assert summary["cli"]["findings"] == [], summary["cli"]["findings"][:5]
    # The run did reach the planners: most mutated files are rejected at
    # load by design, and a few per hundred load (6 with this seed and the
    # twelve built-in files).
    assert summary["counts"]["calls"] > 100 and summary["counts"]["loaded"] >= 5
    assert done.returncode == 0
