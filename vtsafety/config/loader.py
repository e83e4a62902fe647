"""Reading and writing scenario YAML with located errors.

PyYAML follows YAML 1.1 (``1e-3`` would load as a string, duplicate keys silently keep the last
value); the loader here resolves YAML 1.2 floats and rejects duplicate keys.  Validation errors are
reported as ``FILE:LINE:COL: [section -> key] message`` using the YAML node marks.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from vtsafety.config.scenario import Scenario
from vtsafety.errors import ConfigError

_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats and duplicate-key rejection."""


_Loader.yaml_implicit_resolvers = {
    key: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:float"]
    for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


class _DuplicateKey(Exception):
    def __init__(self, key, mark):
        super().__init__(key)
        self.key, self.mark = key, mark


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            raise _DuplicateKey(key, key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _marks(node, path=(), out=None) -> dict[tuple, tuple[int, int]]:
    """Map every key path in a composed YAML tree to its (line, column), 1-based."""
    if out is None:
        out = {}
    if node is None:
        return out
    out[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value
            out[path + (key,)] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            _marks(value_node, path + (key,), out)
            # the value's own position, for errors about the value rather than the key
            out[path + (key, "<value>")] = (value_node.start_mark.line + 1, value_node.start_mark.column + 1)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _marks(item, path + (i,), out)
    return out


#: Keys whose values are names or text, never numbers: a plain scalar there keeps its text
#: (``rail_profile: 60E1`` is the profile 60E1, not the YAML 1.2 float 600.0).
TEXT_KEYS = frozenset({"name", "description", "wheel_profile", "rail_profile", "spectrum", "measured_file"})


def _restore_text(node, data) -> None:
    """Put back the source text of plain scalars under :data:`TEXT_KEYS` (in place)."""
    if isinstance(node, yaml.MappingNode) and isinstance(data, dict):
        for key_node, value_node in node.value:
            key = key_node.value
            if key not in data:
                continue
            if (key in TEXT_KEYS and isinstance(value_node, yaml.ScalarNode) and value_node.style is None
                    and not isinstance(data[key], (str, type(None))) and not isinstance(data[key], bool)):
                data[key] = value_node.value
            else:
                _restore_text(value_node, data[key])
    elif isinstance(node, yaml.SequenceNode) and isinstance(data, list):
        for item_node, item in zip(node.value, data):
            _restore_text(item_node, item)


def parse_yaml(text: str, source: str = "<string>") -> tuple[Any, dict]:
    """Parse YAML text; return (data, marks).  Syntax errors become a located ConfigError."""
    try:
        node = yaml.compose(text, Loader=_Loader)
        data = yaml.load(text, Loader=_Loader)
    except _DuplicateKey as exc:
        raise ConfigError(
            f"{source}:{exc.mark.line + 1}:{exc.mark.column + 1}: duplicate key {exc.key!r}"
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        raise ConfigError(f"{where}: invalid YAML: {exc.problem}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: invalid YAML: {exc}") from None
    _restore_text(node, data)
    return data, _marks(node)


def _message(err: dict) -> str:
    kind, msg = err["type"], err["msg"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    msg = re.sub(r"^Value error, ", "", msg)
    msg = re.sub(r"^Input should be ", "must be ", msg)
    msg = re.sub(r"^Assertion failed, ", "", msg)
    return msg


def _location(loc: tuple, marks: dict, *, at_key: bool = False) -> tuple[str, tuple[int, int] | None]:
    path = tuple(p for p in loc if not (isinstance(p, str) and p.startswith("function-")))
    label = " -> ".join(str(p) for p in path) if path else "scenario"
    for cut in range(len(path), -1, -1):
        key = path[:cut]
        if key in marks:
            if cut == len(path) and not at_key:
                return label, marks.get(key + ("<value>",), marks[key])
            return label, marks[key]
    return label, None


def format_validation_error(exc: ValidationError, marks: dict, source: str) -> str:
    """One line per problem: ``FILE:LINE:COL: [a -> b] message``."""
    lines = []
    for err in exc.errors():
        label, pos = _location(tuple(err["loc"]), marks, at_key=err["type"] == "extra_forbidden")
        where = f"{source}:{pos[0]}:{pos[1]}" if pos else source
        if err["type"] == "extra_forbidden":
            parent = tuple(err["loc"])[:-1]
            valid = _valid_keys(parent)
            hint = f" (valid keys: {', '.join(valid)})" if valid else ""
            lines.append(f"{where}: [{label}] unknown key{hint}")
        else:
            lines.append(f"{where}: [{label}] {_message(err)}")
    return "\n".join(lines)


def _valid_keys(path: tuple) -> list[str]:
    model = Scenario
    for part in path:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return []
        annotation = field.annotation
        if isinstance(annotation, type) and hasattr(annotation, "model_fields"):
            model = annotation
        else:
            return []
    return list(model.model_fields)


def scenario_from_text(text: str, *, source: str = "<string>", base_dir: Path | None = None) -> Scenario:
    """Validate scenario YAML text.  Raises ConfigError with located messages."""
    data, marks = parse_yaml(text, source)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}:1:1: a scenario must be a mapping of sections, got {type(data).__name__}")
    context = {"base_dir": Path(base_dir) if base_dir else Path.cwd()}
    try:
        return Scenario.model_validate(data, context=context)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, marks, source)) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file (relative paths inside resolve against its folder)."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: no such scenario file")
    if path.is_dir():
        raise ConfigError(f"{path}: is a directory, expected a scenario YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read scenario ({exc})") from None
    return scenario_from_text(text, source=str(path), base_dir=path.resolve().parent)


def scenario_to_yaml(scenario: Scenario) -> str:
    """The fully resolved scenario (all defaults, SI numbers) as YAML text; it validates again."""
    data = scenario.model_dump(mode="json")
    if data.get("uncertain") is None:
        data.pop("uncertain", None)  # scenarios without uncertain parameters keep their text (and hash)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, allow_unicode=True, width=100)


def scenario_schema_json() -> str:
    """JSON Schema of the scenario."""
    return json.dumps(Scenario.model_json_schema(), indent=2)


__all__ = [
    "format_validation_error",
    "load_scenario",
    "parse_yaml",
    "scenario_from_text",
    "scenario_schema_json",
    "scenario_to_yaml",
]
