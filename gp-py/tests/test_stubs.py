"""The type stubs (gpbrdf/_gpbrdf.pyi) say what the extension module has: the same classes,
methods, properties and functions, with the same parameter names in the same order."""

import ast
import inspect
import pathlib

import gpbrdf
import gpbrdf._gpbrdf as ext

STUBS = pathlib.Path(gpbrdf.__file__).with_name("_gpbrdf.pyi")


def stub_tree():
    """{name: parameter names} for functions, {class: {member: parameter names or "property"}}."""
    out = {}
    for node in ast.parse(STUBS.read_text()).body:
        if isinstance(node, ast.FunctionDef):
            out[node.name] = [a.arg for a in node.args.args]
        elif isinstance(node, ast.ClassDef):
            members = {}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    is_property = any(isinstance(d, ast.Name) and d.id == "property"
                                      for d in item.decorator_list)
                    members[item.name] = "property" if is_property else [a.arg for a in item.args.args]
            out[node.name] = members
    return out


def parameters(f, drop_self):
    names = list(inspect.signature(f).parameters)
    return names[1:] if drop_self and names and names[0] == "self" else names


def test_stubs_match_the_extension_module():
    stubs = stub_tree()
    public = {n for n in dir(ext) if not n.startswith("_")}
    assert public == {n for n in stubs if not n.startswith("_")}
    for name in public:
        thing = getattr(ext, name)
        if inspect.isclass(thing):
            runtime = {n for n, v in vars(thing).items() if not n.startswith("_")}
            assert runtime == {n for n in stubs[name] if not n.startswith("_")}, name
            for member, stub in stubs[name].items():
                if stub == "property":
                    value = inspect.getattr_static(thing, member)
                    assert not callable(value), f"{name}.{member} is a method, the stub a property"
                    continue
                if member == "__init__":
                    got = parameters(thing, False)
                else:
                    got = parameters(getattr(thing, member), True)
                assert got == stub[1:], f"{name}.{member}: {got} at run time, {stub[1:]} in the stubs"
        else:
            assert parameters(thing, False) == stubs[name], name
