"""The package's layers: arq_bench's import graph (every import, also those inside functions and
under ``TYPE_CHECKING``: a cycle closed by a function-level import is still a cycle) has no cycle,
and no module imports a layer above its own.

The layers, from the bottom (a package may import its own layer's and the layers below):

* ``errors``, ``version``, ``stats``: leaves (the statistics of success rates and figures);
* ``files``, ``workspace``: reading files, and where a prototype's files are;
* ``parts``: the designed parts' arithmetic; ``spec``: the prototype spec;
* ``cad``, ``stamp``, ``uncertainty``: meshes, the URDF stamp, the spec's tolerances;
* ``onboard`` (the flight software) and ``model`` (the URDF); ``init``, ``tuning``;
* ``physics`` (the only owner of PyBullet) and ``campaign`` (a generic runner of trials);
* ``rigs``, then ``springs`` (the sizing, which reads the rigs' scenario files), then ``checks``
  (calibration and verification: they fly the rigs), then ``logs`` (flight logs in and trials out);
* ``report`` and ``studies``; then ``cli``, which nothing imports but ``arq_bench/__main__.py``.
"""

from __future__ import annotations

import ast

from arq_bench.workspace import package_root

LAYERS = (
    ("errors", "version", "stats"),
    ("files", "workspace"),
    ("parts",),
    ("spec",),
    ("cad", "stamp", "uncertainty"),
    ("onboard", "model"),
    ("init", "tuning"),
    ("physics", "campaign"),
    ("rigs",),
    ("springs",),
    ("checks",),
    ("logs",),
    ("report", "studies"),
    ("cli",),
    ("__main__", "arq_bench"),
)
"""Bottom to top; ``arq_bench``: the package's own ``__init__`` (it re-exports the onboard API)."""
LEVEL = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def import_graph() -> dict[str, set[str]]:
    """Module -> the arq_bench modules it imports (the way the project's stop hook measures it:
    ``from pkg import name`` is an import of ``pkg.name`` when that is a module, else of ``pkg``)."""
    root = package_root()
    mods = {}
    for path in root.rglob("*.py"):
        rel = path.relative_to(root.parent)
        if "paper_arq" in rel.parts:
            continue
        name = ".".join(rel.with_suffix("").parts)
        mods[name[: -len(".__init__")] if name.endswith(".__init__") else name] = path
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = m if is_pkg else m.rsplit(".", 1)[0]
                if node.level > 1:
                    base = ".".join(base.split(".")[: -(node.level - 1)])
                target = (f"{base}.{node.module}" if node.module else base) if node.level else (node.module or "")
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
                names = subs if subs and len(subs) == len(node.names) else [target, *subs]
            else:
                continue
            for t in names:
                while t and t not in mods:
                    t = t.rsplit(".", 1)[0] if "." in t else ""
                if t and t != m:
                    edges[m].add(t)
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


GRAPH = import_graph()


def test_the_graph_sees_imports_inside_functions():
    # the spec's loader takes the cage's contact inside a function; the physics' world the stamp at the top
    assert "arq_bench.parts.cage" in GRAPH["arq_bench.spec.loader"]
    assert "arq_bench.stamp" in GRAPH["arq_bench.physics.world"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_import_cycle():
    cycles = _cycles(GRAPH)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_every_package_has_a_layer():
    unplaced = sorted({_package(m) for m in GRAPH} - set(LEVEL))
    assert not unplaced, f"place these in LAYERS: {unplaced}"


def test_no_import_runs_up_the_layers():
    upward = sorted(f"{a} -> {b}" for a, targets in GRAPH.items() for b in targets
                    if LEVEL.get(_package(b), -1) > LEVEL.get(_package(a), len(LAYERS)))  # (unplaced: the test above)
    assert not upward, "imports up the layers: " + "; ".join(upward)


def test_no_package_import_cycle():
    packages: dict[str, set[str]] = {}
    for a, targets in GRAPH.items():
        packages.setdefault(_package(a), set()).update(_package(b) for b in targets if _package(b) != _package(a))
    cycles = _cycles(packages)
    assert not cycles, "package cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_named_boundaries():
    def imports(package: str) -> set[str]:
        return {_package(b) for a, targets in GRAPH.items() if _package(a) == package for b in targets}

    assert not imports("onboard") & {"physics", "rigs", "model"}
    assert not imports("physics") & {"rigs", "campaign", "studies", "report", "checks", "cli"}
    assert not imports("rigs") & {"springs", "checks", "studies", "report", "cli"}
    assert not imports("springs") & {"checks", "studies", "report", "cli"}
    assert imports("stats") <= {"stats"}
    importers = sorted(a for a, targets in GRAPH.items() if _package(a) != "cli"
                       and any(_package(b) == "cli" for b in targets))
    assert importers == ["arq_bench.__main__"]
