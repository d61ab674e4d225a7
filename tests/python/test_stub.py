"""The type stub (python/itasc/__init__.pyi) lists exactly the module's public members."""
import ast
import pathlib

import itasc

STUB = pathlib.Path(itasc.__file__).with_name("__init__.pyi")


def public(names):
    return {n for n in names if not n.startswith("_")}


def stub():
    """{top-level public name: node} of the stub (type aliases excluded: plain assignments)."""
    tree = ast.parse(STUB.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            out[node.target.id] = node
    return {k: v for k, v in out.items() if not k.startswith("_")}


def members(cls_node):
    methods, fields = set(), set()
    for node in cls_node.body:
        if isinstance(node, ast.FunctionDef):
            methods.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            fields.add(node.target.id)
    return public(methods), public(fields)


def test_module_members():
    assert set(stub()) == public(dir(itasc)) == set(itasc.__all__)


def test_class_members(source):
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    ctrl = itasc.Controller(task)
    _, status = ctrl.step(0.0, task.q0)
    sim = itasc.Simulator(task, duration=0.003)
    log = sim.run()
    instances = {"Task": task, "Controller": ctrl, "CycleStatus": status, "Estimate": ctrl.estimate, "Simulator": sim,
                 "Log": log, "Robot": itasc.Robot.from_urdf(str(source / "models/puma560.urdf"))}
    classes = {k: v for k, v in stub().items() if isinstance(v, ast.ClassDef) and k != "ConfigError"}
    assert set(classes) == set(instances)
    for name, node in classes.items():
        methods, fields = members(node)
        runtime = public(dir(getattr(itasc, name)))
        assert methods == runtime - fields, name
        if name == "CycleStatus":  # fields through __getattr__: the keys of as_dict()
            assert fields == set(status.as_dict()), name
        else:
            assert fields == public(dir(instances[name])) - runtime, name
