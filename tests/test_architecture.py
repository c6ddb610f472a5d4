"""The package is a house in layers: each folder imports only the layers below it.

Checked on the source with ``ast`` (module-level imports; the result objects' ``plot``/``to_*``
methods delegate to :mod:`asv_jsbsim.output` with imports inside the method, which is allowed
and listed here explicitly), plus: no import cycle between modules, no module over 450 lines,
only ``plants/jsbsim`` imports JSBSim, and the loop never tests concrete controller classes.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "asv_jsbsim"

#: Lower number = lower layer. A module may import its own layer or any lower one.
LAYERS = {
    "units": 0, "paper": 0, "errors": 0, "resources": 0, "files": 1, "provenance": 1,
    "control": 2, "plants": 3, "sim": 4, "scenario": 5, "output": 6, "studies": 7,
    "testing": 8, "bench": 8, "cli": 9, "__init__": 10, "__main__": 10,
}
#: Lazy imports (inside functions) that go upwards on purpose: results that plot and export
#: themselves delegate to the output layer (as python-control's TimeResponseData.plot does).
DELEGATIONS = {("sim", "output"), ("scenario", "output")}
MAX_LINES = 450


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PKG.rglob("*.py")):
        rel = f.relative_to(PKG).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(["asv_jsbsim", *parts])] = f
    return out


MODULES = _modules()


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _resolve(module: str, node: ast.ImportFrom, path: Path) -> list[str]:
    if node.level == 0:
        base = node.module or ""
    else:
        pkg = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
        pkg = pkg[: len(pkg) - (node.level - 1)]
        base = ".".join(pkg + ([node.module] if node.module else []))
    if not base.startswith("asv_jsbsim"):
        return []
    names = [f"{base}.{a.name}" for a in node.names]
    return [n if n in MODULES else base for n in names]


def _imports(module: str, path: Path, *, lazy: bool) -> set[str]:
    """Modules of the package imported at module level (``lazy``: also inside functions)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = ast.walk(tree) if lazy else iter(tree.body)
    out: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.If) and not lazy:  # `if TYPE_CHECKING:` blocks are not run
            continue
        if isinstance(node, ast.ImportFrom):
            out.update(_resolve(module, node, path))
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("asv_jsbsim"))
    return out


def test_every_module_is_in_a_layer():
    assert {_layer(m) for m in MODULES} <= set(LAYERS)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_go_only_downwards(module):
    src = _layer(module)
    path = MODULES[module]
    for lazy in (False, True):
        for target in _imports(module, path, lazy=lazy):
            dst = _layer(target)
            if dst == src or target == "asv_jsbsim":
                continue
            if lazy and (src, dst) in DELEGATIONS:
                continue
            assert LAYERS[dst] < LAYERS[src], f"{module} ({src}) imports {target} ({dst})"


def test_no_import_cycle_between_modules():
    graph = {m: {t for t in _imports(m, p, lazy=False) if t in MODULES and t != m}
             for m, p in MODULES.items()}
    # a package's __init__ re-exports its modules: importing the package is not a cycle
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for t in graph[m]:
            if t.startswith(m + "."):
                continue
            if state.get(t) == 1:
                cycle = [*stack[stack.index(t):], t] if t in stack else [m, t]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if t not in state:
                visit(t, [*stack, t])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_over_450_lines(module):
    n = len(MODULES[module].read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{module}: {n} lines"


def test_only_plants_jsbsim_imports_jsbsim():
    for module, path in MODULES.items():
        if module.startswith("asv_jsbsim.plants.jsbsim"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level
                     else [])
            assert not any(n == "jsbsim" or n.startswith("jsbsim.") for n in names), module


def test_the_loop_knows_controllers_only_by_their_protocol():
    src = (PKG / "sim" / "loop.py").read_text(encoding="utf-8")
    assert "LADRCPPC" not in src and "isinstance(controller" not in src
    assert "getattr(controller" not in src
    assert 'extras["theta_measured"]' not in src  # the measurement is Sample.measured


def test_pyproject_lists_every_subpackage_and_the_data():
    """Every folder of the package with code is a listed package (or it would be missing from
    the wheel); the aircraft and scenarios are installed as package data."""
    import tomllib

    conf = tomllib.loads((PKG.parent / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {".".join(p.relative_to(PKG.parent).parts) for p in PKG.rglob("*")
               if p.is_dir() and p.name != "__pycache__" and any(p.glob("*.py"))}
    assert folders | {"asv_jsbsim"} <= set(conf["packages"]), sorted(
        folders - set(conf["packages"]))
    for f in folders:
        assert (PKG.parent / f.replace(".", "/") / "__init__.py").is_file(), f
    assert conf["package-dir"] == {"asv_jsbsim.aircraft": "aircraft",
                                   "asv_jsbsim.scenarios": "scenarios",
                                   "asv_jsbsim.validation": "validation"}
    assert (PKG / "py.typed").is_file()
