"""Check looplab's layering: no import climbs back up, no import cycle between modules.

Usage: ``python tools/layers.py [ROOT]`` (ROOT: the package folder, default src/looplab).
Every module's imports are read with :mod:`ast` (module-level and inside functions;
relative imports resolved; ``importlib.import_module("literal")`` counted too) and each
module is mapped to a layer by :data:`LAYERS`. Exit 1 with one line per offence:

* ``file:line: upward import: LAYER -> LAYER (module -> module)``: an import of a higher
  layer, or of a layer beside it that it may not use;
* ``cycle: a -> b -> a (file:line, ...)``: the modules of one strongly connected component
  of the import graph.

An import by a computed name (the registry's discovery of ``plants/<name>``, the modules
of ``looplab.controllers`` and ``studies/<source>/entry.py``) is no edge: it loads whatever
registers itself, the registry does not depend on it. docs/architecture.md keeps the picture.
"""

from __future__ import annotations

import ast
import fnmatch
import itertools
import sys
from pathlib import Path

#: module prefix -> layer (the module and its submodules), the longest prefix wins; a layer
#: may import its own and those of a lower rank (peers of one rank: only those in PEERS).
#: The package's root, "looplab" (its __init__: the version only), is itself alone, so that
#: a new top-level module must be given a layer here.
LAYERS = {
    "looplab": "core",
    "looplab.core": "core",
    "looplab.engine": "engine",
    "looplab.registry": "registry",
    "looplab.signals": "signals",
    "looplab.controllers": "controllers",
    "looplab.plants": "plants",
    "looplab.analysis": "analysis",
    "looplab.tuning": "tuning",
    "looplab.identification": "identification",
    "looplab.store": "store",
    "looplab.report": "report",
    "looplab.studies": "studies",
    "looplab.deploy": "deploy",
    "looplab.cli": "cli",
    "looplab.__main__": "cli",
}
#: patterns (fnmatch) checked before LAYERS: a plant folder's cli.py is its command group
LAYER_PATTERNS = {"looplab.plants.*.cli": "cli"}

RANK = {
    "core": 0,
    "signals": 1,  # reference and disturbance kernels on core alone; the engine runs them
    "engine": 2,
    "registry": 3,  # the roles and their decorators: what a plant or a controller imports
    "controllers": 4,
    "plants": 5,  # a plant may bind generic controllers; a controller never names a plant
    "analysis": 6,
    "tuning": 6,
    "identification": 6,
    "store": 7,  # run records on disk and their comparison (uses analysis)
    "report": 7,  # documents, figures, claims tables (core alone): a study hands it its data
    "studies": 8,
    "deploy": 9,
    "cli": 10,
}

#: layers of one rank that may import each other's modules (importer -> imported)
PEERS = {
    ("tuning", "analysis"),
    ("identification", "analysis"),
    ("tuning", "identification"),
    ("report", "store"),
}

#: import cycles allowed for now: the component's modules (exactly) -> why; each an open
#: task, printed on every run (keep it empty)
ALLOWED_CYCLES: dict[frozenset[str], str] = {
    frozenset({"looplab.engine.auto", "looplab.engine.mimo"}): (
        "auto reaches mimo's loop binder (sizes, _binding, _loop, _call) inside its functions and "
        "mimo calls auto.run_one; the binder moves to an engine module of its own below both once "
        "the deletion of the single-output records in mimo.py has landed"
    ),
}


