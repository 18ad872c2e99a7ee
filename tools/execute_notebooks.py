"""Execute the notebooks and store their outputs, made deterministic, in notebooks/*.ipynb.

The notebooks are committed executed, so a reader on the web sees their numbers and
plots. They run at tiny settings from fixed seeds (seconds each), and what still differs
between two runs is replaced before storing: wall-clock times (printed as ``... ms wall``
/ ``... s wall`` or in a report's ``mean update [ms]`` column), temporary folders, object
addresses, timestamps, execution metadata, and how printed text was split into stream
outputs. A cell tagged ``output-varies`` (its output
depends on the machine, e.g. whether graphviz is installed) is stored but not compared.

``tests/test_notebooks.py`` executes every notebook and compares its outputs with the
stored ones (:func:`compare`: text exactly, images by pixels), so a change that changes a
notebook's results fails until the notebooks are executed again:

    python tools/execute_notebooks.py            # rewrite notebooks/*.ipynb
    python tools/execute_notebooks.py --check    # compare only (what the test does)
"""

from __future__ import annotations

import argparse
import base64
import copy
import io
import os
import pathlib
import re
import sys
from unittest import mock

NOTEBOOKS = pathlib.Path(__file__).resolve().parents[1] / "notebooks"
VARIES_TAG = "output-varies"
WALL = "…"
_RULES = [
    (re.compile(r"\d+(?:\.\d+)?( m?s wall)"), WALL + r"\1"),  # 0.13 s wall, 11.8 ms wall
    (re.compile(r"(run in )\d+(?:\.\d+)?( s)"), r"\1" + WALL + r"\2"),  # CampaignRunSummary.describe
    (re.compile(r"(in )\d+(?:\.\d+)?( trial-hours of wall time)"), r"\1" + WALL + r"\2"),
    (re.compile(r"\S*(primpc-nb\d)-[A-Za-z0-9_]+"), r"<tmp>/\1"),  # tempfile.mkdtemp folders
    (re.compile(r" at 0x[0-9a-f]+>"), " at 0x…>"),  # object reprs
    (re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(?:\.\d+)?(?:[+-]\d\d:\d\d|Z)?"), "<timestamp>"),
]
_WALL_COLUMNS = ("mean update [ms]",)  # markdown-table columns that hold wall-clock times


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else value


def _wall_columns(text: str) -> str:
    """Blank the wall-clock columns of markdown tables."""
    lines, columns = text.split("\n"), None
    for i, line in enumerate(lines):
        if not line.startswith("|"):
            columns = None
            continue
        cells = line.split("|")
        if columns is None:
            columns = [j for j, c in enumerate(cells) if c.strip() in _WALL_COLUMNS]
        elif not set(line) <= set("|-: "):
            for j in columns:
                if j < len(cells) - 1:
                    cells[j] = f" {WALL} "
            lines[i] = "|".join(cells)
    return "\n".join(lines)


def normalize_text(text: str) -> str:
    for pattern, replacement in _RULES:
        text = pattern.sub(replacement, text)
    return _wall_columns(text)


def normalize(notebook):
    """A copy of ``notebook`` with deterministic outputs (module docstring)."""
    notebook = copy.deepcopy(notebook)
    count = 0
    for cell in notebook.cells:
        cell.metadata.pop("execution", None)
        if cell.cell_type != "code":
            continue
        count += 1
        cell.execution_count = count
        # How printed text is split into stream outputs depends on when the kernel flushed.
        merged = []
        for output in cell.get("outputs", []):
            if (
                output.get("output_type") == "stream"
                and merged
                and merged[-1].get("output_type") == "stream"
                and merged[-1].get("name") == output.get("name")
            ):
                merged[-1]["text"] = _text(merged[-1]["text"]) + _text(output["text"])
            else:
                merged.append(output)
        cell["outputs"] = merged
        for output in cell.get("outputs", []):
            if "execution_count" in output:
                output["execution_count"] = count
            if "text" in output:
                output["text"] = normalize_text(_text(output["text"]))
            for mime, value in output.get("data", {}).items():
                if mime.startswith("text/") or mime == "image/svg+xml":
                    output["data"][mime] = normalize_text(_text(value))
    return notebook


def execute(path: pathlib.Path, timeout_s: float = 180.0):
    """Run ``path`` top to bottom in this interpreter's kernel; returns the notebook."""
    import nbclient
    import nbformat
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME

    notebook = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        notebook,
        timeout=timeout_s,
        kernel_name=NATIVE_KERNEL_NAME,
        record_timing=False,
        resources={"metadata": {"path": str(path.parent)}},
    )
    with mock.patch.dict(os.environ):
        os.environ.pop("PRIMPC_CAMPAIGN_DIR", None)  # notebook 3 runs its own tiny campaign
        client.execute()
    return notebook


