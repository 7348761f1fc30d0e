"""The package's shape: data flows one way through the stages, and nothing downstream compares design names.

The import graph is read from the source (every ``import`` statement, also those inside functions), so a
cycle hidden in a function body fails here too.
"""

import ast
from pathlib import Path

import hasctl.registry

PKG = Path(hasctl.registry.__file__).parent
#: stage of each top-level module or subpackage; imports may only point to the same or a lower stage
STAGE = {"errors": 0, "files": 0, "jit": 0, "model": 1, "linear": 2, "synthesis": 3, "registry": 4, "simulation": 5,
         "codegen": 4, "studies": 6, "identification": 6, "report": 7, "export": 7, "cli": 8, "__init__": 9}


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    modules = {_module(p): p for p in PKG.rglob("*.py")}
    graph = {}
    for mod, path in modules.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base_mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    base_mod = node.module or ""
                targets = [f"{base_mod}.{a.name}" for a in node.names] + [base_mod]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t.startswith("hasctl") and t != mod:
                    out.add(t)
                    break
        graph[mod] = out
    return graph


def _stage(mod: str) -> int:
    parts = mod.split(".")
    return STAGE["__init__"] if len(parts) == 1 else STAGE[parts[1]]


def test_no_import_cycle():
    graph = _graph()
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_imports_point_down_the_data_flow():
    graph = _graph()
    for mod in graph:              # every module belongs to a known stage
        assert len(mod.split(".")) == 1 or mod.split(".")[1] in STAGE, f"{mod} is in no stage of the data flow"
    back = [(m, n) for m, ns in graph.items() for n in ns if _stage(n) > _stage(m)]
    assert not back, "imports against the data flow: " + ", ".join(f"{m} -> {n}" for m, n in back)


def test_graph_reader_sees_imports_inside_functions():
    graph = _graph()       # the report imports the fault study at module level and the sweep page lazily
    assert "hasctl.studies.faults" in graph["hasctl.report.build"]
    assert "hasctl.registry" in graph["hasctl.cli"]      # cli imports it inside its command functions only


def _compared_names(tree, names) -> list:
    """String constants equal to (or a prefix of) a design name that take part in a comparison:
    ``x == "lqr"``, ``x in ("mpc", "nmpc")``, ``name.startswith("mpc")``."""
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            consts = [node.left, *node.comparators]
            exact = True
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                node.func.attr in ("startswith", "endswith"):
            consts, exact = list(node.args), False
        else:
            continue
        for c in consts:
            for e in (c.elts if isinstance(c, (ast.Tuple, ast.List, ast.Set)) else [c]):
                if isinstance(e, ast.Constant) and isinstance(e.value, str) and e.value and (
                        e.value in names if exact else any(n.startswith(e.value) or n.endswith(e.value) for n in names)):
                    hits.append((e.lineno, e.value))
    return hits


def test_no_design_name_compared_downstream():
    names = set(hasctl.registry.names())
    found = [f"{path.relative_to(PKG)}:{line} {value!r}"
             for folder in ("report", "studies") for path in sorted((PKG / folder).glob("*.py"))
             for line, value in _compared_names(ast.parse(path.read_text()), names)]
    assert not found, "design names compared in report/ or studies/: " + ", ".join(found)


def test_name_check_would_catch_a_comparison():
    tree = ast.parse('if name == "lqr" or name.startswith("mpc") or x in ("hinf-ls",):\n    pass\n')
    assert sorted(v for _, v in _compared_names(tree, set(hasctl.registry.names()))) == ["hinf-ls", "lqr", "mpc"]
