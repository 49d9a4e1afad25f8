"""Fixtures for running the reference task scripts headless in quick mode."""

from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

from planar3dof.tasks import load_task, solution_path  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def run_task(tmp_path):
    """Run task N's solution in quick mode into a temporary folder; return its numbers."""

    def run(number: int) -> dict:
        module = load_task(solution_path(number, ROOT))
        result = module.main(out_dir=tmp_path, quick=True)
        for figure in result["figures"]:
            assert Path(figure).parent == tmp_path
            assert Path(figure).name.startswith(f"task{number:02d}_")
            assert Path(figure).stat().st_size > 1000
        return result

    return run
