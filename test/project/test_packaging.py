"""The wheel that ``pip install .`` builds: every module, every parameter file as the package
data ``wpg_params``, the ``wpg`` entry point, and params found from it (``wpg_core.paths``'s
third rule) when no checkout is there.

The wheel is built from a copy of the sources with setuptools' PEP 517 backend, as pip does
with ``--no-build-isolation`` (no network, ~2 s).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from wpg_testing import ROOT

PACKAGES = ("wpg_core", "wpg_msgs_py", "wpg_ros")


def _ignore(_dir, names):
    return [n for n in names if n == "__pycache__" or n.endswith((".egg-info", ".pyc"))]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("packaging")
    proj = tmp / "proj"
    proj.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, proj / name)
    for pkg in PACKAGES:
        shutil.copytree(ROOT / "src" / pkg, proj / "src" / pkg, ignore=_ignore)
    shutil.copytree(ROOT / "params", proj / "params", ignore=_ignore)
    out = tmp / "dist"
    out.mkdir()
    build = (
        "import sys; from setuptools import build_meta; print(build_meta.build_wheel(sys.argv[1]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", build, str(out)],
        cwd=proj,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    wheels = list(out.glob("wpg-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _names(wheel: Path) -> set[str]:
    with zipfile.ZipFile(wheel) as z:
        return set(z.namelist())


def test_wheel_ships_every_parameter_file_as_wpg_params(wheel):
    names = _names(wheel)
    params = sorted(
        p.relative_to(ROOT / "params").as_posix()
        for p in (ROOT / "params").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    )
    assert "nao.yaml" in params and "footsteps/forward.yaml" in params
    missing = [p for p in params if f"wpg_params/{p}" not in names]
    assert not missing, f"params/ files not in the wheel: {missing}"
    for must in (
        "nao.yaml",
        "pattern.yaml",
        "nodes.yaml",
        "nao_hal.yaml",
        "physics.yaml",
        "planner.yaml",
        "fastdds_localhost.xml",
        "footsteps/forward.yaml",
        "footsteps/backward.yaml",
        "footsteps/curve.yaml",
        "footsteps/turn.yaml",
    ):
        assert f"wpg_params/{must}" in names


def test_wheel_ships_every_module_and_the_entry_point(wheel):
    names = _names(wheel)
    modules = sorted(
        p.relative_to(ROOT / "src").as_posix()
        for pkg in PACKAGES
        for p in (ROOT / "src" / pkg).rglob("*.py")
        if "__pycache__" not in p.parts
    )
    assert "wpg_core/paths.py" in modules and "wpg_ros/cli/main.py" in modules
    missing = [m for m in modules if m not in names]
    assert not missing, f"modules not in the wheel: {missing}"
    # nothing from the checkout besides the packages and their data
    tops = {n.split("/")[0] for n in names}
    assert tops == {*PACKAGES, "wpg_params", "wpg-0.1.0.dist-info"}, tops
    with zipfile.ZipFile(wheel) as z:
        entry_points = z.read("wpg-0.1.0.dist-info/entry_points.txt").decode()
        metadata = z.read("wpg-0.1.0.dist-info/METADATA").decode()
    assert "wpg = wpg_ros.cli.main:main" in entry_points
    requires = [line for line in metadata.splitlines() if line.startswith("Requires-Dist:")]
    runtime = [r for r in requires if "extra ==" not in r]
    for dep in ("numpy", "scipy", "pin", "proxsuite", "PyYAML", "mcap", "mujoco"):
        assert any(r.split()[1].startswith(dep) for r in runtime), (dep, runtime)
    for test_only in ("pytest", "hypothesis", "rosbags", "qpsolvers", "ruff", "mypy"):
        assert not any(test_only in r for r in runtime), (test_only, runtime)


def test_installed_wheel_finds_its_params_from_any_directory(wheel, tmp_path):
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as z:
        z.extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("WPG_PARAMS_DIR", "PYTHONPATH")}
    env["PYTHONPATH"] = str(site)
    # -S: no site-packages, so the checkout's editable install cannot answer instead
    probe = "import wpg_core.paths as p; print(p.PARAMS_DIR); print(p.__file__)"
    done = subprocess.run(
        [sys.executable, "-S", "-c", probe],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    params_dir, module = (Path(line) for line in done.stdout.split())
    assert module.is_relative_to(site), module
    assert params_dir == site / "wpg_params"
    assert (params_dir / "nao.yaml").is_file()
    assert (params_dir / "footsteps" / "forward.yaml").is_file()
