"""The import graph: layers models, planner, control, sim, experiments in that order (each
imports only those before it), no cycle anywhere, imports at the top of the module except the
few kept lazy on purpose (each listed below with its reason), and no module importing another
module's underscore names. Modules are named here as inside the package ``parksuite``
(``sim.runner`` is ``parksuite.sim.runner``); an import of a bare ``sim`` is an error."""

from __future__ import annotations

import ast
import functools
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("models", "planner", "control", "sim", "experiments")
# (module, imported module): imports kept inside a function, and why
LAZY = {
    ("sim.runner", "sim.physics.mujoco_plant"): "MuJoCo reads MUJOCO_GL at import; a kinematic "
    "run and the CLI's one-line RenderError need it not imported before gl.configure()",
    ("experiments.executors", "ray"): "Ray is the optional `cluster` extra",
    ("experiments.cli.view", "mujoco.viewer"): "the viewer needs a display; only `view` opens it",
    ("experiments.cli", "experiments.cli.commands"): "the commands load after the console script "
    "has taken SIGINT and SIGTERM, so a signal while they load ends it cleanly (build_parser "
    "too, read from the package by name)",
}


# (module, deferred module): imported on first use (parksuite.models.deferred), and why
DEFERRED = {
    ("experiments.plots", "matplotlib.pyplot"): "0.7 s with its kin at every command's start",
    ("experiments.plots", "matplotlib.patches"): "as pyplot",
    ("experiments.plots", "matplotlib.colors"): "as pyplot",
    ("experiments.campaign.distributions", "scipy.stats"): "0.5 s at every command's start",
    ("experiments.campaign.intervals", "scipy.stats"): "as above",
    ("experiments.campaign.samplers", "scipy.stats.qmc"): "as above",
    ("experiments.report.sections_real_car", "scipy.stats"): "as above",
    ("experiments.rare.cross_entropy", "openturns"): "0.3 s; only cross-entropy needs it",
    ("experiments.rare.falsify", "cma"): "0.2 s; only falsification needs it",
    ("experiments.rare.sweep", "scipy.stats"): "0.5 s at every command's start",
    ("experiments.rare.estimate", "scipy.stats"): "as above",
    ("experiments.compare.paired", "scipy.stats"): "as above",
    ("models.mjcf.car", "trimesh"): "0.1 s; only the car's meshes need it",
    ("models.mjcf.obstacles", "trimesh"): "as above: only the obstacles' meshes",
    ("models.scene", "shapely"): "0.1 s; only a scene with polygons needs it",
    ("planner.paper.objective", "planner.paper.j1_kernels"): "numba: 0.2 s at every command's "
    "start; only a plan needs it",
    ("control.estimator", "control.ekf_kernels"): "numba, as above; only a filter needs it",
    ("planner.geometry.overlap", "planner.geometry.kernels"): "numba, as above; only a search "
    "that tests many poses needs it",
    ("planner.geometry.steer_sweep", "planner.geometry.kernels"): "numba, as above; only a "
    "tyre check needs it",
    ("planner.paper.curves", "scipy.optimize"): "scipy.optimize pulls in most of scipy at every "
    "command's start (--help, a bad input's one line); only a plan needs it",
    ("planner.paper.objective", "scipy.optimize"): "as above",
    ("planner.geometry.distance_field", "scipy.ndimage"): "only a distance field needs it (not "
    "the paper planner's runs)",
    ("planner.search.grid_heuristic", "scipy.ndimage"): "as above; only a search's heuristic",
    ("planner.search.grid_heuristic", "scipy.sparse"): "as above",
    ("planner.search.grid_heuristic", "scipy.sparse.csgraph"): "as above",
    ("control.mpc_qp", "scipy.sparse"): "only an MPC's set-up needs it",
    ("control.mpc", "scipy.sparse"): "as above",
    ("control.mpc", "osqp"): "as above",
}


PREFIX = "parksuite."


def _local(module: str) -> str:
    """``module`` as named here: ``parksuite.sim.loop`` is ``sim.loop``; others unchanged."""
    return module[len(PREFIX):] if module.startswith(PREFIX) else module


def _modules() -> dict[str, Path]:
    out = {}
    for layer in LAYERS:
        for path in (ROOT / layer).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


@functools.cache
def _imports(name: str, path: Path) -> list[tuple[str, list[str], bool]]:
    """(imported module, names, at module level) for each import of ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top = set(map(id, tree.body))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(_local(a.name), [], id(node) in top) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _local(node.module or "")
            if node.level:  # relative
                pkg = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                base = ".".join(pkg[:len(pkg) - node.level + 1] + ([base] if base else []))
            names = [a.name for a in node.names]
            # `from pkg import submodule` imports the submodule
            subs = [f"{base}.{n}" for n in names if f"{base}.{n}" in MODULES]
            plain = [n for n in names if f"{base}.{n}" not in MODULES]
            if plain or not subs:
                out.append((base, plain, id(node) in top))
            out += [(s, [], id(node) in top) for s in subs]
    return out


def _layer(module: str) -> int | None:
    head = module.split(".")[0]
    return LAYERS.index(head) if head in LAYERS else None


def test_the_suite_is_imported_only_as_parksuite():
    """``from sim import track`` would find the folder from the repository root and load a
    second copy of every module beside ``parksuite.sim``'s."""
    bad = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            mods = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                    [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level
                    else [])
            bad += [f"{name} imports {m}" for m in mods if m.split(".")[0] in LAYERS]
    assert not bad, bad


