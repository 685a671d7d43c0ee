"""The notebooks of ``notebooks/`` (issue 6, "Notebooks"): stored without outputs, and every one runs.

Each notebook is executed headless with nbclient (kernel ``python3``, i.e. ipykernel in this
interpreter) in the small setting (``MNHS_NB_SMALL=1``) from a temporary working directory; the executed
copy stays in memory, nothing is written into the repository. A cell that raises fails the test with the
cell's source and traceback.
"""
from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
EXPECTED = ["01_mnhs_vs_astar_maze", "02_four_tests", "03_chunk_size", "04_ompl_comparison",
            "05_execution_pybullet"]


def _notebooks() -> list[Path]:
    return sorted(NOTEBOOKS.glob("*.ipynb"))


def test_the_five_notebooks_are_there():
    assert [p.stem for p in _notebooks()] == EXPECTED


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path: Path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{path.name} has no code cells"
    dirty = [i for i, c in enumerate(nb.cells)
             if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count") is not None)]
    assert not dirty, (f"{path.name}: cells {dirty} carry outputs or an execution count; "
                       "strip them before committing (notebooks/README.md)")


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.stem)
def test_notebook_runs_in_the_small_setting(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    from nbclient import NotebookClient

    monkeypatch.setenv("MNHS_NB_SMALL", "1")  # the kernel inherits the environment
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    ran = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in ran)
    errors = [o for c in ran for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    images = sum("image/png" in o.get("data", {}) for c in ran for o in c.get("outputs", []))
    assert images >= 1, f"{path.name} drew no figure"


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.stem)
def test_results_are_computed_not_typed(path: Path):
    """Issue 13: the agreement with the paper is a table the code computes, and each notebook says its
    run time at the top; no markdown cell carries a results table or a verdict."""
    nb = nbformat.read(path, as_version=4)
    md = [c.source for c in nb.cells if c.cell_type == "markdown"]
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    typed = [s for s in md if any(line.startswith("|") and ("agree" in line or "differ" in line)
                                  for line in s.splitlines())]
    assert not typed, f"{path.name}: a markdown cell holds a typed agreement table"
    assert "**agree" in code and "**differ" in code, f"{path.name}: no computed verdicts"
    assert "Run time" in md[0] and "RUNTIME_FULL" not in md[0], f"{path.name}: no run time at the top"
    assert "notebook run time" in code
