"""The package's layout: who may import whom, and how large a module may grow (issue 14)."""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).parents[1] / "hnnbook"
MODULES = sorted(p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts)


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def _imports_any(path: Path, prefixes: tuple[str, ...]) -> list[str]:
    return sorted(i for i in _imports(path) if any(i == p or i.startswith(p + ".") for p in prefixes))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_no_module_is_over_400_lines(path):
    assert len(path.read_text().splitlines()) <= 400


@pytest.mark.parametrize("module, banned", [
    ("training.py", ("hnnbook.store", "hnnbook.experiments")),          # the store wraps training from outside
    ("plotting", ("hnnbook.analyses", "hnnbook.experiments")),          # figures draw results, not analyses
    ("integrators", ("hnnbook.models", "hnnbook.systems", "hnnbook.experiments")),
    ("metrics.py", ("hnnbook",)),
    ("experiments/skeleton.py", ("hnnbook.experiments.registry",)),     # the registry stands above the skeleton
    ("names.py", ("hnnbook.config", "hnnbook.models", "hnnbook.experiments", "hnnbook.analyses")),  # kinds only
    ("catalog.py", ("hnnbook",)),                                        # the bottom: every registry is one
    ("kinds.py", ("hnnbook.config", "hnnbook.models", "hnnbook.systems", "hnnbook.experiments")),  # config reads it
    ("validate.py", ("hnnbook",)),                                       # the bottom: systems and config read it
    ("systems", ("hnnbook.config", "hnnbook.models", "hnnbook.data", "hnnbook.experiments")),  # config reads them
])
def test_layering(module, banned):
    paths = [PKG / module] if module.endswith(".py") else sorted((PKG / module).glob("*.py"))
    for path in paths:
        assert not _imports_any(path, banned), f"{path.relative_to(PKG)} imports {_imports_any(path, banned)}"


def test_no_experiment_module_imports_the_registry_or_another_experiment():
    """Experiments import the declaration, the skeleton, the ensemble helpers and the store wrapper only: no
    experiment knows another, and none imports the registry that lists them (that would close an import loop)."""
    shared = {"declare", "skeleton", "trained", "ensemble", "registry", "__init__"}
    exps = {p.stem for p in (PKG / "experiments").glob("*.py")} - shared
    for name in exps:
        got = _imports_any(PKG / "experiments" / f"{name}.py", ("hnnbook.experiments",))
        others = [i for i in got if i.split(".")[2] not in {"declare", "skeleton", "trained", "ensemble"}]
        assert not others, f"experiments/{name}.py imports {others}"


def test_the_constraints_pin_every_pin_of_pyproject_at_the_same_version():
    """constraints.txt pins the whole toolchain; a pin in pyproject.toml it contradicts (or lacks)
    would make the README's install fail or float."""
    import re
    import tomllib

    root = Path(__file__).parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    pins = [d for d in project["dependencies"] + sum(project["optional-dependencies"].values(), [])
            if "==" in d]
    lines = [x for x in (root / "constraints.txt").read_text().splitlines() if x and not x.startswith("#")]
    assert all(re.fullmatch(r"[A-Za-z0-9_.\-]+==[A-Za-z0-9_.\-+]+", x) for x in lines), "one name==version a line"
    constrained = {re.sub(r"[-_.]+", "-", x.split("==")[0]).lower(): x.split("==")[1] for x in lines}
    for pin in pins:
        name, version = pin.split("==")
        name = re.sub(r"[-_.]+", "-", name.split("[")[0]).lower()
        assert constrained.get(name) == version, f"{pin}: constraints.txt has {constrained.get(name)}"