def test_each_layer_imports_only_the_layers_before_it():
    bad = []
    for name, path in MODULES.items():
        for imported, _, _ in _imports(name, path):
            k = _layer(imported)
            if k is not None and k > _layer(name):
                bad.append(f"{name} imports {imported}")
    assert not bad, bad


def test_no_function_level_imports_but_the_listed_lazy_ones():
    bad = [f"{name} imports {imported} inside a function"
           for name, path in MODULES.items()
           for imported, _, top in _imports(name, path)
           if not top and (name, imported) not in LAZY]
    assert not bad, bad
    used = {(n, i) for n, p in MODULES.items() for i, _, top in _imports(n, p) if not top}
    assert set(LAZY) <= used, f"stale entries in LAZY: {set(LAZY) - used}"


def test_no_module_imports_another_modules_underscore_names():
    bad = [f"{name}: from {imported} import {n}"
           for name, path in MODULES.items()
           for imported, names, _ in _imports(name, path) for n in names
           if n.startswith("_") and n != "__version__"]
    assert not bad, bad


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {n: set() for n in MODULES}
    for name, path in MODULES.items():
        for imported, _, top in _imports(name, path):
            if top and imported in MODULES and imported != name:
                graph[name].add(imported)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` (a depth-first search), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (found := visit(m)):
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def test_no_import_cycle():
    assert _cycle(_graph()) is None, " -> ".join(_cycle(_graph()))


def test_the_cycle_finder_finds_a_cycle():
    """The check above can fail: a planted cycle is found."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycle(graph) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


# modules over 400 lines, and why each reads better whole
LONG: dict[str, str] = {}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_module_is_at_most_400_lines(module):
    lines = MODULES[module].read_text(encoding="utf-8").count("\n")
    assert lines <= 400 or module in LONG, f"{module}: {lines} lines"


def test_long_modules_listed_are_long():
    """An entry of LONG for a module that is now short (or gone) is stale."""
    stale = [m for m in LONG if m not in MODULES
             or MODULES[m].read_text(encoding="utf-8").count("\n") <= 400]
    assert not stale, f"stale entries in LONG: {stale}"


# functions over 80 lines, and why each reads better whole
LONG_FUNCTIONS: dict[str, str] = {}


def _function_lengths() -> dict[str, int]:
    """Lines of every function and method, keyed ``module.name`` (the longest of a name)."""
    out: dict[str, int] = {}
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                key = f"{name}.{node.name}"
                out[key] = max(out.get(key, 0), node.end_lineno - node.lineno + 1)
    return out


def test_no_function_over_80_lines():
    long = [f"{k}: {n} lines" for k, n in _function_lengths().items()
            if n > 80 and k not in LONG_FUNCTIONS]
    assert not long, long


def test_long_functions_listed_are_long():
    """An entry of LONG_FUNCTIONS for a function that is now short (or gone) is stale."""
    lengths = _function_lengths()
    stale = [k for k in LONG_FUNCTIONS if lengths.get(k, 0) <= 80]
    assert not stale, f"stale entries in LONG_FUNCTIONS: {stale}"


def test_deferred_modules_are_the_listed_ones():
    found = {(name, _local(m.group(1))) for name, path in MODULES.items()
             for m in re.finditer(r'Deferred\("([\w.]+)"', path.read_text(encoding="utf-8"))}
    assert found == set(DEFERRED)


# (module, expression): another object's underscore attribute used on purpose, and why
PRIVATE_USES = {
    ("planner.search.reeds_shepp", "rs._solve_path"): "rsplan's every word, before it picks the "
    "shortest (no public call gives them; rsplan pinned <2 in pyproject.toml)",
}
PUBLIC_UNDERSCORE = {"os._exit"}  # documented API despite its name


def _private_uses() -> set[tuple[str, str]]:
    out = set()
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                    and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
                    and ast.unparse(node) not in PUBLIC_UNDERSCORE):
                out.add((name, ast.unparse(node)))
    return out


def test_no_module_reaches_into_another_objects_private_attributes():
    """``self.plant._timestep`` from the video would tie it to the plant's insides; only
    ``self._x`` and ``cls._x`` (and the listed library calls) are allowed."""
    found = _private_uses()
    assert not found - set(PRIVATE_USES), sorted(found - set(PRIVATE_USES))
    assert set(PRIVATE_USES) <= found, f"stale entries in PRIVATE_USES: {set(PRIVATE_USES) - found}"


MAX_MODULES_PER_PACKAGE = 15  # a folder with more is split by idea into sub-packages


@pytest.mark.parametrize("package", sorted({str(p.parent.relative_to(ROOT)) for layer in LAYERS
                                            for p in (ROOT / layer).rglob("__init__.py")}))
def test_no_package_holds_more_than_15_modules(package):
    modules = [p.name for p in (ROOT / package).glob("*.py")
               if p.name not in ("__init__.py", "__main__.py")]
    assert len(modules) <= MAX_MODULES_PER_PACKAGE, f"{package}: {len(modules)} modules"


# what the command line's start may not load: each is deferred (DEFERRED) or imported by the
# step that needs it, so that --help and a bad input's one line cost the interpreter, numpy and
# the suite's own modules only
HEAVY = ("scipy", "osqp", "numba", "mujoco", "matplotlib", "shapely", "trimesh", "openturns",
         "cma", "ray")


@pytest.mark.subprocess
def test_the_command_line_starts_without_the_heavy_libraries():
    script = ("import sys\nfrom parksuite.experiments.cli.commands import build_parser\n"
              "build_parser()\n"
              f"print(sorted({{m.partition('.')[0] for m in sys.modules}} & {set(HEAVY)!r}))\n")
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       check=True)
    assert r.stdout.strip() == "[]", r.stdout
