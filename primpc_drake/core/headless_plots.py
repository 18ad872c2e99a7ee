"""matplotlib's pyplot on the Agg backend, whatever ``MPLBACKEND`` says.

Every PNG this package writes goes through :func:`pyplot`. Agg ships with matplotlib
and needs no display, so plots are written on a headless box, over ssh and in a
campaign worker alike. ``MPLBACKEND`` naming an unknown backend would otherwise make
``import matplotlib`` itself raise, and one naming a GUI backend would open windows or
warn; the files are the same on every backend, so the variable is not consulted.
"""

from __future__ import annotations

import os
import sys
import threading

_LOCK = threading.Lock()


def pyplot():
    """``matplotlib.pyplot``, its backend switched to Agg (ignoring ``MPLBACKEND``)."""
    with _LOCK:
        if "matplotlib" not in sys.modules:
            # matplotlib validates MPLBACKEND on import: an unknown name raises there.
            saved = os.environ.pop("MPLBACKEND", None)
            try:
                import matplotlib
            finally:
                if saved is not None:
                    os.environ["MPLBACKEND"] = saved
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        return plt
