"""Primitive-informed sampling-based MPC for multi-fingered hands (Drake + MuJoCo)."""

import os as _os

__version__ = "0.1.0"

# A relative MENAGERIE_ROOT means "relative to where it was given": made absolute once,
# here, so that subprocesses, campaign workers and notebook kernels started in other
# folders (notebooks/ runs its kernels there) find the same models.
if _os.environ.get("MENAGERIE_ROOT") and not _os.path.isabs(_os.environ["MENAGERIE_ROOT"]):
    _os.environ["MENAGERIE_ROOT"] = _os.path.abspath(_os.environ["MENAGERIE_ROOT"])
