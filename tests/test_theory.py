"""The worked answers in solutions/theory/: complete, and every pointer into the code is real.

The claims the answers make that can be computed are tested next to them, in
tests/theory/test_theory_2_N.py.
"""

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
THEORY = ROOT / "solutions" / "theory"
#: Problems per lab section (34 in all).
PROBLEMS = {"2.2": 3, "2.3": 6, "2.4": 4, "2.5": 7, "2.6": 8, "2.7": 6}
ALL = [f"{section}.{k}" for section, n in PROBLEMS.items() for k in range(1, n + 1)]
HEADING = re.compile(r"^### Problem (\d\.\d\.\d+)\s*$", re.MULTILINE)
POINTER = re.compile(r"`([^`\s]+)`")


def sections() -> dict[str, str]:
    return {section: (THEORY / f"section-{section}.md").read_text(encoding="utf-8")
            for section in PROBLEMS}


def test_there_are_34_problems():
    assert len(ALL) == 34


@pytest.mark.parametrize("section", PROBLEMS)
def test_every_problem_of_a_section_has_one_answer_in_order(section):
    text = sections()[section]
    found = HEADING.findall(text)
    expected = [p for p in ALL if p.startswith(section + ".")]
    assert found == expected, f"section {section}: headings {found}, expected {expected}"
    for block in HEADING.split(text)[2::2]:  # the text after each heading
        first = block.strip().splitlines()[0]
        assert first.startswith("**Answer:**"), f"section {section}: no one-line answer: {first}"
        assert "Code:" in block or "code:" in block.lower()


def test_the_index_lists_every_problem_and_links_every_section():
    index = (THEORY / "README.md").read_text(encoding="utf-8")
    for problem in ALL:
        assert re.search(rf"\b{re.escape(problem)}\b", index), f"index misses {problem}"
    for section in PROBLEMS:
        assert f"section-{section}.md" in index


def _resolve(name: str):
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            obj = getattr(obj, attribute)
        return obj
    raise ImportError(name)


def pointers(text: str) -> list[str]:
    names = []
    for span in POINTER.findall(text):
        span = span.rstrip(".,;:")
        if re.fullmatch(r"planar3dof(\.\w+)+(\(\))?", span):
            names.append(span.removesuffix("()"))
        elif re.fullmatch(r"[\w./-]+\.(py|md|png|gif)", span) and "/" in span:
            names.append(span)
    return names


@pytest.mark.parametrize("section", PROBLEMS)
def test_every_code_pointer_resolves(section):
    found = pointers(sections()[section])
    assert found, f"section {section} points at no code"
    for name in found:
        if "/" in name:
            assert (ROOT / name).exists(), f"section {section}: {name} does not exist"
        else:
            try:
                _resolve(name)
            except (ImportError, AttributeError):
                pytest.fail(f"section {section}: {name} is not a function, class or module")


def test_embedded_figures_exist_and_diagrams_are_mermaid_flowcharts():
    for section, text in sections().items():
        for path in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
            assert (THEORY / path).resolve().exists(), f"section {section}: missing {path}"
        for block in re.findall(r"```mermaid\n(.*?)```", text, flags=re.DOTALL):
            assert re.match(r"\s*(flowchart|graph) (LR|RL|TB|TD|BT)\b", block), block[:60]
    # drawn: Problem 2.3.6 and Fig. 2 (2.3), Fig. 3 (2.4), Problems 2.7.1 and 2.7.4 (2.7), Fig. 5
    schemes = {"2.3": 2, "2.4": 1, "2.7": 2}
    for section, least in schemes.items():
        assert sections()[section].count("```mermaid") >= least, section
    assert sum(text.count("```mermaid") for text in sections().values()) >= 6


def test_the_readme_links_the_theory_index():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "## Theory" in readme and "solutions/theory/README.md" in readme
