# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""Documentation of the package: the type stub declares every public name, everything public
has a docstring, help(idmatte) reads well, and the docstring examples run."""

import ast
import inspect
import pydoc
from pathlib import Path

import pytest

import idmatte
from idmatte import jobs


def stub_tree():
    path = Path(idmatte.__file__).with_name("__init__.pyi")
    assert path.exists(), f"no type stub next to the package: {path}"
    return ast.parse(path.read_text(), filename=str(path))


def stub_names(tree):
    """Top-level names the stub declares -> the class body (or None)."""
    names = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = None
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    names[t.id] = None
        elif isinstance(node, ast.ImportFrom):
            for alias in node.names:
                names[alias.asname or alias.name] = None
    return names


def class_members(node):
    return {n.name for n in node.body if isinstance(n, ast.FunctionDef)}


def public_members(cls):
    return {n for n in dir(cls) if not n.startswith("_")}


def test_every_public_name_is_stubbed():
    names = stub_names(stub_tree())
    missing = [n for n in idmatte.__all__ if n not in names]
    assert not missing, f"not in __init__.pyi: {missing}"
    # __all__ is complete: every public attribute of the package is listed.
    public = {n for n in vars(idmatte) if not n.startswith("_")} - {"json", "os"}
    assert public <= set(idmatte.__all__), public - set(idmatte.__all__)


@pytest.mark.parametrize("cls_name", ["File", "Layer", "Selection", "Mattes"])
def test_every_member_is_stubbed(cls_name):
    node = stub_names(stub_tree())[cls_name]
    assert isinstance(node, ast.ClassDef)
    runtime = public_members(getattr(idmatte, cls_name))
    if cls_name == "Mattes":  # Mapping's mixins (get, keys, ...) come from the base class
        runtime -= public_members(__import__("collections.abc").abc.Mapping)
    missing = runtime - class_members(node)
    assert not missing, f"{cls_name} members not in __init__.pyi: {sorted(missing)}"
    extra = class_members(node) - runtime - {n for n in class_members(node) if n.startswith("_")}
    assert not extra, f"stubbed but not in {cls_name}: {sorted(extra)}"


def test_stub_functions_are_annotated():
    for node in ast.walk(stub_tree()):
        if isinstance(node, ast.FunctionDef):
            assert node.returns is not None, f"{node.name} has no return annotation"


def documented_objects():
    for name in idmatte.__all__:
        obj = getattr(idmatte, name)
        if name in ("__version__",):
            continue
        yield f"idmatte.{name}", obj
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member in public_members(obj):
                if obj is idmatte.Mattes and member in ("get", "items", "keys", "values"):
                    continue
                yield f"idmatte.{name}.{member}", getattr(obj, member)
    for name in jobs.__all__:
        obj = getattr(jobs, name)
        yield f"idmatte.jobs.{name}", obj
        if inspect.isclass(obj):
            for member in public_members(obj):
                if member in vars(list):
                    continue
                yield f"idmatte.jobs.{name}.{member}", getattr(obj, member)


def test_everything_has_a_docstring():
    undocumented = []
    for qualname, obj in documented_objects():
        if isinstance(obj, (str, int, float)):
            continue
        doc = inspect.getdoc(obj)
        if not doc or len(doc.strip()) < 15:
            undocumented.append(qualname)
    assert not undocumented, f"no docstring: {undocumented}"


def test_docstrings_say_when_the_gil_is_released():
    for name in ("matte", "pick", "keyable", "preview", "ranks", "decrypt", "save_matte",
                 "select"):
        assert "GIL" in inspect.getdoc(getattr(idmatte.Layer, name)), name
    assert "GIL" in inspect.getdoc(idmatte.open)
    assert "GIL" in inspect.getdoc(idmatte.render)


def test_help_is_readable():
    text = pydoc.render_doc(idmatte, renderer=pydoc.plaintext)
    for needle in ("ranked ID-coverage", "class Layer", "matte(self: idmatte.Layer, items", "class File",
                   "class Mattes", "open(path: object) -> idmatte.File", "parse_list(text: str) -> List[str]", "Error", "idmatte.jobs",
                   "(xbegin, ybegin, xend, yend)"):
        assert needle in text, needle
    assert "pybind11_builtins" not in text.split("CLASSES")[0]
    assert "idmatte._idmatte." not in text  # types show as idmatte.X
    layer_help = pydoc.render_doc(idmatte.Layer, renderer=pydoc.plaintext)
    assert "data window" in layer_help and "nthreads" in layer_help
    jobs_help = pydoc.render_doc(jobs, renderer=pydoc.plaintext)
    assert ("extract_sequence(pattern, frames, layer, mattes, out_pattern=None, client=None"
            in jobs_help)


def test_docstring_examples():
    # The >>> lines of the function docstrings that need no file.
    assert idmatte.id_hex(idmatte.name_to_id("bunny")) == "13851a76"
    assert hex(idmatte.hash_name("bunny")) == "0x13851a76"
    assert idmatte.id_hex("bunny") == "13851a76"
    assert idmatte.id_hex(idmatte.name_to_id("cube")) == "d9682f08"
    assert idmatte.parse_list('a, "b c", "with comma, and \\"quotes\\""') == [
        "a", "b c", 'with comma, and "quotes"']
    assert idmatte.format_list(["a", "b c"]) == 'a, "b c"'
    assert idmatte.escape_name("a*b") == "a\\*b"
    doc = inspect.getdoc(idmatte.raw_id_entry)
    assert repr(idmatte.raw_id_entry(idmatte.name_to_id("bunny"))) in doc
