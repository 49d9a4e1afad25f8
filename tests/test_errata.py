"""Each misprint of the lab appendix, put into the model, is caught by the model checks.

The lab's appendix prints five entries wrongly (the project's errata list). For
each one we patch the model with the printed version and show that at least
one of the independent checks of ``test_dynamics`` rejects it, while the model
as implemented passes all of them. This proves the checks can fail.
"""

import numpy as np
import pytest

import planar3dof.dynamics as dynamics
from planar3dof import Arm, ArmParams
from strategies import (
    coriolis_vector_from_lagrange,
    mass_matrix_from_links,
    mass_matrix_rate,
    potential_from_heights,
    random_arm,
)


def model_residuals(arm: Arm, seed: int = 0) -> dict[str, float]:
    """Largest violation of each independent check over random states."""
    rng = np.random.default_rng(seed)
    worst = dict.fromkeys(("mass", "skew", "lagrange", "gravity"), 0.0)
    for _ in range(5):
        q, dq = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        M = arm.mass_matrix(q)
        N = mass_matrix_rate(arm, q, dq) - 2 * arm.coriolis_matrix(q, dq)
        h = 1e-6
        grad = [(potential_from_heights(arm.params, q + h * e)
                 - potential_from_heights(arm.params, q - h * e)) / (2 * h) for e in np.eye(3)]
        values = {
            "mass": np.abs(M - mass_matrix_from_links(arm.params, q)).max(),
            "skew": np.abs(N + N.T).max(),
            "lagrange": np.abs(arm.coriolis_matrix(q, dq) @ dq
                               - coriolis_vector_from_lagrange(arm, q, dq)).max(),
            "gravity": np.abs(arm.gravity(q) - grad).max(),
        }
        worst = {k: max(worst[k], v) for k, v in values.items()}
    return worst


TOL = 1e-6


def _arm() -> Arm:
    base = random_arm(21).params  # unequal lengths and masses
    return Arm(ArmParams(l=base.l, lc=base.lc, m=base.m, I=base.I,
                         e_g=(0.28, 0.96, 0.0)))  # tilted gravity exercises G11 as well


def test_model_as_implemented_passes_every_check():
    assert max(model_residuals(_arm()).values()) < TOL


def _zeta1_misprint(monkeypatch):
    original = ArmParams.constants.func

    def printed(self):
        c = original(self)
        zeta = (self.I[0] + self.m[1] * self.l[1] ** 2, *c.zeta[1:])
        return c._replace(zeta=zeta)

    monkeypatch.setattr(ArmParams, "constants", property(printed))


def _m12_misprint(monkeypatch):
    original = dynamics._mass_entries

    def printed(z, c2, c3, c23):
        m11, _, m13, m22, m23, m33 = original(z, c2, c3, c23)
        m12 = z[1] + z[7] * (z[2] + z[6]) * c2 + z[4] * c23 + 2 * z[5] * c3  # missing '+'
        return m11, m12, m13, m22, m23, m33

    monkeypatch.setattr(dynamics, "_mass_entries", printed)


def _h4_misprint(monkeypatch):
    original = dynamics._coriolis_entries

    def printed(z, *args):  # h4 = -zeta8 sin q3: zeta6 replaced by zeta8 where h4 is formed
        return original((*z[:5], z[7], *z[6:]), *args)

    monkeypatch.setattr(dynamics, "_coriolis_entries", printed)


def _c11_misprint(monkeypatch):
    original = dynamics._coriolis_entries

    def printed(z, s2, s3, s23, dq1, dq2, dq3):
        rows = original(z, s2, s3, s23, dq1, dq2, dq3)
        h3, h4 = -z[4] * s23, -z[5] * s3
        h5, h6 = -(z[2] + z[6]) * s2 + h3, h3 + h4
        return ((h5 * dq3 + h6 * dq2, *rows[0][1:]), *rows[1:])

    monkeypatch.setattr(dynamics, "_coriolis_entries", printed)


def _gravity_misprint(monkeypatch):
    original = dynamics._gravity_entries

    def printed(weights, trig):  # (m2 lc2 m3 l2) read as a product in G11 and G12
        p = _arm().params
        k, g0, e_g = p.constants.gravity, p.g0, p.e_g
        g1, g2, g3 = original(weights, trig)
        _, _, c12, s12, _, _ = trig
        wrong = p.m[1] * p.lc[1] * p.m[2] * p.l[1]
        g1 = g1 + (wrong - k[1]) * g0 * (e_g[1] * c12 - e_g[0] * s12)
        return g1, g2, g3

    monkeypatch.setattr(dynamics, "_gravity_entries", printed)


@pytest.mark.parametrize(
    ("misprint", "caught_by"),
    [
        (_zeta1_misprint, {"mass"}),
        (_m12_misprint, {"mass"}),
        (_h4_misprint, {"skew", "lagrange"}),
        (_c11_misprint, {"skew", "lagrange"}),
        (_gravity_misprint, {"gravity"}),
    ],
    ids=["zeta1", "M12", "h4", "C11", "G11-G12"],
)
def test_each_printed_misprint_is_rejected(monkeypatch, misprint, caught_by):
    misprint(monkeypatch)
    residuals = model_residuals(_arm())
    failing = {name for name, value in residuals.items() if value > TOL}
    assert caught_by <= failing, residuals


def test_zeta1_misprint_is_invisible_with_equal_links():
    """Why the model tests use unequal links: with l1 = l2 the printed zeta1 is right."""
    arm = Arm(ArmParams(l=(0.5, 0.5, 0.5)))
    correct = arm.params.constants.zeta[0]
    printed = arm.params.I[0] + arm.params.m[1] * arm.params.l[1] ** 2
    assert printed == correct
