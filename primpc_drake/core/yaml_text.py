"""Checks on YAML text before any loader reads it: duplicate keys (PyYAML and Drake keep the
last silently, so a typo'd copy of a field would win unseen) and runaway nesting, each
named with the file and line."""

from __future__ import annotations

import yaml

MAX_DEPTH = 64


def check_yaml_text(text: str, source: str) -> None:
    """ValueError naming ``source`` for unparsable YAML, a key given twice in one mapping,
    or nesting deeper than :data:`MAX_DEPTH`. Tags are left to the loaders."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise ValueError(f"{source}: not valid YAML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise ValueError(f"{source}: nested too deeply to be a config") from None
    stack = [(root, 0)] if root is not None else []
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise ValueError(f"{source}: nested deeper than {MAX_DEPTH} levels (line {node.start_mark.line + 1})")
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode):
                    if key.value in seen:
                        raise ValueError(
                            f"{source}: key {key.value!r} appears twice in one mapping (lines "
                            f"{seen[key.value]} and {key.start_mark.line + 1}); keep one"
                        )
                    seen[key.value] = key.start_mark.line + 1
                stack.append((value, depth + 1))
        elif isinstance(node, yaml.ScalarNode) and node.tag.startswith("!"):
            raise ValueError(
                f"{source}: the tag {node.tag} on {node.value!r} (line {node.start_mark.line + 1}): "
                "tags name a type for a mapping (optimizer: !MppiConfig {...}), not a value"
            )
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, depth + 1) for item in node.value)
