"""The package's layers and its import graph, read from the code.

:data:`LAYERS` states the one direction of dependency: a subpackage may import only the
subpackages of the layers below its own.  :func:`import_graph` reads every import
statement of the package (those inside functions too) with :mod:`ast`;
``tests/test_architecture.py`` fails on a circle or on an import against the layers,
and :func:`draw` draws the layers and the imports between them into
``docs/_generated/architecture.png`` at every build of the site, for the architecture
page (``docs/architecture.md``).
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
    """The layers as a stack of boxes (each subpackage with its modules and lines) and,
    beside it, the imports between subpackages as a dependency matrix: row A, column B
    holds how many module imports go from A to B.  With the subpackages in layer order,
    every import of a layered package falls right of the diagonal; one left of it would
    be an import against the layers (drawn red)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch, Rectangle

    graph = import_graph()
    edges = package_edges(graph)
    sizes = defaultdict(lambda: [0, 0])
    for p in PACKAGE.rglob("*.py"):
        name = module_name(p)
        if name not in FACADE:
            sizes[name.split(".")[1]][0] += 1
            sizes[name.split(".")[1]][1] += len(p.read_text().splitlines())
    order = [name for layer in LAYERS for name in layer]
    n = len(order)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 6.4),
                                      gridspec_kw={"width_ratios": [1.0, 1.15]})
    for i, names in enumerate(LAYERS):
        y = len(LAYERS) - 1 - i
        w = 1.0 / len(names)
        for j, name in enumerate(names):
            x = j * w
            left.add_patch(FancyBboxPatch((x + 0.02, y + 0.1), w - 0.04, 0.8,
                                          boxstyle="round,pad=0.01", fc="#e8f0fa",
                                          ec="#33557f"))
            modules, lines = sizes[name]
            left.text(x + w / 2, y + 0.66, f"{name}/", ha="center", va="center",
                      fontsize=10, fontweight="bold")
            left.text(x + w / 2, y + 0.34, f"{ROLES[name]}\n{modules} modules, {lines} lines",
                      ha="center", va="center", fontsize=6.5, linespacing=1.1)
    left.annotate("", xy=(-0.04, 0.1), xytext=(-0.04, len(LAYERS) - 0.1),
                  arrowprops={"arrowstyle": "-|>", "color": "#5a6b85"})
    left.text(-0.07, len(LAYERS) / 2, "imports go down", rotation=90, ha="center",
              va="center", fontsize=8, color="#5a6b85")
    left.set_xlim(-0.1, 1.0)
    left.set_ylim(0, len(LAYERS))
    left.axis("off")
    left.set_title("layers, top to bottom", fontsize=9)
    for r, a in enumerate(order):
        for c, b in enumerate(order):
            count = edges.get((a, b), 0)
            if a == b:
                right.add_patch(Rectangle((c, n - 1 - r), 1, 1, fc="#d9dee7", ec="white"))
            elif count:
                bad = layer_of(f"{PACKAGE.name}.{b}") <= layer_of(f"{PACKAGE.name}.{a}")
                right.add_patch(Rectangle((c, n - 1 - r), 1, 1, ec="white",
                                          fc="#c0392b" if bad else "#5b7fb0",
                                          alpha=min(1.0, 0.35 + 0.05 * count)))
                right.text(c + 0.5, n - 0.5 - r, str(count), ha="center", va="center",
                           fontsize=7, color="white")
    right.set_xticks([i + 0.5 for i in range(n)], order, rotation=60, ha="right",
                     fontsize=7.5)
    right.set_yticks([n - 0.5 - i for i in range(n)], order, fontsize=7.5)
    right.set_xlim(0, n)
    right.set_ylim(0, n)
    right.set_aspect("equal")
    right.tick_params(length=0)
    for spine in right.spines.values():
        spine.set_visible(False)
    right.set_title("module imports from the row's subpackage into the column's",
                    fontsize=9)
    fig.suptitle("pathfollow_drake, read from its import statements", fontsize=10)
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
