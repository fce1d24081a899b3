"""The core never imports the UI stack (ipywidgets, pythreejs, IPython, voila)."""

import subprocess
import sys

CORE = ["dws_nb", "dws_nb.geometry", "dws_nb.paper", "dws_nb.paper.model", "dws_nb.paper.kernel",
        "dws_nb.paper.result", "dws_nb.paper.solve", "dws_nb.paper.scalar", "dws_nb._parallel", "dws_nb.corner.design", "dws_nb.corner.model",
        "dws_nb.corner.kinematics", "dws_nb.corner.reach", "dws_nb.corner.beyond", "dws_nb.corner.solve", "dws_nb.corner.result", "dws_nb.corner.metrics",
        "dws_nb.corner.sweep", "dws_nb.corner.from_paper", "dws_nb.jsonfile", "dws_nb.cli", "dws_nb.exercises", "dws_nb.exercises.paper_tasks", "dws_nb.exercises.corner_tasks",
        "dws_nb.axle", "dws_nb.axle.model", "dws_nb.axle.solve", "dws_nb.axle.metrics", "dws_nb.axle.sweep"]


def test_core_imports_no_ui_libraries():
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in CORE)
        + "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
          "{'ipywidgets', 'pythreejs', 'IPython', 'voila', 'bqplot', 'traitlets'})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def _module_imports() -> dict[str, set[str]]:
    """dws_nb module -> the dws_nb modules it imports at run time (not under TYPE_CHECKING)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "dws_nb"
    graph: dict[str, set[str]] = {}
    for path in root.rglob("*.py"):
        rel = path.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        name = ".".join(parts)
        package = parts if is_pkg else parts[:-1]
        deps: set[str] = set()
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                and getattr(node.test, "id", getattr(node.test, "attr", None)) == "TYPE_CHECKING"
                for n in ast.walk(node)}
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.ImportFrom):
                base = package[: len(package) - node.level + 1] if node.level else []
                mod = ".".join(base + ([node.module] if node.module else []))
                for alias in node.names:
                    deps.add(f"{mod}.{alias.name}" if f"{mod}.{alias.name}" in _all_names(root) else mod)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[name] = {d for d in deps if d.split(".")[0] == "dws_nb" and d != name}
    return graph


def _all_names(root) -> set[str]:
    names = set()
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        names.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_no_import_cycles_between_modules():
    graph = _module_imports()
    # a package's __init__ re-exports its modules; edges into a package count as edges
    # into its __init__ only, which imports downwards, so a cycle is a real one
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert "dws_nb.corner.design" in graph and "dws_nb.paper.solve" in graph


def test_the_core_packages_sit_below_the_app_and_the_cli():
    graph = _module_imports()
    for m, deps in graph.items():
        if m.startswith(("dws_nb.paper", "dws_nb.corner", "dws_nb.axle", "dws_nb.geometry")):
            assert not {d for d in deps if d.startswith(("dws_nb.ui", "dws_nb.cli", "dws_nb.exercises"))}, m
        if m.startswith("dws_nb.paper"):
            assert not {d for d in deps if d.startswith("dws_nb.corner")}, f"{m}: the paper model needs no corner"
        if m.startswith("dws_nb.corner"):
            assert not {d for d in deps if d.startswith("dws_nb.axle")}, f"{m}: a corner needs no axle"
