"""The installed package: version, typing files, stub, README and CI agree."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import mrlsp_env
from mrlsp_env import _core

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_exported():
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", mrlsp_env.__version__)
    assert _core.__version__ == mrlsp_env.__version__.split("+")[0]


def test_core_is_an_optimised_build():
    assert _core.__build__ == "release"


def test_typing_files_ship_with_the_package():
    package = Path(mrlsp_env.__file__).parent
    assert (package / "py.typed").exists()
    stub = ast.parse((package / "_core.pyi").read_text())
    stubbed = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {name for name in dir(_core) if not name.startswith("_")}
    assert stubbed == public


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    command = re.search(r"<!-- test-command -->\s*```(?:bash|sh)?\n(.+?)\n```", readme, re.S)
    assert command, "README.md must mark its test command with <!-- test-command -->"
    assert command.group(1).strip() in ci


def test_a_foreign_agents_package_gives_a_clear_error(tmp_path):
    # The OpenAI Agents SDK imports as `agents`; found first on sys.path it would shadow
    # the planners. Importing mrlsp_env must say so, naming both packages.
    import subprocess
    import sys

    (tmp_path / "agents").mkdir()
    (tmp_path / "agents" / "__init__.py").write_text("FOREIGN = True\n")
    proc = subprocess.run(
        [sys.executable, "-c", "import mrlsp_env"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode != 0
    assert "ImportError" in proc.stderr and "'agents' resolves to" in proc.stderr
    assert str(tmp_path / "agents") in proc.stderr and "mrlsp-env's" in proc.stderr
    ok = subprocess.run(
        [sys.executable, "-c", "import mrlsp_env, agents.registry"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0, ok.stderr


@pytest.mark.slow  # pip prepares the package's metadata once per interpreter
@pytest.mark.parametrize("version", ["3.12", "3.13"])
def test_newer_pythons_are_refused_with_a_clear_message(version):
    # PyO3 0.17 (the crate Debian packages) predates CPython 3.12, and the bindings use the
    # buffer protocol, which its abi3 build lacks; requires-python says so.
    import subprocess
    from pathlib import Path

    # pyenv's interpreters, by their real paths (its shims refuse versions not selected).
    found = sorted((Path.home() / ".pyenv" / "versions").glob(f"{version}.*/bin/python{version}"))
    if not found:
        pytest.skip(f"no python{version} here")
    python = str(found[-1])
    proc = subprocess.run(
        [python, "-m", "pip", "install", "--dry-run", "--no-deps", str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode != 0
    assert "requires a different Python" in proc.stderr and "<3.12" in proc.stderr