def errors(notebook) -> list[str]:
    return [
        f"{o.get('ename')}: {o.get('evalue')}"
        for cell in notebook.cells
        if cell.cell_type == "code"
        for o in cell.get("outputs", [])
        if o.get("output_type") == "error"
    ]


def _image_difference(stored: str, fresh: str) -> float:
    """Mean absolute pixel difference (0..1) of two base64 PNGs; 1 for different sizes."""
    import matplotlib.image
    import numpy as np

    a = matplotlib.image.imread(io.BytesIO(base64.b64decode(stored)), format="png")
    b = matplotlib.image.imread(io.BytesIO(base64.b64decode(fresh)), format="png")
    return 1.0 if a.shape != b.shape else float(np.mean(np.abs(a - b)))


def compare(stored, fresh, image_tolerance: float = 1e-3) -> list[str]:
    """Differences between a stored notebook's outputs and a fresh run's (both normalised):
    text exactly, PNGs by mean pixel difference (float noise between machines may move an
    antialiased pixel; a changed result moves whole curves). Empty: they agree."""
    stored, fresh = normalize(stored), normalize(fresh)
    problems = []
    codes = [(a, b) for a, b in zip(stored.cells, fresh.cells) if a.cell_type == "code"]
    if len(stored.cells) != len(fresh.cells):
        return [f"{len(stored.cells)} cells stored, {len(fresh.cells)} run"]
    for k, (a, b) in enumerate(codes, start=1):
        if a.source != b.source:
            return [f"code cell {k}: the stored source differs from the notebook run"]
        if VARIES_TAG in a.metadata.get("tags", []):
            continue
        outputs_a, outputs_b = a.get("outputs", []), b.get("outputs", [])
        if [o.get("output_type") for o in outputs_a] != [o.get("output_type") for o in outputs_b]:
            problems.append(
                f"code cell {k}: outputs {[o.get('output_type') for o in outputs_a]} stored, "
                f"{[o.get('output_type') for o in outputs_b]} now"
            )
            continue
        for oa, ob in zip(outputs_a, outputs_b):
            if oa.get("text") != ob.get("text"):
                problems.append(f"code cell {k}: printed\n{_text(ob.get('text'))}\nstored\n{_text(oa.get('text'))}")
            data_a, data_b = oa.get("data", {}), ob.get("data", {})
            if sorted(data_a) != sorted(data_b):
                problems.append(f"code cell {k}: output types {sorted(data_a)} stored, {sorted(data_b)} now")
                continue
            for mime in data_a:
                if mime == "image/png":
                    diff = _image_difference(data_a[mime], data_b[mime])
                    if diff > image_tolerance:
                        problems.append(f"code cell {k}: the figure changed (mean pixel difference {diff:.4f})")
                elif data_a[mime] != data_b[mime]:
                    problems.append(
                        f"code cell {k}: {mime} differs:\n{_text(data_b[mime])[:2000]}\nstored\n"
                        f"{_text(data_a[mime])[:2000]}"
                    )
    return problems


def main(argv: list[str] | None = None) -> int:
    import nbformat

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare with the stored outputs, write nothing")
    parser.add_argument("notebooks", nargs="*", type=pathlib.Path, help="default: notebooks/*.ipynb")
    args = parser.parse_args(argv)
    paths = args.notebooks or sorted(NOTEBOOKS.glob("*.ipynb"))
    status = 0
    for path in paths:
        fresh = execute(path)
        failed = errors(fresh)
        if failed:
            print(f"{path.name}: error(s) {failed}", file=sys.stderr)
            status = 1
            continue
        if args.check:
            problems = compare(nbformat.read(path, as_version=4), fresh)
            print(f"{path.name}: {'outputs current' if not problems else 'OUTDATED'}")
            for problem in problems:
                print("  " + problem.replace("\n", "\n  "))
            status |= bool(problems)
        else:
            nbformat.write(normalize(fresh), path)
            print(f"{path.name}: executed, outputs stored ({path.stat().st_size // 1024} KiB)")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
