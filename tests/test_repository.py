"""The repository stands on its own and its files speak of the software: no file reads
data from outside the repository, none holds an absolute path of a machine, and none
speaks of how the work was organised (that history is git's)."""
from __future__ import annotations

import re

from conftest import REPO

WORDS = re.compile(r"(\bstop\s[0-9]+|\bissue\s[0-9]+|must\sshow|\bsessions?\b)", re.I)
OUTSIDE = re.compile(r"\.\./shared|parents\[1\]\.parent")
MACHINE_PATH = re.compile(r"(?<![\w.])/(work|home|root|tmp|mnt|Users)/")
TEXT = {".py", ".md", ".toml", ".f90", ".fypp", ".c", ".txt", ".json", ".build", ".options", ".csv"}


def _files():
    yield REPO / "README.md"
    yield REPO / "Makefile"
    yield REPO / "meson.build"
    for top in ("docs", "pysph_driver", "fortran", "tests", "tools", "cases", ".ci"):
        for p in sorted((REPO / top).rglob("*")):
            if p.is_file() and (p.suffix in TEXT or p.parent.name == ".ci") and "__pycache__" not in p.parts:
                yield p


def test_no_file_reads_outside_the_repository_or_names_a_machine_path():
    for p in _files():
        text = p.read_text(errors="replace")
        assert not OUTSIDE.search(text), (str(p.relative_to(REPO)), OUTSIDE.search(text).group(0))
        assert not MACHINE_PATH.search(text), (str(p.relative_to(REPO)), MACHINE_PATH.search(text).group(0))


def test_no_file_speaks_of_how_the_work_was_organised():
    for p in _files():
        m = WORDS.search(p.read_text(errors="replace"))
        assert not m, (str(p.relative_to(REPO)), m.group(0))


def test_the_sphysics_data_the_tests_use_is_in_the_repository():
    decks = REPO / "cases" / "sphysics"
    for case in ("Case1", "Case2", "Case3", "Case4", "Case7"):
        assert (decks / case / f"{case}.txt").stat().st_size > 1000, case
    ref = REPO / "tests" / "data" / "sphysics" / "case1"
    for name in ("IPART.gz", "PART_0025.gz", "PART_0100.gz", "DT", "front_and_column.csv"):
        assert (ref / name).stat().st_size > 0, name


def _import_graph() -> dict[str, set[str]]:
    """Which module imports which, read from the source (every import, at the top or inside a
    function): pysph_driver's modules by name, tools/'s scripts as tools.NAME (they import one
    another by name from tools/, or load one with validate's _tool("NAME"))."""
    import ast
    pkg = {p.stem for p in (REPO / "pysph_driver").glob("*.py")}
    tools = {p.stem for p in (REPO / "tools").glob("*.py")}
    graph: dict[str, set[str]] = {}
    for folder, names, prefix in (("pysph_driver", pkg, ""), ("tools", tools, "tools.")):
        for stem in names:
            tree = ast.parse((REPO / folder / f"{stem}.py").read_text())
            deps: set[str] = set()
            for node in ast.walk(tree):
                if isinstance(node, ast.ImportFrom):
                    mod = node.module or ""
                    if node.level == 1 or mod.split(".")[0] == "pysph_driver":
                        rest = mod.split(".")[1:] if mod.startswith("pysph_driver") else mod.split(".")
                        parts = [p for p in rest if p]
                        deps |= {parts[0]} if parts else {a.name for a in node.names}
                    elif folder == "tools" and mod in tools:
                        deps.add("tools." + mod)
                elif isinstance(node, ast.Import):
                    for a in node.names:
                        top = a.name.split(".")
                        if top[0] == "pysph_driver" and len(top) > 1:
                            deps.add(top[1])
                        elif folder == "tools" and a.name in tools:
                            deps.add("tools." + a.name)
                elif (isinstance(node, ast.Call) and getattr(node.func, "id", "") == "_tool" and node.args
                      and isinstance(node.args[0], ast.Constant)):
                    deps.add("tools." + node.args[0].value)
            me = prefix + stem
            graph[me] = {d for d in deps if (d in pkg or d.startswith("tools.")) and d != me}
    return graph


def test_imports_point_one_way():
    """No import cycle among pysph_driver's modules and tools/'s scripts (each layer imports
    only the layers below it), and nothing but __main__ imports the command line."""
    graph = _import_graph()
    state: dict[str, int] = {}

    def visit(node, path):
        state[node] = 1
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path[path.index(dep):] + [node, dep])
                                     if dep in path else f"import cycle through {node} -> {dep}")
            if dep not in state:
                visit(dep, path + [node])
        state[node] = 2
    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    assert sorted(m for m, deps in graph.items() if "cli" in deps) == ["__main__"]


def test_the_build_sees_every_fortran_source():
    """meson does not follow Fortran `include` lines, so an edited included file would leave
    the old code built: no Fortran source includes one; the sources written once for two
    kinds are fypp templates that meson expands (custom targets with fypp's depfile, so that
    what a template includes is tracked too), and every source is listed in meson.build."""
    import re as _re
    build = (REPO / "meson.build").read_text()
    fortran = REPO / "fortran"
    for p in sorted(fortran.glob("*.f90")) + sorted(fortran.glob("*.fypp")):
        text = p.read_text()
        assert not _re.search(r"(?im)^\s*include\s+['\"]", text), p.name
    included = {m for p in fortran.glob("*.fypp")
                for m in _re.findall(r'(?m)^\s*#:include\s+"([^"]+)"', p.read_text())}
    for p in sorted(fortran.glob("*.f90")) + sorted(fortran.glob("*.c")):
        assert f"fortran/{p.name}" in build, p.name
    for p in sorted(fortran.glob("*.fypp")):
        if p.name not in included:
            assert f"'{p.stem}'" in build, p.name           # a template the build expands
    assert "'--depfile'" in build and "depfile:" in build
