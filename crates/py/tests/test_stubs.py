"""The wheel carries type stubs: `helplab/_core.pyi` and `py.typed` are installed with the
package, and the stubs name every public function, class, method and property of the native
module with its parameters in order."""

import ast
import importlib.resources
import inspect

import helplab
from helplab import _core

PACKAGE = importlib.resources.files("helplab")


def stub_tree():
    return ast.parse((PACKAGE / "_core.pyi").read_text())


def parameters(node):
    args = node.args
    names = [a.arg for a in [*args.posonlyargs, *args.args, *args.kwonlyargs]]
    if args.vararg:
        names.append("*" + args.vararg.arg)
    if args.kwarg:
        names.append("**" + args.kwarg.arg)
    return [n for n in names if n != "self"]


def runtime_parameters(obj):
    names = []
    for p in inspect.signature(obj).parameters.values():
        prefix = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "")
        names.append(prefix + p.name)
    return [n for n in names if n != "self"]


def stub_defaults(node):
    """The stub's default of each parameter that has one, as a Python value."""
    args = node.args
    positional = [*args.posonlyargs, *args.args]
    pairs = list(zip(positional[len(positional) - len(args.defaults):], args.defaults))
    pairs += [(a, d) for a, d in zip(args.kwonlyargs, args.kw_defaults) if d is not None]
    return {a.arg: ast.literal_eval(d) for a, d in pairs}


def runtime_defaults(obj):
    return {p.name: p.default for p in inspect.signature(obj).parameters.values() if p.default is not p.empty}


def public(name):
    return not name.startswith("__") or name in {"__reduce__", "__getstate__", "__setstate__", "__sklearn_is_fitted__"}


def test_the_stubs_and_py_typed_are_installed():
    assert (PACKAGE / "py.typed").is_file()
    assert (PACKAGE / "_core.pyi").is_file()


def test_the_stubs_name_every_public_function_class_and_method_with_its_parameters():
    tree = stub_tree()
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name in dir(_core):
        if not public(name) or name == "__version__":
            continue
        obj = getattr(_core, name)
        if isinstance(obj, type):
            assert name in classes, f"class {name} is missing from _core.pyi"
            body = {n.name: n for n in classes[name].body if isinstance(n, ast.FunctionDef)}
            fields = {n.target.id for n in classes[name].body if isinstance(n, ast.AnnAssign)}
            if obj.__text_signature__ is not None:
                assert parameters(body["__init__"]) == runtime_parameters(obj), name
                # The defaults shown at runtime (help() and inspect) and in the stubs agree, and no
                # default is left unrendered.
                assert stub_defaults(body["__init__"]) == runtime_defaults(obj), name
            for member, value in vars(obj).items():
                if not public(member):
                    continue
                assert member in body or member in fields, f"{name}.{member} is missing from _core.pyi"
                if callable(getattr(obj, member)) and member in body:
                    assert parameters(body[member]) == runtime_parameters(getattr(obj, member)), f"{name}.{member}"
        else:
            assert name in functions, f"function {name} is missing from _core.pyi"
            assert parameters(functions[name]) == runtime_parameters(obj), name
            assert stub_defaults(functions[name]) == runtime_defaults(obj), name
    # Nothing in the stubs that the module lacks.
    for name in [*functions, *classes]:
        assert hasattr(_core, name), f"_core.pyi names {name}, which helplab._core does not have"
    assert helplab.__version__ == _core.__version__
