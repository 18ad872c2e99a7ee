import os
import pathlib
import warnings

# Offline machines keep the menagerie models beside the checkout; CI sets this too.
_SHARED = pathlib.Path(__file__).resolve().parents[1].parent / "shared" / "menagerie"
if "MENAGERIE_ROOT" not in os.environ and _SHARED.is_dir():
    os.environ["MENAGERIE_ROOT"] = str(_SHARED)
import primpc_drake  # noqa: E402,F401 -- makes a relative MENAGERIE_ROOT absolute before any kernel starts

warnings.filterwarnings("ignore", message="Attach conflict")
