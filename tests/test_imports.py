"""Importing the packages is quiet and light: no banner, no torch, matplotlib or stable-baselines3."""

import subprocess
import sys

import pytest

PACKAGES = ("ik_env", "decomposition", "learners", "comparison")


def _run(code):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)


@pytest.mark.parametrize("package", PACKAGES)
def test_importing_prints_nothing(package):
    result = _run(f"import {package}")
    assert (result.stdout, result.stderr) == ("", "")


def test_the_cli_help_prints_no_banner():
    result = subprocess.run(
        [sys.executable, "-m", "comparison", "--help"], capture_output=True, text=True, check=True, timeout=120
    )
    assert result.stdout.startswith("usage: ik-compare") and result.stderr == ""


def test_ik_env_leaves_the_heavy_packages_alone():
    heavy = ("torch", "matplotlib", "stable_baselines3")
    loaded = _run(f"import sys, ik_env; print(' '.join(m for m in {heavy} if m in sys.modules))").stdout.strip()
    assert loaded == ""


def test_a_failing_pybullet_import_is_still_reported(tmp_path):
    (tmp_path / "pybullet.py").write_text("raise ImportError('pybullet is broken here')\n")
    result = subprocess.run(
        [sys.executable, "-c", "import ik_env"],
        capture_output=True,
        text=True,
        timeout=120,
        env={"PYTHONPATH": str(tmp_path), "PATH": ""},
    )
    assert result.returncode != 0 and "pybullet is broken here" in result.stderr
