"""Dependency direction (DEVELOPERS.md): md and sph never import each other; the
foundation layer hybrid.core imports nothing else of the project."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ("md", "sph", "coupling", "hybrid")


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return {n for n in names if n.split(".")[0] in PROJECT}


def allowed(package: str, module: str) -> bool:
    top = module.split(".")[0]
    if package == "hybrid/core":
        return module.startswith("hybrid.core")
    if package == "md":
        return top == "md" or module.startswith("hybrid.core") or module == "hybrid"
    if package == "sph":
        return top == "sph" or module.startswith("hybrid.core") or module == "hybrid"
    if package == "coupling":
        return top in ("coupling", "md", "sph") or module.startswith("hybrid.core") or module == "hybrid"
    return True


@pytest.mark.parametrize("package", ["hybrid/core", "md", "sph", "coupling"])
def test_dependency_direction(package):
    bad = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for module in imported_modules(path):
            if not allowed(package, module):
                bad.append(f"{path.relative_to(ROOT)} imports {module}")
    assert not bad, "\n".join(bad)
