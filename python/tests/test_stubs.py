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
        if c.name == "Model":
            # Its real parameters are looked up in the core's table by `__getattr__`.
            runtime = runtime()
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


def test_model_stub_keywords_are_the_model_table():
    tree = ast.parse(STUB.read_text())
    model = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Model")
    # `to_dict` leaves `start` and a later parameter at 0 out, as a configuration file does.
    keys = list(_polytube.Model(start=1, mu_l=1.0).to_dict())
    for name in ["__init__", "replace"]:
        f = next(i for i in model.body if isinstance(i, ast.FunctionDef) and i.name == name)
        assert [a.arg for a in f.args.kwonlyargs] == keys, name
    props = [
        i.name
        for i in model.body
        if isinstance(i, ast.FunctionDef)
        and any(isinstance(d, ast.Name) and d.id == "property" for d in i.decorator_list)
    ]
    assert props[: len(keys)] == keys
