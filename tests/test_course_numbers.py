"""Tests of the walk over a task's numbers and their record (planar3dof.course.numbers)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planar3dof.course.numbers import (
    NUMBERS_FILE,
    jsonable,
    number_paths,
    read_numbers,
    record_numbers,
    result_numbers,
    values_at,
)

RESULT = {
    "figures": ["a.png"],
    "Kp": np.array([181.3, 45.9, 5.3]),
    "final_error": np.float64(1.2e-6),
    "ok": np.bool_(True),
    "regular": [{"name": "t1", "final_error": 1e-4, "q": [1, 2]},
                {"name": "t2", "final_error": 6e-4, "q": [3, 4]}],
    "cases": {"soft": {"overshoot": 0.09}, "stiff": {"overshoot": 0.1}},
    "singular": {"late": {"max_error": 0.02}, "min": 0.06},
    "noise": {"eq. 18a": 1.2},
    "status": "singular",
}


def test_values_at_steps_into_dicts_and_every_record_of_a_sub_table():
    assert values_at(RESULT, "final_error") == [RESULT["final_error"]]
    assert values_at(RESULT, "regular.final_error") == [1e-4, 6e-4]  # a list of records
    assert values_at(RESULT, "regular.q") == [[1, 2], [3, 4]]
    assert values_at(RESULT, "cases.overshoot") == [0.09, 0.1]  # a dict of records
    assert values_at(RESULT, "cases.soft.overshoot") == [0.09]  # one record by its name
    assert values_at(RESULT, "singular.late.max_error") == [0.02]
    assert values_at(RESULT, "noise.eq. 18a") == [1.2]  # a key with a dot in it
    assert values_at(RESULT, "cases") == [RESULT["cases"]]
    for missing in ("final", "regular.missing", "cases.soft.peak", "Kp.x", "status.x"):
        assert values_at(RESULT, missing) is None, missing
    for bad in ("", None, 3):
        with pytest.raises(ValueError, match="key"):
            values_at(RESULT, bad)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=5), st.booleans())
def test_every_row_of_the_table_has_its_values(values, as_dict):
    """Each name number_paths gives for a sub-table has one value per record, in order."""
    records = [{"name": f"c{i}", "x": v, "y": [v, -v]} for i, v in enumerate(values)]
    table = {r["name"]: {k: r[k] for k in ("x", "y")} for r in records} if as_dict else records
    result = {"cases": table, "top": values[0]}
    assert number_paths(result) == ["cases.x", "cases.y", "top"]
    assert values_at(result, "cases.x") == values
    assert values_at(result, "cases.y") == [[v, -v] for v in values]
    assert values_at(result, "top") == [values[0]]


def test_jsonable_gives_plain_json_data():
    data = result_numbers(RESULT)
    assert "figures" not in data
    assert data["Kp"] == [181.3, 45.9, 5.3] and type(data["ok"]) is bool
    assert type(data["final_error"]) is float and data["status"] == "singular"
    assert json.loads(json.dumps(data)) == data
    assert jsonable({1: (np.int64(3), Path("x/y.png"), None, math.inf)}) == \
        {"1": [3, str(Path("x/y.png")), None, math.inf]}
    with pytest.raises(ValueError, match="dict"):
        result_numbers([1, 2])


def test_record_numbers_adds_to_the_record_and_replaces_it_in_one_step(tmp_path, monkeypatch):
    target = record_numbers(tmp_path, {5: {"a": 1.0}, 12: {"b": [1, 2]}})
    assert target == tmp_path / NUMBERS_FILE
    assert read_numbers(target) == {5: {"a": 1.0}, 12: {"b": [1, 2]}}
    record_numbers(tmp_path, {5: {"a": 2.0}, 3: {"c": math.nan}})
    again = read_numbers(target)
    assert list(again) == [3, 5, 12] and again[5] == {"a": 2.0} and math.isnan(again[3]["c"])
    assert json.loads(target.read_text(encoding="utf-8"))["about"].startswith("written by")
    if os.name == "posix":  # readable like any file written here, not private to its writer
        mask = os.umask(0)
        os.umask(mask)
        assert target.stat().st_mode & 0o777 == 0o666 & ~mask
    # the new text goes to a temporary file that replaces the record: a failed write leaves
    # the record as it was and no temporary file behind
    before = target.read_bytes()

    def broken_replace(source, destination):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        record_numbers(tmp_path, {7: {"d": 1.0}})
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [NUMBERS_FILE]
    monkeypatch.undo()
    for bad in ({0: {}}, {"5": {}}, {True: {}}, {5: {"x": object()}}):
        with pytest.raises(ValueError):
            record_numbers(tmp_path, bad)
    assert target.read_bytes() == before


def test_an_unreadable_record_is_reported_and_then_started_anew(tmp_path):
    target = tmp_path / NUMBERS_FILE
    with pytest.raises(FileNotFoundError):
        read_numbers(target)
    for text in ("not json", "[1, 2]", '{"tasks": {"x": {}}}', '{"tasks": {"5": 3}}'):
        target.write_text(text)
        with pytest.raises(ValueError, match="not a record of task numbers"):
            read_numbers(target)
    record_numbers(tmp_path, {2: {"a": 1}})
    assert read_numbers(target) == {2: {"a": 1}}
