"""Tests of the numbers a task script's docstring quotes (planar3dof.course.quotes).

The rules are checked on made-up docstrings, each example written for one
rule; the property tests write quotes from known numbers (random values,
digits and units) and read them back.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof.course.quotes import check_quote, docstring_quotes, quote_problems


def script(doc: str, code: str = "") -> str:
    """A task script whose docstring is ``doc`` after the header line."""
    return f'"""Task 5 - Made up (lab 3.2).\n\n{doc}\n"""\n{code}'


def quotes_of(doc: str, code: str = "", task: int | None = None) -> dict:
    return {q.key: q for q in docstring_quotes(script(doc, code), task)}


def approx(values):
    return pytest.approx(list(values), rel=1e-12, abs=1e-15)


# ------------------------------------------------------------------------- which number


@pytest.mark.parametrize(("doc", "key", "kind", "numbers", "tolerances"), [
    # rule 1: right after the key
    ("The error (``max_error``: 0.18, 0.26 and 0.35 m).", "max_error", "list",
     [0.18, 0.26, 0.35], [0.005] * 3),
    ("The gain (``gain`` = 20 1/s) is small.", "gain", "value", [20.0], [5.0]),
    ("The gain (``gradient_optimal_gain``, 0.454) is small.", "gradient_optimal_gain", "value",
     [0.454], [0.0005]),
    ("The gain (``gradient_optimal_gain`` 0.46, see above).", "gradient_optimal_gain", "value",
     [0.46], [0.005]),
    ("Small (``max_error``: below 1e-6 m).", "max_error", "below", [1e-6], [5e-7]),
    ("Fast (``settling_time``, about 1.2 s; more later).", "settling_time", "value",
     [1.2], [0.05]),
    # rule 2: the last fitting number before the key, in its clause
    ("It settles after 1.0 to 1.4 s (``settling_time``).", "settling_time", "range",
     [1.0, 1.4], [0.05, 0.05]),
    ("After 8 s it is off by up to 4 mm at target 2 (``max_error``).", "max_error", "max",
     [0.004], [0.0005]),
    ("It settles in 2 s, within 3 mm (``settling_time``).", "settling_time", "value",
     [2.0], [0.5]),
    ("It turns by 34 to 75 deg (``q_d_deg``).", "q_d_deg", "range", [34.0, 75.0], [0.5, 0.5]),
    ("It turns by 0.5 rad (``q_d_deg``).", "q_d_deg", "value",
     [math.degrees(0.5)], [math.degrees(0.05)]),
    ("The TCP at about [0.60, 0.68] m (``x0``).", "x0", "list", [0.6, 0.68], [0.005] * 2),
    ("It overshoots by up to about 8 % (``overshoot``).", "overshoot", "max", [0.08], [0.005]),
    ("Between about 0.66 and 0.70 (``modal_damping``).", "modal_damping", "range",
     [0.66, 0.70], [0.005, 0.005]),
    ("Always above 0.5 here (``modal_damping``).", "modal_damping", "above", [0.5], [0.05]),
    ("Newton needs 7 iterations (``iterations``).", "iterations", "value", [7.0], [0.5]),
    ("It peaks at about 200 N m (``peak_torque``).", "peak_torque", "value", [200.0], [50.0]),
    ("The residual is 4e-5 N m (``peak_torque``).", "peak_torque", "value", [4e-5], [5e-6]),
    ("It falls from -12 to -21 % (``overshoot``).", "overshoot", "range", [-0.12, -0.21],
     [0.005, 0.005]),
    ("It falls from -10 to -20 % (``overshoot``).", "overshoot", "range", [-0.1, -0.2],
     [0.05, 0.05]),
    # rule 4: no number that fits, or none in the clause: only checked to exist
    ("The gains follow from omega = 8 rad/s and zeta = 1 (``Kp``, ``Kd``).", "Kp", "none",
     [], []),
    ("It settles after 1.2 s. The rest (``settling_time``).", "settling_time", "none", [], []),
    ("It settles after 1.2 s; the rest (``settling_time``).", "settling_time", "none", [], []),
    ("It settles after 1.2 s: the rest (``settling_time``).", "settling_time", "none", [], []),
    ("Zero to rounding (``pose_error``).", "pose_error", "none", [], []),
])
def test_each_key_takes_the_number_the_rules_give_it(doc, key, kind, numbers, tolerances):
    quote = quotes_of(doc)[key]
    assert quote.kind == kind, quote
    assert quote.numbers == approx(numbers)
    assert quote.tolerances == approx(tolerances)


@pytest.mark.parametrize(("doc", "key"), [
    ("As Tasks 11 and 13 show (``iterations``).", "iterations"),
    ("Compare eq. (15) with Fig. 5 (``iterations``).", "iterations"),
    ("The force on link 2 and joint 3 (``iterations``).", "iterations"),
    ("Problem 2.2.1 asks for it (``iterations``).", "iterations"),
    ("The slope is 1 / (zeta omega) (``iterations``).", "iterations"),
    ("Not the textbook exp(-pi zeta / sqrt(1 - zeta^2)) (``overshoot``).", "overshoot"),
    ("With zeta = 0.7 and K_I T = 0.02 (``overshoot``).", "overshoot"),
    ("The 2x3 Jacobian of q2 and omega^2 (``iterations``).", "iterations"),
    ("It took 20 samples (``iterations``).", "iterations"),
    ("It took two or three (``iterations``).", "iterations"),
    ("In the lab 3.2 steps (``iterations``).", "iterations"),
])
def test_numbers_that_refer_to_something_are_never_quotes(doc, key):
    assert quotes_of(doc)[key].kind == "none"


def test_a_noun_after_a_number_counts_what_the_key_names():
    quotes = quotes_of("The stretch has 1500 samples (``collision_free_samples``), "
                       "of which 0 alarms (``false_alarms``).")
    assert quotes["collision_free_samples"].numbers == (1500.0,)
    assert quotes["false_alarms"].numbers == (0.0,)
    assert quotes_of("It took 7 steps and 20 samples (``iterations``).")["iterations"].kind \
        == "none"


def test_a_number_after_a_comma_that_leads_to_the_next_key_is_that_keys():
    quotes = quotes_of("It turns 10 deg back (``q_d_deg``, at most 10.3 deg on the way, "
                       "``rest_q_deg``), not forward.")
    assert (quotes["q_d_deg"].kind, quotes["q_d_deg"].numbers) == ("value", (10.0,))
    assert (quotes["rest_q_deg"].kind, quotes["rest_q_deg"].numbers) == ("max", (10.3,))


def test_keys_in_a_row_share_the_numbers_before_them_in_order():
    quotes = quotes_of("phi overshoots by 33 % and 28 % (``overshoot_factorization``, "
                       "``overshoot_double_diagonalization``).")
    assert quotes["overshoot_factorization"].numbers == approx([0.33])
    assert quotes["overshoot_double_diagonalization"].numbers == approx([0.28])
    quotes = quotes_of("It falls from 68 J after the jump to 0.03 J at the end, "
                       "``energy_start`` and ``energy_end``.")
    assert quotes["energy_start"].numbers == approx([68.0])
    assert quotes["energy_end"].numbers == approx([0.03])
    quotes = quotes_of("From 0.1 to 0.9, up to 5 % below (``modal_damping``, ``overshoot``).")
    assert quotes["modal_damping"].kind == "max" and quotes["overshoot"].kind == "none"
    quotes = quotes_of("Both 2 and 3 s (``rise_time``, ``settling_time``: 4 s).")
    assert quotes["rise_time"].numbers == (2.0, 3.0) and quotes["settling_time"].numbers == (4.0,)


def test_code_references_and_the_header_are_not_keys():
    code = "def cartesian_damping():\n    pass\n\n\nclass Law:\n    pass\n"
    doc = ("``cartesian_damping`` designs D, ``Law`` applies it, ``simulate()`` runs it "
           "(``settling_time``).\nBEGIN SOLUTION\nThe law: 3 s (``overshoot``).\nEND SOLUTION")
    quotes = docstring_quotes(script(doc, code))
    assert [q.key for q in quotes] == ["settling_time", "overshoot"]
    assert quotes[1].line == 5 and quotes[0].line == 3
    assert docstring_quotes("x = 1\n") == []
    with pytest.raises(ValueError, match="not valid Python"):
        docstring_quotes("def f(:\n")


def test_bullets_and_numbered_items_start_a_clause():
    doc = "Two results:\n* 3 s of travel\n  (``settling_time``)\n1. 4 s\n   (``rise_time``)"
    quotes = quotes_of(doc)
    assert quotes["settling_time"].numbers == (3.0,) and quotes["rise_time"].numbers == (4.0,)
    assert quotes_of("* 1.5 s\n* then (``settling_time``)")["settling_time"].kind == "none"


def test_a_task_may_give_a_name_its_own_unit():
    """units.TASK_UNITS: task 5's final_error is an angle in rad, the others' a length in m."""
    doc = "It stops 2 mm short, 0.1 rad off (``final_error``)."
    assert quotes_of(doc)["final_error"].numbers == approx([0.002])
    assert quotes_of(doc, task=5)["final_error"].numbers == approx([0.1])


# ------------------------------------------------------------------------- comparing


def test_a_quote_checks_the_values_the_way_its_kind_says():
    def verdict(doc: str, key: str, values) -> bool:
        return check_quote(quotes_of(doc)[key], {key: values}) is None

    single = "It settles after about 1.2 s (``settling_time``)."
    assert verdict(single, "settling_time", 1.24) and not verdict(single, "settling_time", 1.26)
    assert verdict(single, "settling_time", [3.0, 1.17, 0.2])  # one of several matches
    assert not verdict(single, "settling_time", [3.0, 0.2])
    listed = "After 1.0, 1.4 and 2 s (``settling_time``)."
    assert verdict(listed, "settling_time", [1.04, 1.36, 2.4])  # in order
    assert not verdict(listed, "settling_time", [1.36, 1.04, 2.4])
    assert verdict(listed, "settling_time", [2.1, 1.0, 1.4, 7.0])  # each among more values
    ranged = "After 1.0 to 1.4 s (``settling_time``)."
    assert verdict(ranged, "settling_time", [0.96, 1.2, 1.449])
    assert not verdict(ranged, "settling_time", [1.2, 1.46])
    assert not verdict(ranged, "settling_time", [1.2, math.nan])
    most = "Up to about 8 % (``overshoot``)."
    assert verdict(most, "overshoot", [0.01, -0.083]) and not verdict(most, "overshoot", [0.07])
    below = "Below 1e-6 m (``max_error``)."
    assert verdict(below, "max_error", [1e-6, -5e-7]) and not verdict(below, "max_error", 1.1e-6)
    above = "At least 0.5 (``modal_damping``)."
    assert verdict(above, "modal_damping", [0.5, 0.9]) and not verdict(above, "modal_damping",
                                                                         0.49)
    records = "Each case after 1.0 to 1.4 s (``cases.settling_time``)."
    assert verdict(records, "cases.settling_time", None) is False  # looked up below
    quote = quotes_of(records)["cases.settling_time"]
    assert check_quote(quote, {"cases": [{"settling_time": 1.1}, {"settling_time": 1.3}]}) \
        is None
    assert "the run gave [1.1, 1.5] s" in check_quote(
        quote, {"cases": {"a": {"settling_time": 1.1}, "b": {"settling_time": 1.5}}})


def test_a_key_the_run_did_not_return_fails_and_a_number_for_a_text_too():
    doc = "It stops (``final_error``) and says so (``status``: 3)."
    problems = quote_problems(script(doc), {"status": "converged"})
    assert problems[0] == "line 3: ``final_error``: the run returned no such entry"
    assert "'converged'" in problems[1] and "not numbers" in problems[1]
    assert quote_problems(script("After 3 s it is done (``success``)."), {"success": True}) == []
    assert quote_problems(script("Done (``success``: 3)."), {"success": True})[0].endswith(
        "not numbers")


def test_a_number_right_after_a_key_whose_unit_does_not_fit_is_reported():
    quote = quotes_of("Fast (``settling_time``: 3 mm).")["settling_time"]
    assert quote.kind == "misfit"
    assert "does not fit its unit 's'" in check_quote(quote, {"settling_time": 3.0})


units_of_length = st.sampled_from([("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)])


@settings(max_examples=80, deadline=None)
@given(st.floats(0.001, 900.0), st.integers(0, 4), units_of_length, st.booleans())
def test_a_written_value_is_read_back_with_the_rounding_of_its_digits(value, digits, unit,
                                                                     after):
    name, scale = unit
    written = f"{value:.{digits}f}"
    text = (f"The error (``max_error``: about {written} {name})." if after else
            f"The error stays at about {written} {name} (``max_error``).")
    quote = quotes_of(text)["max_error"]
    step = 10.0 ** -digits if "." in written else _whole_step(written)
    assert quote.kind == "value" and quote.after == after
    assert quote.numbers == approx([float(written) * scale])
    assert quote.tolerances == approx([0.5 * step * scale])
    inside = (float(written) + 0.9 * 0.5 * step) * scale
    outside = (float(written) + 1.1 * 0.5 * step) * scale
    assert check_quote(quote, {"max_error": inside}) is None
    assert check_quote(quote, {"max_error": outside}) is not None


def _whole_step(written: str) -> float:
    """A whole number's last digit: its trailing zeros are not digits (200: hundreds)."""
    if not written.strip("0"):
        return 1.0
    return 10.0 ** (len(written) - len(written.rstrip("0")))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.05, 50.0), min_size=2, max_size=6), st.sampled_from(["s", "ms"]))
def test_a_range_holds_every_value_and_no_value_outside(values, unit):
    scale = 1e-3 if unit == "ms" else 1.0
    low, high = min(values) / scale, max(values) / scale
    text = f"It settles after {low:.2f} to {high:.2f} {unit} (``settling_time``)."
    quote = quotes_of(text)["settling_time"]
    assert quote.kind == "range"
    inside = [min(max(v, round(low, 2) * scale), round(high, 2) * scale) for v in values]
    assert check_quote(quote, {"settling_time": inside}) is None
    beyond = inside + [(round(high, 2) + 0.01) * scale]
    assert check_quote(quote, {"settling_time": beyond}) is not None
