"""Text and PNG summaries of a primitive (``primpc primitives show``)."""

from __future__ import annotations

import pathlib

import numpy as np

from primpc_drake.primitives.primitive import Primitive


def primitive_summary(primitive: Primitive) -> str:
    d = primitive.basis.shape[1]
    meta = primitive.metadata
    lines = [
        f"primitive: {len(primitive.joint_names)} joints, d = {d} components"
        f" (gamma = {meta.get('gamma', '?')}), source: {meta.get('source', 'unknown')}",
        "component  explained  cumulative  coef range [rad]",
    ]
    cumulative = np.cumsum(primitive.explained_variance)
    for j in range(d):
        lines.append(
            f"  phi_{j + 1:<5} {primitive.explained_variance[j]:9.3f}  {cumulative[j]:10.3f}"
            f"  [{primitive.coef_min[j]:+.3f}, {primitive.coef_max[j]:+.3f}]"
        )
    for key in ("how", "created", "script"):
        if key in meta:
            lines.append(f"{key}: {meta[key]}")
    return "\n".join(lines)


def plot_primitive(primitive: Primitive, path: str | pathlib.Path) -> pathlib.Path:
    """Bar chart of each component's joint loadings plus the explained variance, in the
    image format of ``path``'s suffix (ValueError naming ``path`` for one matplotlib cannot write)."""
    from primpc_drake.core.headless_plots import pyplot

    plt = pyplot()
    path = pathlib.Path(path)
    from matplotlib.backend_bases import FigureCanvasBase

    if path.suffix.lstrip(".").lower() not in FigureCanvasBase.get_supported_filetypes():
        kind = repr(path.suffix) if path.suffix else "a file without a suffix"
        raise ValueError(f"{path}: cannot write a plot as {kind}; use .png, .svg or .pdf")

    d = primitive.basis.shape[1]
    fig, axes = plt.subplots(d + 1, 1, figsize=(9, 1.6 * (d + 1)), sharex=False)
    x = np.arange(len(primitive.joint_names))
    for j in range(d):
        axes[j].bar(x, primitive.basis[:, j], color="tab:blue")
        axes[j].set_ylabel(f"phi_{j + 1}")
        axes[j].set_xticks(x, [n.split("/")[-1] for n in primitive.joint_names], fontsize=7)
        axes[j].axhline(0.0, color="k", lw=0.5)
    axes[-1].bar(np.arange(1, d + 1), primitive.explained_variance, color="tab:orange")
    axes[-1].set_xlabel("component")
    axes[-1].set_ylabel("explained var.")
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=100)
    except OSError as exc:
        raise ValueError(f"{path}: cannot write the plot ({exc.strerror or exc})") from None
    finally:
        plt.close(fig)
    return path
