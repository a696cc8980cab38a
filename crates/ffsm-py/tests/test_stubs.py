# The type stubs shipped in the wheel (ffsm/__init__.pyi, py.typed) name exactly the module's public functions, classes and their members.
import ast
import pathlib

import ffsm


def stub_tree():
    pkg = pathlib.Path(ffsm.__file__).parent
    stub = pkg / "__init__.pyi"
    assert stub.is_file(), f"no stub in the installed package {pkg}"
    assert (pkg / "py.typed").is_file()
    return ast.parse(stub.read_text())


def test_stub_names_match_the_module():
    tree = stub_tree()
    stub_defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    module = {k for k in dir(ffsm) if not k.startswith("__")}
    assert set(stub_defs) == module - {"ffsm"}, (set(stub_defs) ^ (module - {"ffsm"}))
    for name, node in stub_defs.items():
        if isinstance(node, ast.ClassDef):
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
            actual = {k for k in vars(getattr(ffsm, name)) if not k.startswith("__")}
            assert members == actual, (name, members ^ actual)
