"""Grader checks of lab section 3.7: momentum observer and collisions (Tasks 22-25)."""

from __future__ import annotations

import numpy as np

from .checks import FunctionCheck, TaskChecks
from .inputs import random_angles, random_arm, random_state

__all__ = ["CHECKS"]


def _momentum_case(rng):
    return random_arm(rng), random_angles(rng), rng.uniform(-3.0, 3.0, 3), \
        bool(rng.uniform() < 0.6)


def _observer_case(rng):
    return (rng.normal(size=3), rng.normal(size=3), rng.normal(scale=10.0, size=3),
            rng.normal(scale=5.0, size=3), rng.normal(size=3), rng.uniform(5.0, 200.0, 3),
            float(rng.choice([1e-3, 2e-3, 5e-3])))


def _residuals(rng, n=200):
    t = np.arange(n) * 1e-3
    r = rng.normal(scale=0.1, size=(n, 3))
    if rng.uniform() < 0.8:  # a contact somewhere
        k = int(rng.integers(20, n - 20))
        r[k:] += rng.uniform(-2.0, 2.0, 3)
    return t, r


def _first_above_case(rng):
    t, r = _residuals(rng)
    return t, r, rng.uniform(0.3, 1.0, 3), float(rng.choice([-np.inf, rng.uniform(0.0, 0.15)]))


def _isolate_case(rng):
    return rng.normal(scale=1.0, size=3), rng.uniform(0.2, 1.5, 3)


def _stop_case(rng):
    state = random_state(rng)
    return state, state.q + rng.normal(scale=0.1, size=3), float(rng.uniform(50.0, 400.0)), \
        float(rng.uniform(5.0, 50.0))


def _noise_case(rng):
    return rng.normal(loc=rng.normal(scale=0.05, size=3), scale=rng.uniform(0.02, 0.3, 3),
                      size=(500, 3)), float(rng.uniform(2.0, 6.0))


def _gain_case(rng):
    ratio = 0.5
    for _ in range(100):  # candidates of which at least one is admissible
        gains = np.sort(rng.uniform(5.0, 900.0, 6))
        thresholds = np.outer(np.sqrt(gains), rng.uniform(0.01, 0.05, 3))
        worst = thresholds.max(axis=1)  # grows with the gain
        # the thresholds of the slowest one to four candidates are small enough
        tau_min = float(worst[int(rng.integers(0, 4))] / ratio * rng.uniform(1.0, 1.3))
        period = float(rng.choice([1e-3, 2e-3]))
        # and the slowest of them must not overshoot (K_I T <= 1), else the reference (rightly)
        # finds no gain: draw the candidates again
        if gains[0] * period <= 1.0:
            return gains, thresholds, tau_min, ratio, period
    raise RuntimeError("no candidates with an admissible gain in 100 draws")


def _delay_case(rng):
    return rng.uniform(0.1, 1.0, 3), rng.normal(scale=2.0, size=3), \
        float(rng.uniform(5.0, 400.0)), float(rng.choice([1e-3, 2e-3]))


_NOISE = FunctionCheck("threshold_from_noise", _noise_case, cases=6,
                       hint="the offset of the collision-free residual plus a multiple of its "
                            "spread, per joint")

CHECKS = {
    22: TaskChecks(functions=(
        FunctionCheck("known_momentum_rate", _momentum_case, cases=8,
                      hint="dp/dt written out with eq. (4) and dM/dt = C + C^T, without tau "
                           "and tau_ext: its Coriolis, gravity and (if asked) friction terms, "
                           "each with its sign",
                      hints_for={"sign": "every term has the wrong sign: beta is what the model "
                                         "adds to tau in dp/dt"}),
        FunctionCheck("observer_step", _observer_case, cases=8,
                      hint="integrate the predicted momentum rate with the residual fed back, "
                           "then compare with the measured momentum"),
    )),
    23: TaskChecks(functions=(
        FunctionCheck("first_above", _first_above_case, cases=10,
                      hint="the first sample at or after start where any joint's |r| exceeds "
                           "its threshold; None if there is none"),
        FunctionCheck("isolate_link", _isolate_case, cases=10,
                      hint="a contact on link i shows in the joints up to i only: look at the "
                           "most distal joint above its threshold"),
        FunctionCheck("stop_torque", _stop_case, cases=8,
                      hint="hold the pose of the detection with gravity compensated"),
    )),
    24: TaskChecks(functions=(
        _NOISE,
        FunctionCheck("select_gain", _gain_case, cases=8,
                      hint="among the admissible gains (threshold small enough, K_I T <= 1) "
                           "the fastest"),
    )),
    25: TaskChecks(functions=(
        _NOISE,
        FunctionCheck("predicted_delay", _delay_case, cases=10,
                      hint="how much of the step does the residual hold after 1, 2, ... n samples? "
                           "Detection is the first sample above the threshold"),
    )),
}
