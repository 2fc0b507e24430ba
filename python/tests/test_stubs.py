"""The type stubs describe the extension module: every name they list exists."""

from __future__ import annotations

import ast
from pathlib import Path

import polytube
from polytube import _polytube

STUB = Path(polytube.__file__).with_name("_polytube.pyi")


def test_stub_names_exist_at_run_time():
    tree = ast.parse(STUB.read_text())
    classes = [n for n in tree.body if isinstance(n, ast.ClassDef)]
    assert {c.name for c in classes} >= {"Model", "Simulation", "Ensemble"}
    for c in classes:
        runtime = getattr(_polytube, c.name)
        for item in c.body:
            if isinstance(item, ast.FunctionDef) and item.name != "__init__":
                assert hasattr(runtime, item.name), f"{c.name}.{item.name}"
    public = {name for name in dir(_polytube.Model) if not name.startswith("_")}
    stubbed = {
        item.name
        for c in classes
        if c.name == "Model"
        for item in c.body
        if isinstance(item, ast.FunctionDef)
    }
    assert public <= stubbed, public - stubbed
    for cls in ["Simulation", "Ensemble"]:
        runtime = {n for n in dir(getattr(_polytube, cls)) if not n.startswith("_")}
        stubbed = {
            item.name
            for c in classes
            if c.name == cls
            for item in c.body
            if isinstance(item, ast.FunctionDef)
        }
        assert runtime <= stubbed, (cls, runtime - stubbed)
    for name in polytube.__all__:
        assert hasattr(polytube, name)
