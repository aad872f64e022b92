"""What a user's type checker makes of the README's lines: pyright must accept them as written."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

# The README's example of a perturbation once failed pyright and mypy: its fields were typed as float64 arrays.
_SNIPPET = """\
import gymnasium as gym
import numpy as np

import ik_env

arm = gym.make("ArmIK-v0", robot="kuka-kr6-r700", workspace="reference")
robot = ik_env.as_robot(arm)
robot.perturb(ik_env.Perturbation(joint_offset=[0, 0.05, 0, 0, 0, 0]))
p = ik_env.Perturbation(payload=2, joint_compliance=(1e-5,) * 6, origin_translation=np.zeros((6, 3)))
total: np.ndarray = (p + p).joint_offset + 1.0
"""


def test_pyright_accepts_the_readme_perturbation(tmp_path):
    pyright = Path(sys.executable).with_name("pyright")
    if not pyright.exists():
        found = shutil.which("pyright")
        if found is None:
            pytest.skip("pyright is not installed (the test extra installs it)")
        pyright = Path(found)
    (tmp_path / "snippet.py").write_text(_SNIPPET)
    root = Path(__file__).resolve().parents[1]
    (tmp_path / "pyrightconfig.json").write_text(f'{{"extraPaths": ["{root.as_posix()}"]}}')
    result = subprocess.run(
        [str(pyright), "--pythonpath", sys.executable, "snippet.py"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
