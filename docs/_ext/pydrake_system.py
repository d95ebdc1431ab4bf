"""``.. pydrake_system::``: a system's port block, drawn as Drake's documentation draws
it: the system's name in a box, input ports on the left with arrows in, output ports on
the right with arrows out.

The directive's body is YAML (as in Drake's own docstrings)::

    .. pydrake_system::

        name: KinematicPlanner
        input_ports:
        - state
        - path_state
        output_ports:
        - z_ref

HTML builders get an HTML table; other builders a literal block of the same text.
"""

import html

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive

_STYLE = {
    "outer": "margin: 0.8em auto; border-collapse: collapse;",
    "port": "padding: 2px 6px; white-space: nowrap; border: none; font-family: monospace;",
    "box": ("border: 2px solid #555; padding: 8px 20px; vertical-align: middle; "
            "background: #f0f0f0; font-weight: bold; text-align: center;"),
}


def _ports(names, side):
    arrow = "&rarr;"
    rows = []
    for name in names or []:
        text = html.escape(str(name))
        label = f"{text}&nbsp;{arrow}" if side == "in" else f"{arrow}&nbsp;{text}"
        align = "right" if side == "in" else "left"
        rows.append(f'<tr><td style="{_STYLE["port"]} text-align: {align};">{label}</td></tr>')
    return ('<table style="border-collapse: collapse; margin: 0;">' + "".join(rows)
            + "</table>")


def system_html(spec: dict) -> str:
    """The port block of ``spec`` (``name``, ``input_ports``, ``output_ports``) as HTML."""
    name = html.escape(str(spec.get("name", "")))
    return (f'<table class="pydrake-system" style="{_STYLE["outer"]}"><tr>'
            f'<td style="vertical-align: middle; border: none;">'
            f'{_ports(spec.get("input_ports"), "in")}</td>'
            f'<td class="pydrake-box" style="{_STYLE["box"]}">{name}</td>'
            f'<td style="vertical-align: middle; border: none;">'
            f'{_ports(spec.get("output_ports"), "out")}</td>'
            "</tr></table><!-- /pydrake-system -->")


class PydrakeSystem(Directive):
    has_content = True

    def run(self):
        text = "\n".join(self.content)
        try:
            spec = yaml.safe_load(text) or {}
        except yaml.YAMLError as err:
            raise self.error(f"pydrake_system: not YAML: {err}") from None
        if not isinstance(spec, dict) or "name" not in spec:
            raise self.error("pydrake_system: needs a mapping with a name")
        return [nodes.raw("", system_html(spec), format="html"),
                nodes.literal_block(text, text, classes=["only-non-html"])]


def _drop_fallback(app, doctree, docname):
    """HTML: the drawn block replaces the literal text."""
    if app.builder.format != "html":
        return
    for node in list(doctree.findall(nodes.literal_block)):
        if "only-non-html" in node.get("classes", []):
            node.parent.remove(node)


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystem)
    app.connect("doctree-resolved", _drop_fallback)
    return {"parallel_read_safe": True, "version": "1"}
