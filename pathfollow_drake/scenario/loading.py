"""Scenarios from names and YAML files: the named scenarios of ``scenarios.yaml`` beside
this module, a user's file with the same fields (any field left out keeps its default),
or YAML text, read with Drake's ``yaml_load_typed`` and checked.
"""

from pathlib import Path as FilePath

from pydrake.common.yaml import yaml_load, yaml_load_typed

from ..common.errors import one_line
from ..common.yaml_files import check_name
from .legacy import _migrate
from .scenario import Scenario

__all__ = ["list_scenarios", "load_scenario", "load_typed"]


_NAMED = FilePath(__file__).with_name("scenarios.yaml")


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return list(yaml_load(filename=str(_NAMED)).keys())


def load_typed(schema, named_file, text: str, kind: str):
    """An object of dataclass ``schema``: the entry ``text`` of the YAML file
    ``named_file`` (the package's named ones), or the YAML file ``text``.

    Returns ``(object, path)`` with ``path`` the file read (None for a named entry).
    Raises ``ValueError`` with one line, naming the ``kind`` ("scenario", "study") and
    the file, for an unknown name, a missing, malformed, binary or too large file
    (:data:`~pathfollow_drake.common.yaml_files.MAX_FILE_BYTES`, refused before reading it),
    an unknown field, a value that does not fit its field (the field named), or a
    ``name`` that is a path rather than a name.
    """
    from ..common.yaml_files import check_text_file, check_yaml_structure, locate_field

    names = list(yaml_load(filename=str(named_file)).keys())
    path = None
    try:
        if text in names:
            value = yaml_load_typed(schema=schema, filename=str(named_file), child_name=text)
        else:
            path = FilePath(text)
            if path.suffix.lower() not in (".yaml", ".yml"):
                raise ValueError(f"unknown {kind} '{text}' (named: {', '.join(names)};"
                                 " or give a .yaml file)")
            if not path.is_file():
                raise ValueError(f"{kind} file not found: {text}")
            check_text_file(path, kind)
            check_yaml_structure(path, kind)
            try:
                value = yaml_load_typed(schema=schema, filename=str(path))
            except Exception as err:  # noqa: BLE001 - yaml and pydrake raise many kinds
                message = one_line(err)
                where = locate_field(schema, path, message)
                raise ValueError(f"cannot read {kind} file {text}: "
                                 + (f"field '{where}': " if where else "") + message) from None
    except ValueError:
        raise
    except OSError as err:
        raise ValueError(f"cannot read {kind} file {text}: {err.strerror or one_line(err)}"
                         ) from None
    except Exception as err:  # noqa: BLE001 - yaml and pydrake raise many kinds
        raise ValueError(f"cannot read {kind} {text}: {one_line(err)}") from None
    if not isinstance(value, schema):
        raise ValueError(f"{kind} {text} is not a mapping of {kind} fields")
    check_name(getattr(value, "name", None), f"{kind} {text}")
    return value, path


def load_scenario(name_or_path) -> Scenario:
    """A named scenario (``paper``, ``paper-ideal``, ...) or a YAML file of a Scenario.

    Raises ``ValueError`` with a one-line message for an unknown name, a missing or
    malformed file, or an unknown field.
    """
    if isinstance(name_or_path, Scenario):
        _migrate(name_or_path)  # deprecated fields set by assignment
        return name_or_path
    scenario, path = load_typed(Scenario, _NAMED, str(name_or_path), "scenario")
    _migrate(scenario)  # the loader sets the fields after construction
    if path is None:
        return scenario
    if scenario.model_file and not FilePath(scenario.model_file).is_absolute():
        # a model file named in a scenario file is found relative to that file
        scenario.model_file = str((path.parent / scenario.model_file).resolve())
    return scenario