def module_name(root: Path, path: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(mod: str) -> str | None:
    for pattern, layer in LAYER_PATTERNS.items():
        if fnmatch.fnmatchcase(mod, pattern):
            return layer
    best = None
    for prefix in LAYERS:
        below = "." in prefix and mod.startswith(prefix + ".")
        if (mod == prefix or below) and (best is None or len(prefix) > len(best)):
            best = prefix
    return None if best is None else LAYERS[best]


def _imports(tree: ast.AST, mod: str, is_pkg: bool, modules: set[str], top: str):
    """(line, imported module) of every import of the tree that names a module of ``modules``."""
    package = mod if is_pkg else mod.rpartition(".")[0]

    def known(name: str) -> str | None:
        # the module itself, else the package that holds the name
        while name:
            if name in modules:
                return name
            name = name.rpartition(".")[0]
        return None

    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package.split(".")
                if node.level > 1:
                    base_parts = base_parts[: len(base_parts) - (node.level - 1)]
                base = ".".join(base_parts)
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            # `from pkg import sub` imports the module pkg.sub where there is one
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, (ast.Attribute, ast.Name))
            and (node.func.attr if isinstance(node.func, ast.Attribute) else node.func.id) == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            names = [node.args[0].value]
        for n in names:
            if n == top or n.startswith(top + "."):
                k = known(n)
                if k is not None and k != mod:
                    yield node.lineno, k


def graph(root: Path):
    """modules -> file, and edges (importer, imported) -> first (file, line)."""
    files = {module_name(root, p): p for p in sorted(root.rglob("*.py"))}
    modules = set(files)
    edges: dict[tuple[str, str], tuple[Path, int]] = {}
    for mod, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for line, target in _imports(tree, mod, path.name == "__init__.py", modules, root.name):
            edges.setdefault((mod, target), (path, line))
    return files, edges


def upward(edges, rel) -> list[str]:
    out = []
    for (a, b), (path, line) in sorted(edges.items(), key=lambda e: (str(e[1][0]), e[1][1])):
        la, lb = layer_of(a), layer_of(b)
        if la is None or lb is None:
            out.append(f"{rel(path)}:{line}: no layer for {a if la is None else b} (add it to LAYERS)")
            continue
        if la == lb or RANK[lb] < RANK[la] or (la, lb) in PEERS:
            continue
        out.append(f"{rel(path)}:{line}: upward import: {la} -> {lb} ({a} -> {b})")
    return out


def cycles(files, edges) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    succ: dict[str, list[str]] = {m: [] for m in files}
    for a, b in edges:
        succ[a].append(b)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    comps = []
    counter = 0
    for start in sorted(files):
        if start in index:
            continue
        work = [(start, iter(sorted(succ[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(succ[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        comps.append(sorted(comp))
    return sorted(comps)


def cycle_path(comp: list[str], edges) -> list[str]:
    """One cycle through the component's first module (breadth first, inside the component)."""
    members = set(comp)
    start = comp[0]
    prev: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for a, b in sorted(edges):
                if a == v and b in members:
                    if b == start:
                        path = [v]
                        while path[-1] != start:
                            path.append(prev[path[-1]])
                        return [start, *reversed(path[:-1]), start]
                    if b not in prev:
                        prev[b] = v
                        nxt.append(b)
        frontier = nxt
    return [*comp, comp[0]]


def main(argv: list[str]) -> int:
    root = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parents[1] / "src" / "looplab"
    root = root.resolve()
    files, edges = graph(root)

    def rel(p: Path) -> str:
        try:
            return str(p.relative_to(Path.cwd()))
        except ValueError:
            return str(p)

    problems = upward(edges, rel)
    allowed = []
    for comp in cycles(files, edges):
        path = cycle_path(comp, edges)
        where = ", ".join(f"{rel(edges[a, b][0])}:{edges[a, b][1]}" for a, b in itertools.pairwise(path))
        extra = f" (component of {len(comp)}: {', '.join(comp)})" if len(comp) > len(path) - 1 else ""
        line = f"cycle: {' -> '.join(path)} ({where}){extra}"
        why = ALLOWED_CYCLES.get(frozenset(comp))
        if why is None:
            problems.append(line)
        else:
            allowed.append(f"allowed for now: {line}: {why}")
    for p in problems:
        print(p)
    if problems:
        print(f"layers: {len(problems)} offence(s) in {len(files)} modules")
        return 1
    for a in allowed:
        print(a)
    extra = f" but {len(allowed)} allowed for now" if allowed else ""
    print(f"layers: {len(files)} modules, {len(edges)} imports, no upward import, no cycle{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
