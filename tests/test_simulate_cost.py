"""What a run costs: simulate refuses a log too large to keep and reports its progress.

The size estimate is checked against the bytes of the arrays real (short) runs return,
not against the formula; the progress reports against the times of the runs.
"""

import importlib
import io
import os
import re

import numpy as np
import pytest

from planar3dof import simulate, simulate_cases
from planar3dof.control import ControllerSum, JointPD, gravity_compensation
from planar3dof.course.runner import no_progress, progress_on_terminal
from planar3dof.observer import MomentumObserver
from strategies import random_arm

SIM = importlib.import_module("planar3dof.simulate")  # the module (its name is the function's)
Q_I = np.deg2rad([-60.0, -30.0, 20.0])


def _controller(rng, parts: int):
    """A ControllerSum of ``parts`` parts: gravity compensation and PDs of random gains."""
    pds = {f"pd{i}": JointPD(rng.uniform(5.0, 40.0, 3), rng.uniform(1.0, 8.0, 3),
                             rng.uniform(-0.5, 0.5, 3)) for i in range(parts - 1)}
    return ControllerSum(g=gravity_compensation, **pds)


def _bytes_per_sample(result) -> float:
    """Bytes of every array a result holds, per sample: measured, not computed."""
    arrays = [v for v in vars(result).values() if isinstance(v, np.ndarray)]
    arrays += [*result.tau_parts.values(), *result.signals.values()]
    return sum(a.nbytes for a in arrays) / len(result.t)


def _size_in_message(message: str) -> float:
    """The size in bytes the refusal gives (``about 2.88 GB``)."""
    value, unit = re.search(r"about ([\d.e+]+) (TB|GB|MB|kB|bytes)", message).groups()
    return float(value) * {"TB": 1e12, "GB": 1e9, "MB": 1e6, "kB": 1e3, "bytes": 1.0}[unit]


# -- the size of the log ----------------------------------------------------------------------


def test_a_long_continuous_run_is_refused_before_it_starts_with_its_size_and_the_ways_out():
    rng = np.random.default_rng(71)
    arm, parts = random_arm(71), int(rng.integers(2, 5))
    controller = _controller(rng, parts)
    t_short, t_long = rng.uniform(0.05, 0.1), rng.uniform(2e4, 9e4)
    per_sample = _bytes_per_sample(simulate(arm, controller, Q_I, t_final=t_short))
    with pytest.raises(ValueError) as refused:
        simulate(arm, controller, Q_I, t_final=t_long)
    message = str(refused.value)
    # the run would log a sample every 10 ms: t_long * 100 + 1 of them
    expected = (round(t_long * 100.0) + 1) * per_sample
    assert _size_in_message(message) == pytest.approx(expected, rel=5e-3)
    for way in ("t_final", "t_eval", "max_log_bytes"):
        assert way in message
    assert len(message) < 2000
    calls = []
    with pytest.raises(ValueError, match="would log"):
        simulate(arm, lambda t, s: calls.append(t) or controller(t, s), Q_I, t_final=t_long)
    assert not calls  # refused before the first evaluation


def test_a_long_sampled_run_is_refused_and_points_to_the_sample_rate():
    rng = np.random.default_rng(72)
    arm = random_arm(72)
    controller = _controller(rng, int(rng.integers(1, 4)))
    rate = float(rng.uniform(300.0, 2000.0))
    blocks = {"r": MomentumObserver(arm, float(rng.uniform(10.0, 50.0)))}
    short = simulate(arm, controller, Q_I, t_final=0.02, sample_rate=rate, blocks=blocks)
    t_long = float(rng.uniform(2e3, 9e3))
    with pytest.raises(ValueError) as refused:
        simulate(arm, controller, Q_I, t_final=t_long, sample_rate=rate, blocks=blocks)
    message = str(refused.value)
    expected = (np.floor(t_long * rate) + 1) * _bytes_per_sample(short)
    assert _size_in_message(message) == pytest.approx(expected, rel=5e-3)
    for way in ("t_final", "sample_rate", "max_log_bytes"):
        assert way in message


