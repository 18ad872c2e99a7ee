"""Graphviz of a diagram: SVG through the ``dot`` program, else the .dot text."""

from __future__ import annotations

import pathlib
import shutil
import subprocess

from pydrake.systems.framework import Diagram


def write_diagram_graphviz(diagram: Diagram, out: str | pathlib.Path, max_depth: int = 2) -> tuple[pathlib.Path, str]:
    """Write ``diagram``'s graph; returns (path written, message for the user).

    ``out`` ending in ``.svg`` (or ``.png``/``.pdf``) is rendered with ``dot`` when it is
    installed; without ``dot`` -- or for ``.dot``/``.gv`` -- the graphviz source is written
    next to it as ``<out>.dot`` (or ``out`` itself), and the message says how to render it.
    """
    out = pathlib.Path(out)
    text = diagram.GetGraphvizString(max_depth=max_depth)
    out.parent.mkdir(parents=True, exist_ok=True)
    fmt = out.suffix.lstrip(".").lower()
    if fmt in ("dot", "gv", ""):
        path = out if fmt else out.with_suffix(".dot")
        path.write_text(text)
        return path, f"wrote graphviz source {path}"
    dot = shutil.which("dot")
    if dot is None:
        path = out.with_suffix(".dot")
        path.write_text(text)
        return path, (
            f"graphviz 'dot' was not found, so {out} was not rendered; wrote the graphviz source "
            f"{path} instead (render it with: dot -T{fmt} {path} -o {out})"
        )
    subprocess.run([dot, f"-T{fmt}", "-o", str(out)], input=text, text=True, check=True)
    return out, f"wrote {out}"
