"""The notebooks run top to bottom (small settings: each takes seconds) and print what
they are stored with (they are committed executed: ``tools/execute_notebooks.py``)."""

from __future__ import annotations

import pathlib
import runpy

import pytest

pytestmark = pytest.mark.slow  # closed loops, processes, notebooks: deselect with -m 'not slow'

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
# execute / errors / compare / normalize_text (tools/execute_notebooks.py writes the outputs).
EXECUTE = runpy.run_path(str(ROOT / "tools" / "execute_notebooks.py"))
NOTEBOOK_FIGURES = [
    [
        o["data"]["image/png"]
        for c in nbformat.read(p, as_version=4).cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if "image/png" in o.get("data", {})
    ]
    for p in NOTEBOOKS[1:]
]


def test_the_three_notebooks_are_there():
    assert [p.name for p in NOTEBOOKS] == [
        "01_getting_started.ipynb",
        "02_primitives.ipynb",
        "03_campaign_results.ipynb",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_its_stored_outputs_are_current(path):
    notebook = nbformat.read(path, as_version=4)
    stored = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert any(cell.get("outputs") for cell in stored), (
        f"{path.name} is stored without outputs: run python tools/execute_notebooks.py"
    )
    fresh = EXECUTE["execute"](path)
    assert not EXECUTE["errors"](fresh)
    problems = EXECUTE["compare"](notebook, fresh)
    assert not problems, (
        f"{path.name}: the stored outputs are not what it prints now; rerun "
        "python tools/execute_notebooks.py\n" + "\n".join(problems)
    )


def test_the_comparison_sees_a_changed_number_and_a_changed_figure():
    path = NOTEBOOKS[0]
    stored = nbformat.read(path, as_version=4)
    changed = nbformat.read(path, as_version=4)
    printed = next(
        o
        for c in changed.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if "accumulated_rotation_deg" in o.get("text", "")
    )
    printed["text"] = printed["text"].replace("'accumulated_rotation_deg': ", "'accumulated_rotation_deg': 1")
    figure = next(
        o
        for c in changed.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if "image/png" in o.get("data", {})
    )
    other = next(o for c in NOTEBOOK_FIGURES for o in c)  # a figure of another notebook
    figure["data"]["image/png"] = other
    problems = EXECUTE["compare"](stored, changed)
    assert len(problems) == 2 and "printed" in problems[0] and "figure changed" in problems[1]
    # Wall-clock times, temporary folders and addresses are not differences.
    assert (
        EXECUTE["normalize_text"](
            "0.30 s simulated in 0.13 s wall, mean update 11.8 ms wall, "
            "/tmp/primpc-nb1-52m8oobw/diagram.svg <Legend at 0x7f68af82d250>"
        )
        == "0.30 s simulated in … s wall, mean update … ms wall, <tmp>/primpc-nb1/diagram.svg <Legend at 0x…>"
    )