def test_the_limit_lies_exactly_at_the_size_of_the_arrays_returned():
    rng = np.random.default_rng(73)
    arm = random_arm(73)
    controller = _controller(rng, int(rng.integers(1, 4)))
    t_eval = np.sort(rng.uniform(0.0, 0.05, int(rng.integers(5, 30))))
    r = simulate(arm, controller, Q_I, t_final=0.05, t_eval=t_eval)
    size = _bytes_per_sample(r) * len(r.t)
    assert simulate(arm, controller, Q_I, t_final=0.05, t_eval=t_eval,
                    max_log_bytes=size).success
    with pytest.raises(ValueError, match="max_log_bytes"):
        simulate(arm, controller, Q_I, t_final=0.05, t_eval=t_eval, max_log_bytes=size - 1.0)


def test_huge_durations_are_refused_without_building_the_output_grid():
    arm = random_arm(74)
    for t_final, options in ((1e100, {}), (1e60, {"sample_rate": 1e40})):
        with pytest.raises(ValueError, match="would log"):
            simulate(arm, gravity_compensation, Q_I, t_final=t_final, **options)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), "1e9", 1e9 + 1j])
def test_bad_limits_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="max_log_bytes"):
        simulate(random_arm(75), gravity_compensation, Q_I, t_final=0.01, max_log_bytes=bad)


def test_simulate_cases_refuses_the_sum_over_its_cases_before_the_first_run():
    rng = np.random.default_rng(76)
    arm = random_arm(76)
    cases = {i: _controller(rng, int(rng.integers(1, 4))) for i in range(int(rng.integers(2, 5)))}
    t_eval = np.linspace(0.0, 0.05, int(rng.integers(20, 60)))
    runs = simulate_cases(arm, cases, Q_I, t_final=0.05, t_eval=t_eval)
    total = sum(_bytes_per_sample(r) * len(r.t) for r in runs.values())
    largest = max(_bytes_per_sample(r) * len(r.t) for r in runs.values())
    assert simulate_cases(arm, cases, Q_I, t_final=0.05, t_eval=t_eval, max_log_bytes=total)
    calls = []

    def counted(c):  # the same parts, the first one counting its calls
        first, *rest = c.parts
        return ControllerSum(**{first: lambda t, s: calls.append(t) or c.parts[first](t, s)},
                             **{name: c.parts[name] for name in rest})

    counted = {k: counted(c) for k, c in cases.items()}
    with pytest.raises(ValueError, match="simulate_cases") as refused:
        # each case alone fits, all together do not
        simulate_cases(arm, counted, Q_I, t_final=0.05, t_eval=t_eval,
                       max_log_bytes=max(largest, total - 1.0))
    assert not calls
    assert _size_in_message(str(refused.value)) == pytest.approx(total, rel=5e-3)


# -- progress -----------------------------------------------------------------------------------


@pytest.fixture
def every_check(monkeypatch):
    """Progress reported at every look at the clock, the line shown at once."""
    monkeypatch.setattr(SIM, "PROGRESS_INTERVAL", 0.0)
    monkeypatch.setattr(SIM, "PROGRESS_DELAY", 0.0)
    monkeypatch.delenv(SIM.PROGRESS_ENV, raising=False)


@pytest.mark.parametrize("options", [{}, {"sample_rate": 700.0}], ids=["continuous", "sampled"])
def test_the_progress_callable_sees_increasing_times_that_end_at_t_final(every_check, options):
    rng = np.random.default_rng(77)
    arm, controller = random_arm(77), _controller(rng, 2)
    t_final = float(rng.uniform(0.4, 0.7))
    seen = []
    r = simulate(arm, controller, Q_I, t_final=t_final, progress=lambda t, tf: seen.append((t, tf)),
                 **options)
    assert r.success
    times = np.array([t for t, _ in seen])
    assert len(seen) >= 4
    assert {tf for _, tf in seen} == {t_final}
    assert np.all(np.diff(times) >= 0.0) and times[0] >= 0.0
    assert times[-1] == t_final
    # and reporting changes nothing in the run
    quiet = simulate(arm, controller, Q_I, t_final=t_final, progress=False, **options)
    np.testing.assert_array_equal(quiet.q, r.q)
    np.testing.assert_array_equal(quiet.tau, r.tau)


def test_progress_is_reported_at_most_every_interval(monkeypatch):
    monkeypatch.setattr(SIM, "PROGRESS_INTERVAL", 3600.0)
    seen = []
    simulate(random_arm(78), gravity_compensation, Q_I, t_final=0.3, sample_rate=500.0,
             progress=lambda t, tf: seen.append(t))
    assert seen == [0.3]  # only the last report, when the run ends


