"""Leaf helpers every layer may import (and which import nothing of the package):
typed values from YAML/CLI mappings (``typed_values``) and output-path checks (``paths``)."""
