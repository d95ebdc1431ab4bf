"""Reading a user's YAML file of a dataclass: refused at once when it cannot be one (too
large, binary), and a value that does not fit its field named by that field's path."""

import dataclasses
import typing
from pathlib import Path

from .errors import one_line

__all__ = ["MAX_EXPANDED_VALUES", "MAX_FILE_BYTES", "check_name", "check_text_file",
           "check_yaml_structure", "locate_field"]

MAX_FILE_BYTES = 1_000_000  # 1 MB: a scenario or a study is a few kB


def check_name(name, where: str) -> None:
    """``ValueError`` unless ``name`` is a plain name: it names an output folder, so no
    path (no separator, not absolute, not ``.`` or ``..``, not empty)."""
    if isinstance(name, str) and (not name or name in (".", "..") or "/" in name
                                  or "\\" in name or "\0" in name):
        raise ValueError(f"{where}: name '{name}' must be a name, not a path "
                         "(it names the output folder)")


def check_text_file(path: Path, kind: str) -> None:
    """``ValueError`` (one line naming the file) for a file larger than
    :data:`MAX_FILE_BYTES` (checked before reading it) or one that is not UTF-8 text."""
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ValueError(f"{kind} file {path} is {size / 1e6:.1f} MB, larger than the "
                         f"{MAX_FILE_BYTES / 1e6:g} MB a {kind} file may be")
    data = path.read_bytes()
    zero = data.find(b"\0")
    try:
        if zero >= 0:
            raise UnicodeDecodeError("utf-8", data, zero, zero + 1, "a NUL byte")
        data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"{kind} file {path} is not a text (UTF-8 YAML) file: binary data "
                         f"at byte {err.start}") from None


#: The most values a YAML file may expand to through its aliases (``*name`` repeats the
#: node ``&name`` where it stands): a scenario or a study has a few thousand.
MAX_EXPANDED_VALUES = 1_000_000


def check_yaml_structure(path: Path, kind: str) -> None:
    """``ValueError`` (one line naming the file) for a mapping that gives a key twice
    (YAML keeps the last silently) or a file whose aliases expand to more than
    :data:`MAX_EXPANDED_VALUES` values (checked on the composed nodes, which share what
    an alias repeats, before anything is expanded).  Syntax errors are left to the
    loader, which names them."""
    import yaml

    try:
        root = yaml.compose(path.read_text(), Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return
    sizes, seen = {}, set()

    def walk(node) -> int:  # the number of values ``node`` expands to
        if id(node) in sizes:
            return sizes[id(node)]
        size = 1
        if isinstance(node, yaml.MappingNode):
            keys = {}
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode) and id(node) not in seen:
                    if key.value in keys:
                        raise ValueError(
                            f"{kind} file {path}: key '{key.value}' given twice (lines "
                            f"{keys[key.value] + 1} and {key.start_mark.line + 1})")
                    keys[key.value] = key.start_mark.line
                size += walk(key) + walk(value)
            seen.add(id(node))
        elif isinstance(node, yaml.SequenceNode):
            size += sum(walk(item) for item in node.value)
        sizes[id(node)] = size
        if size > MAX_EXPANDED_VALUES:
            raise ValueError(f"{kind} file {path} expands to more than "
                             f"{MAX_EXPANDED_VALUES:,} values through its aliases "
                             f"(&name ... *name)")
        return size

    if root is not None:
        walk(root)


def locate_field(schema, path: Path, message: str) -> str | None:
    """The path (``desired.speed``, ``variations[1].range``) of the field of the YAML
    file ``path`` whose value makes loading it as ``schema`` fail with ``message``, or
    None if no single field does."""
    from pydrake.common.yaml import yaml_load

    try:
        data = yaml_load(filename=str(path))
    except Exception:  # noqa: BLE001 - not even untyped YAML: no field to name
        return None
    return _locate(schema, data, message, "")


def _fails_alike(schema, data, message) -> bool:
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    try:
        yaml_load_typed(schema=schema, data=yaml.safe_dump(data))
    except Exception as err:  # noqa: BLE001 - the same failure, whatever its type
        return one_line(err) == message
    return False


def _locate(schema, data, message, prefix):
    if not (dataclasses.is_dataclass(schema) and isinstance(data, dict)) or "_tag" in data:
        return None
    try:
        hints = typing.get_type_hints(schema)
    except Exception:  # noqa: BLE001 - a schema whose hints do not resolve
        hints = {}
    for key, value in data.items():
        if not isinstance(key, str) or key not in hints:
            continue
        try:
            if not _fails_alike(schema, {key: value}, message):
                continue
        except Exception:  # noqa: BLE001 - a value that does not dump: not this one
            continue
        where = f"{prefix}{key}"
        inner = hints[key]
        deeper = None
        if dataclasses.is_dataclass(inner):
            deeper = _locate(inner, value, message, where + ".")
        elif typing.get_origin(inner) is list and isinstance(value, list):
            (item,) = typing.get_args(inner) or (None,)
            if dataclasses.is_dataclass(item):
                for i, entry in enumerate(value):
                    deeper = _locate(item, entry, message, f"{where}[{i}].")
                    if deeper:
                        break
        return deeper or where
    return None