def test_a_run_that_stops_early_ends_its_reports_where_it_stopped(every_check):
    seen = []

    def pushing(t, state):  # a spring that pushes away: diverges
        return 30.0 * state.q

    r = simulate(random_arm(79), pushing, Q_I, t_final=5.0, sample_rate=500.0,
                 progress=lambda t, tf: seen.append(t))
    assert not r.success
    assert np.all(np.diff(seen) >= 0.0)
    assert r.t[-1] <= seen[-1] < 5.0


def test_progress_true_writes_a_line_to_stderr(every_check, capsys):
    simulate(random_arm(80), gravity_compensation, Q_I, t_final=0.2, sample_rate=500.0,
             progress=True)
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert lines[0].startswith("simulate: t = ") and "of 0.2 s" in lines[0]
    assert "elapsed" in lines[0]
    assert lines[-1].startswith("simulate: completed, t = 0.2 s of 0.2 s")


def test_progress_true_stays_silent_for_a_short_run(monkeypatch, capsys):
    monkeypatch.setattr(SIM, "PROGRESS_INTERVAL", 0.0)  # reports, but the line waits 2 s
    simulate(random_arm(81), gravity_compensation, Q_I, t_final=0.2, progress=True)
    assert capsys.readouterr().err == ""


def test_the_environment_variable_turns_the_default_on_and_false_keeps_it_off(every_check,
                                                                              monkeypatch, capsys):
    monkeypatch.setenv(SIM.PROGRESS_ENV, "1")
    arm = random_arm(82)
    simulate(arm, gravity_compensation, Q_I, t_final=0.1)
    assert "simulate: completed" in capsys.readouterr().err
    simulate(arm, gravity_compensation, Q_I, t_final=0.1, progress=False)
    assert capsys.readouterr().err == ""
    monkeypatch.setenv(SIM.PROGRESS_ENV, "0")
    simulate(arm, gravity_compensation, Q_I, t_final=0.1)
    assert capsys.readouterr().err == ""


def test_a_terminal_gets_one_line_rewritten_in_place(every_check, monkeypatch):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    simulate(random_arm(83), gravity_compensation, Q_I, t_final=0.3, sample_rate=500.0,
             progress=True)
    text = terminal.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n")
    assert text.count("\r") >= 3
    assert text.rstrip().rsplit("\r", 1)[-1].startswith("simulate: completed")


def test_simulate_cases_reports_the_whole_study(every_check, capsys):
    rng = np.random.default_rng(84)
    cases = {name: _controller(rng, 2) for name in ("a", "b", "c")}
    seen = []
    simulate_cases(random_arm(84), cases, Q_I, t_final=0.2, sample_rate=400.0,
                   progress=lambda t, tf: seen.append((t, tf)))
    times = np.array([t for t, _ in seen])
    assert [tf for _, tf in seen] == pytest.approx([0.6] * len(seen))
    assert np.all(np.diff(times) >= 0.0) and times[-1] == pytest.approx(0.6)
    assert np.any((times > 0.2) & (times < 0.4))  # the second case, counted after the first
    simulate_cases(random_arm(84), cases, Q_I, t_final=0.2, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert lines[-1].startswith("simulate_cases (3 cases): 3 of 3 cases completed")
    assert not any(line.startswith("simulate:") for line in lines)  # one line for the study


@pytest.mark.parametrize("bad", [1, 0, "yes", [1.0], 2.5, int, np.float64(1.0)],
                         ids=repr)
def test_bad_progress_values_are_refused_by_name(bad):
    arm = random_arm(85)
    with pytest.raises((TypeError, ValueError), match="progress"):
        simulate(arm, gravity_compensation, Q_I, t_final=0.01, progress=bad)
    with pytest.raises((TypeError, ValueError), match="progress"):
        simulate_cases(arm, {"g": gravity_compensation}, Q_I, t_final=0.01, progress=bad)


# -- planar3dof run: progress on a terminal only ------------------------------------------------


def test_progress_is_set_on_a_terminal_only_and_never_over_the_users_choice(monkeypatch):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    name = SIM.PROGRESS_ENV
    monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr("sys.stderr", io.StringIO())
    with progress_on_terminal():
        assert name not in os.environ
    monkeypatch.setattr("sys.stderr", Terminal())
    with progress_on_terminal():
        assert os.environ[name] == "1"
    assert name not in os.environ
    monkeypatch.setenv(name, "0")
    with progress_on_terminal():
        assert os.environ[name] == "0"
    monkeypatch.delenv(name)
    no_progress()  # a worker process of 'planar3dof run --jobs J'
    assert os.environ[name] == "0"
