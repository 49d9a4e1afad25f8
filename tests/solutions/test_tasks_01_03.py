"""Tasks 1-3: the dynamics block, free motion and the TCP pose and velocity."""

import numpy as np
import pytest


def test_task01_block_agrees_with_model_and_energy_balance_closes(run_task):
    r = run_task(1)
    assert r["block_error"] < 1e-7  # rad
    assert r["energy_balance_error"] < 1e-3  # J, trapezoidal integration of the power
    assert r["energy_gain"] > 0.1  # the motor really did work on the arm


def test_task02_energy_never_increases_and_arm_heads_for_hanging_pose(run_task):
    r = run_task(2)
    assert r["max_energy_rise"] <= 1e-7
    assert r["energy_end"] < r["energy_start"] - 0.5
    assert r["energy_lost"] == pytest.approx(r["energy_start"] - r["energy_end"], rel=1e-12)
    assert r["distance_to_hanging_last_second"] < 0.7 * r["distance_to_hanging_first_second"]
    assert any(str(f).endswith(".gif") for f in r["figures"])


def test_task03_velocity_is_the_time_derivative_of_the_pose(run_task):
    r = run_task(3)
    assert r["pose_error"] < 1e-12
    assert r["velocity_error"] < 1e-12
    # central differences of the pose on a 1 ms grid match J dq
    assert r["velocity_vs_pose_derivative"] < 1e-3 * max(r["max_tcp_speed"], 1.0)
    assert np.isfinite(r["max_tcp_speed"]) and r["max_tcp_speed"] > 0.5
