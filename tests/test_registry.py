"""The registry: built-ins without entry-point metadata, third-party entry points that fail."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from delaycomp import registry
from delaycomp.errors import RegistryError

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str, *, pythonpath: str = "", cwd=ROOT):
    env = {**os.environ, "PYTHONPATH": pythonpath}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300, check=False)


def test_builtins_register_without_entry_point_metadata():
    # an environment whose metadata lacks the groups (a stale install, a bare checkout): the
    # API and the CLI import the built-ins themselves, also in sweep worker processes
    hide = "import importlib.metadata as m; m.entry_points = lambda **kw: []\n"
    api = _python(hide + "import delaycomp\n"
                  "sc = delaycomp.load_scenario('configs/fig6_8.yaml')\n"
                  "print(sorted(sc.cases), sc.figure.kind)")
    assert api.returncode == 0, api.stderr
    assert api.stdout.strip() == "['no_delay', 'tau10'] time"
    cli = _python(hide + "import sys; from delaycomp.cli import main\n"
                  "sys.argv = ['delaycomp', 'validate', 'configs/fig5_4.yaml']; main()")
    assert cli.returncode == 0, cli.stderr
    assert "configs/fig5_4.yaml: ok" in cli.stdout


def test_a_broken_plugin_is_named_and_does_not_stop_the_others(tmp_path):
    dist = tmp_path / "broken_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[delaycomp.blocks]\nbroken = no_such_module_xyz\n")
    out = _python("import sys; from delaycomp.cli import main\n"
                  "sys.argv = ['delaycomp', 'blocks']; main()", pythonpath=str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "smith: classical Smith predictor" in out.stdout  # the built-ins are all there
    assert "entry point 'broken' (no_such_module_xyz)" in out.stderr
    assert "ModuleNotFoundError" in out.stderr
    bad = _python("from delaycomp.registry import lookup\nimport delaycomp.blocks\n"
                  "try:\n    lookup('compensator', 'nothing_here')\n"
                  "except Exception as err:\n    print(err)", pythonpath=str(tmp_path))
    assert "failed to load: 'broken' (no_such_module_xyz)" in bad.stdout


def test_register_refuses_a_duplicate_name_and_unregister_removes():
    class A:
        pass

    class B:
        pass

    registry.register("test_dup_xyz", kind="signal")(A)
    try:
        with pytest.raises(RegistryError, match="duplicate signal block name 'test_dup_xyz'"):
            registry.register("test_dup_xyz", kind="signal")(B)
        assert registry.lookup("signal", "test_dup_xyz") is A
    finally:
        registry.unregister("test_dup_xyz", kind="signal")
    with pytest.raises(RegistryError, match="unknown signal block 'test_dup_xyz'"):
        registry.lookup("signal", "test_dup_xyz")
