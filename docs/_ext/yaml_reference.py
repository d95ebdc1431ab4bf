"""``.. yaml-reference:: module.Class``: every YAML field of a config dataclass, read
from the dataclass itself (names, types, defaults) and its docstring, so the reference
follows the code.

Nested config types (dataclasses, Drake's config structs with ``__fields__``, and
``typing.Union`` variants of them, written in YAML with a ``!Tag``) get their own
section below the first, once each.
"""

import dataclasses
import importlib
import inspect
import json
import math
import types
import typing

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

_SCALARS = {str: "string", float: "number", int: "integer", bool: "true/false"}


def _is_config(tp) -> bool:
    return isinstance(tp, type) and (dataclasses.is_dataclass(tp) or hasattr(tp, "__fields__"))


def _fields(cls):
    """``(name, type, default)`` of each field of a dataclass or a Drake config struct."""
    if dataclasses.is_dataclass(cls):
        hints = typing.get_type_hints(cls)
        out = []
        for f in dataclasses.fields(cls):
            if f.default is not dataclasses.MISSING:
                default = f.default
            elif f.default_factory is not dataclasses.MISSING:
                default = f.default_factory()
            else:
                default = dataclasses.MISSING
            out.append((f.name, hints.get(f.name, f.type), default))
        return out
    instance = cls()
    return [(f.name, f.type, getattr(instance, f.name)) for f in cls.__fields__]


def _args(tp):
    return typing.get_args(tp) if typing.get_origin(tp) in (typing.Union, types.UnionType) \
        else ()


def _type_text(tp, prefix) -> str:
    variants = _args(tp)
    if variants:
        texts = [_type_text(v, prefix) for v in variants if v is not type(None)]
        text = " or ".join(texts)
        return text + (" or null" if type(None) in variants else "")
    origin = typing.get_origin(tp)
    if origin in (list, typing.List):
        (item,) = typing.get_args(tp) or (typing.Any,)
        return f"list of {_type_text(item, prefix)}"
    if origin in (dict, typing.Dict):
        key, value = typing.get_args(tp) or (str, typing.Any)
        return f"mapping {_type_text(key, prefix)} -> {_type_text(value, prefix)}"
    if _is_config(tp):
        return f":ref:`{tp.__name__} <{prefix}-{tp.__name__.lower()}>`"
    return _SCALARS.get(tp, getattr(tp, "__name__", str(tp)))


def _default_text(value, tp) -> str:
    if value is dataclasses.MISSING:
        return "(required)"
    if _is_config(type(value)):
        tagged = len([v for v in _args(tp) if _is_config(v)]) > 1
        return f"``!{type(value).__name__} {{}}``" if tagged else "its defaults"
    try:
        text = json.dumps(_plain(value))
    except (TypeError, ValueError):
        text = repr(value)
    return f"``{text}``"


def _plain(value):
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _nested(tp):
    """The config types a field's type refers to (through lists, unions, mappings)."""
    if _is_config(tp):
        return [tp]
    out = []
    for arg in typing.get_args(tp):
        out += _nested(arg)
    return out


def _doc(cls) -> str:
    """A dataclass's docstring (reST); of a Drake config struct only its first paragraph
    (Drake's docstrings are not reST), with where to read the rest."""
    doc = inspect.getdoc(cls) or ""
    if dataclasses.is_dataclass(cls):
        return doc
    first = " ".join(doc.strip().split("\n\n")[0].split())
    return (f"{first} Drake's own config struct; its fields are documented in Drake's "
            f"API reference for ``{cls.__name__}``.")


def _napoleon(doc: str, config) -> str:
    """Google-style sections ("Fields:") of a docstring as reST, as autodoc shows them."""
    if config is None:
        return doc
    from sphinx.ext.napoleon.docstring import GoogleDocstring

    return str(GoogleDocstring(doc, config))


def reference_lines(root, config=None, prefix="yaml") -> list[str]:
    """reST for ``root`` and every config type under it, each once; ``prefix`` makes
    the section labels unique on the site (one reference per page)."""
    lines, queue, seen = [], [root], set()
    while queue:
        cls = queue.pop(0)
        if cls in seen:
            continue
        seen.add(cls)
        lines += [f".. rubric:: {cls.__name__}", f"   :name: {prefix}-{cls.__name__.lower()}",
                  "",
                  f"``{cls.__module__}.{cls.__name__}``", ""]
        doc = _napoleon(_doc(cls), config)
        if doc:
            lines += [*doc.splitlines(), ""]
        rows = _fields(cls)
        if not rows:
            lines += ["No fields: write ``{}`` (with its tag where it is one of a variant).",
                      ""]
            continue
        lines += [".. list-table::", "   :header-rows: 1", "   :widths: 20 40 40", "",
                  "   * - field", "     - type", "     - default"]
        for name, tp, default in rows:
            lines += [f"   * - ``{name}``", f"     - {_type_text(tp, prefix)}",
                      f"     - {_default_text(default, tp)}"]
            for sub in _nested(tp):
                if sub not in seen:
                    queue.append(sub)
            variants = [v for v in _args(tp) if _is_config(v)]
            if len(variants) > 1:
                tags = ", ".join(f"``!{v.__name__}``" for v in variants)
                lines[-2] += f" (one of, by YAML tag: {tags})"
        lines.append("")
    return lines


class YamlReference(SphinxDirective):
    required_arguments = 1

    def run(self):
        module, _, name = self.arguments[0].rpartition(".")
        cls = getattr(importlib.import_module(module), name)
        prefix = "yaml-" + self.env.docname.replace("/", "-")
        text = StringList(reference_lines(cls, self.env.app.config, prefix),
                          source=f"yaml-reference {cls.__name__}")
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(text, 0, node, match_titles=True)
        return node.children


def setup(app):
    app.add_directive("yaml-reference", YamlReference)
    return {"parallel_read_safe": True, "version": "1"}
