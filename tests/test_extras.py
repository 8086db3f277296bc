"""Install weight: the core works alone; each missing extra is a clear error naming the pip
command (tested with the import blocked)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

import fofly
from fofly.cli import main
from fofly.errors import MissingDependencyError
from fofly.testing import CheckProblem

ROOT = Path(__file__).resolve().parents[1]
EXTRA_MODULES = (
    "matplotlib", "dask", "distributed", "cma", "nevergrad", "cocoex", "cocopp", "ioh"
)  # fmt: skip


def _blocked(monkeypatch, *modules):
    """``import m`` (and of any submodule already imported) now raises ImportError."""
    loaded = [k for k in sys.modules if any(k.startswith(f"{m}.") for m in modules)]
    for m in [*modules, *loaded]:
        monkeypatch.setitem(sys.modules, m, None)


def _pip(extra):
    return f"install it with: pip install 'fofly[{extra}]'"


def test_the_extras_are_declared_and_the_core_lacks_them():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = " ".join(project["dependencies"])
    for heavy in ("matplotlib", "dask", "cma", "nevergrad", "coco", "numba"):
        assert heavy not in core
    extras = project["optional-dependencies"]
    assert extras["all"] == ["fofly[dask,plot,baselines,coco,fast,cec,xacro]"]
    assert [r.split(">")[0] for r in extras["cec"]] == ["ioh"]
    assert [r.split(">")[0] for r in extras["fast"]] == ["numba"]
    assert any(r.startswith("dask[distributed]") for r in extras["dask"])
    assert any(r.startswith("matplotlib") for r in extras["plot"])
    assert {r.split(">")[0] for r in extras["baselines"]} == {"cma", "nevergrad"}
    assert {"coco-experiment", "cocopp", "six"} <= {r.split(">")[0] for r in extras["coco"]}


def test_missing_baselines(monkeypatch):
    _blocked(monkeypatch, "cma", "nevergrad")
    for name, module in (("cma-es", "cma"), ("nevergrad", "nevergrad")):
        with pytest.raises(MissingDependencyError) as exc:
            fofly.algorithms.make(name, CheckProblem())
        assert str(exc.value).startswith(f"{module} is needed for the {name} algorithm")
        assert _pip("baselines") in str(exc.value)


def test_missing_ioh(monkeypatch):
    _blocked(monkeypatch, "ioh")
    from fofly.envs.cec import CEC2022Problem

    with pytest.raises(MissingDependencyError, match=r"ioh is needed for the CEC 2022 problems"):
        CEC2022Problem(1, 10)
    with pytest.raises(MissingDependencyError, match=r"pip install 'fofly\[cec\]'"):
        fofly.make("CEC2022", function=3)


def test_missing_coco(monkeypatch, tmp_path, capsys):
    _blocked(monkeypatch, "cocoex")
    from fofly.envs.bbob import BBOBProblem

    with pytest.raises(MissingDependencyError, match=r"cocoex is needed for the BBOB problems"):
        BBOBProblem(1, 1, 2)
    with pytest.raises(MissingDependencyError, match=r"pip install 'fofly\[coco\]'"):
        fofly.make("BBOB", function=3)
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--suite", "bbob", "-a", "foa", "-o", str(tmp_path), "-q"])
    assert exc.value.code == 2
    assert _pip("coco") in capsys.readouterr().err


def test_missing_dask(monkeypatch, toy, tmp_path, capsys):
    _blocked(monkeypatch, "distributed", "dask")
    argv = ["bench", "-a", "toy", "-p", "Sphere:dim=3", "--runs", "1", "--max-iter", "2", "-q"]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "-o", str(tmp_path / "r.jsonl"), "--scheduler", "tcp://127.0.0.1:9"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "distributed is needed for running a bench on a Dask scheduler" in err
    assert _pip("dask") in err


def test_missing_matplotlib(monkeypatch, tmp_path):
    from fofly.bench.plots import plot_convergence

    _blocked(monkeypatch, "matplotlib", "matplotlib.pyplot")
    with pytest.raises(MissingDependencyError) as exc:
        plot_convergence([("f1", [])], tmp_path / "fig.png")
    assert str(exc.value) == f"matplotlib is needed for plots but is not installed; {_pip('plot')}"


def test_the_core_works_with_every_extra_blocked(tmp_path):
    script = textwrap.dedent(
        f"""
        import importlib.abc, sys
        BLOCKED = {EXTRA_MODULES!r}
        class Refuse(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in BLOCKED:
                    raise ModuleNotFoundError(f"blocked: {{name}}")
        sys.meta_path.insert(0, Refuse())
        import fofly
        from fofly.cli import main
        res = fofly.minimize("Sphere", "hmfoa", max_iter=3, seed=0, dim=3)
        assert res.nit == 3
        assert main(["list"]) == 0
        argv = ["bench", "-a", "foa", "-p", "Sphere:dim=3", "--runs", "2", "--max-iter", "3"]
        assert main([*argv, "--in-process", "-q", "-o", {str(tmp_path / "r.jsonl")!r}]) == 0
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED)
        assert not loaded, loaded
        print("core ok")
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.rstrip().endswith("core ok")
    assert "cma-es" in proc.stdout and "nevergrad" in proc.stdout  # listed, extra or not


@pytest.mark.slow
def test_an_installed_numba_that_fails_to_import_falls_back_with_a_warning(tmp_path):
    """A broken llvmlite (any error on import, not just ImportError): the IK solver and the FK
    run on the numpy engine, with one warning saying why."""
    (tmp_path / "numba").mkdir()
    (tmp_path / "numba" / "__init__.py").write_text("raise OSError('libllvmlite.so: bad ELF')\n")
    script = textwrap.dedent(
        """
        import warnings
        warnings.simplefilter("always")
        import numpy as np
        import fofly.robots as robots
        from fofly.ik import solve
        arm = robots.make("yumi-left")
        with warnings.catch_warnings(record=True) as caught:
            T = arm.fk(np.zeros(arm.dof))
            res = solve(arm, T, seed=0)
        assert bool(np.all(res.success)), res
        print([str(w.message) for w in caught])
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])},
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    (message,) = eval(proc.stdout.strip().splitlines()[-1])
    assert message == (
        "numba is installed but fails to import (OSError: libllvmlite.so: bad ELF); "
        "fofly runs without it"
    )
