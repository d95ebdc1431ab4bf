"""The package's layers and its import graph, read from the code.

:data:`LAYERS` states the one direction of dependency: a subpackage may import only the
subpackages of the layers below its own.  :func:`import_graph` reads every import
statement of the package (those inside functions too) with :mod:`ast`;
``tests/test_architecture.py`` fails on a circle or on an import against the layers,
and the ``.. architecture-diagram::`` directive draws the layers and the imports
between them for the architecture page (``docs/architecture.md``).
"""

import ast
from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "pathfollow_drake"

#: Top to bottom; the subpackages of one layer do not import each other.
LAYERS = [
    ("cli",),
    ("study",),
    ("run",),
    ("scenario",),
    ("visualization",),
    ("plants",),
    ("systems",),
    ("robot", "paths"),
    ("common",),
]
#: What each subpackage is, for the picture.
ROLES = {
    "cli": "command line",
    "study": "studies on Dask",
    "run": "build, simulate, results",
    "scenario": "dataclasses, YAML",
    "visualization": "Meshcat",
    "plants": "reduced and contact plants",
    "systems": "path source, planner, controller",
    "robot": "model file, dynamics, limits",
    "paths": "Bishop frames",
    "common": "errors, numerics, Drake versions",
}
#: Modules outside the layers: the package's entry point (public names, imported on
#: first use) and the aliases of earlier module paths.
FACADE = {"pathfollow_drake", "pathfollow_drake._moved"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports (a package counts as its
    ``__init__``)."""
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.split(".")[0] == PACKAGE.name)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                elif (node.module or "").split(".")[0] == PACKAGE.name:
                    target = node.module
                else:
                    continue
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in files]
                deps.update(subs or [target])
        graph[name] = {d for d in deps if d in files and d != name}
    return graph


def layer_of(module: str) -> int | None:
    """The index in :data:`LAYERS` of ``module``'s subpackage (None for the facade)."""
    if module in FACADE:
        return None
    top = module.split(".")[1]
    return next(i for i, names in enumerate(LAYERS) if top in names)


def cycles(graph) -> list[list[str]]:
    """Every strongly connected set of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1 or v in graph[v]:
                out.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def against_layers(graph) -> list[str]:
    """``"a -> b"`` for each import of a module in a layer from one not below it."""
    bad = []
    for a, deps in sorted(graph.items()):
        la = layer_of(a)
        for b in sorted(deps):
            lb = layer_of(b)
            if la is None or lb is None or a.split(".")[1] == b.split(".")[1]:
                continue
            if not lb > la:
                bad.append(f"{a} -> {b}")
    return bad


def package_edges(graph) -> dict[tuple[str, str], int]:
    """(subpackage, subpackage) -> how many module imports go from the one to the other."""
    count = defaultdict(int)
    for a, deps in graph.items():
        if a in FACADE:
            continue
        for b in deps:
            if b not in FACADE and a.split(".")[1] != b.split(".")[1]:
                count[(a.split(".")[1], b.split(".")[1])] += 1
    return dict(count)


def draw(path: Path) -> None:
    """The layers as rows of boxes (modules and lines of code in each) and the imports
    between subpackages as arrows, from :func:`import_graph`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    graph = import_graph()
    edges = package_edges(graph)
    sizes = defaultdict(lambda: [0, 0])
    for p in PACKAGE.rglob("*.py"):
        name = module_name(p)
        if name not in FACADE:
            sizes[name.split(".")[1]][0] += 1
            sizes[name.split(".")[1]][1] += len(p.read_text().splitlines())
    width, row = 10.0, 1.0
    fig, ax = plt.subplots(figsize=(9, 0.85 * len(LAYERS) + 0.4))
    centre = {}
    for i, names in enumerate(LAYERS):
        y = (len(LAYERS) - 1 - i) * row
        w = width / len(names)
        for j, name in enumerate(names):
            x = (j + 0.5) * w - width / 2
            centre[name] = (x, y)
            ax.add_patch(FancyBboxPatch((x - w / 2 + 0.15, y - 0.3), w - 0.3, 0.6,
                                        boxstyle="round,pad=0.02", fc="#e8f0fa", ec="#33557f"))
            n, lines = sizes[name]
            ax.text(x, y + 0.08, f"{name}/", ha="center", va="center", fontsize=11,
                    fontweight="bold")
            ax.text(x, y - 0.15, f"{ROLES[name]} · {n} modules, {lines} lines",
                    ha="center", va="center", fontsize=8)
    for (a, b), n in sorted(edges.items()):
        (xa, ya), (xb, yb) = centre[a], centre[b]
        rad = 0.0 if abs(ya - yb) <= row else (0.25 if xa <= 0 else -0.25)
        ax.add_patch(FancyArrowPatch((xa + 0.6 * (xb > xa) - 0.6 * (xb < xa), ya - 0.3),
                                     (xb, yb + 0.3), arrowstyle="-|>", mutation_scale=10,
                                     connectionstyle=f"arc3,rad={rad}", lw=0.4 + 0.08 * n,
                                     color="#7a869a", alpha=0.8))
    ax.set_xlim(-width / 2 - 0.2, width / 2 + 0.2)
    ax.set_ylim(-0.5, (len(LAYERS) - 1) * row + 0.5)
    ax.axis("off")
    ax.set_title("pathfollow_drake: layers and the imports between them (read from the code)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def setup(app):
    """Draw the picture into the source folder's ``_generated/`` before the build reads
    the pages (the architecture page includes it)."""
    def generate(app):
        out = Path(app.srcdir) / "_generated"
        out.mkdir(exist_ok=True)
        draw(out / "architecture.png")

    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True}
