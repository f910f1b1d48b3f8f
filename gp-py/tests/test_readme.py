"""The Python quick starts of gp-py/README.md and of the repository's README.md run as written,
on the test model."""

import pathlib
import re

HERE = pathlib.Path(__file__).resolve()
PACKAGE_README = HERE.parents[1] / "README.md"
ROOT_README = HERE.parents[2] / "README.md"


def run_first_python_block(readme, model_path):
    blocks = re.findall(r"```python\n(.*?)```", readme.read_text(), flags=re.S)
    quick = blocks[0]
    assert 'gpbrdf.Model("model.gpb")' in quick
    scope = {}
    exec(compile(quick.replace('"model.gpb"', repr(str(model_path))), str(readme), "exec"), scope)
    return scope


def test_the_quick_start_runs(database):
    _, model_path, _ = database
    scope = run_first_python_block(PACKAGE_README, model_path)
    assert scope["rgb"].shape == (1, 3) and scope["table"].shape == (3, 16, 16, 32)
    assert scope["density"].shape == (1,) and (scope["density"] == scope["pdf"]).all()


def test_the_repository_readme_python_snippet_runs(database):
    _, model_path, _ = database
    scope = run_first_python_block(ROOT_README, model_path)
    assert scope["rgb"].shape == (1, 3) and scope["wi_s"].shape == (1, 3)
    assert scope["pdf"].shape == (1,) and scope["table"].shape == (3, 16, 16, 32)
    assert scope["albedo"].shape == (48,)
