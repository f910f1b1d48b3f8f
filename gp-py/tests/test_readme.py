"""gp-py/README.md's quick start runs as written, on the test model."""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_the_quick_start_runs(database):
    _, model_path, _ = database
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    quick = blocks[0]
    assert 'gpbrdf.Model("model.gpb")' in quick
    scope = {}
    exec(compile(quick.replace('"model.gpb"', repr(str(model_path))), str(README), "exec"), scope)
    assert scope["rgb"].shape == (1, 3) and scope["table"].shape == (3, 16, 16, 32)
    assert scope["density"].shape == (1,) and (scope["density"] == scope["pdf"]).all()
