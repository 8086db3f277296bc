"""The documentation site builds with Sphinx, warnings as errors (docs/conf.py).

A step of its own in ``.ci/run`` (``python -m pytest -m docs``), beside lint and the type
check, and not part of the default run (``-m 'not docs'`` in pyproject.toml)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]  # needs fofly[docs]: sphinx, myst-parser, ...


@pytest.mark.docs
@pytest.mark.filterwarnings("ignore:.*Check CHANGES for Sphinx API modifications")
def test_the_site_builds_without_a_warning(tmp_path, capsys):
    # in this process (fofly and its dependencies are imported already): sphinx-build's own
    # entry point, its warnings on stderr and in a file
    from sphinx.cmd.build import build_main

    out, warnings = tmp_path / "html", tmp_path / "warnings.txt"
    argv = ["-W", "--keep-going", "-q", "-b", "html", "-w", str(warnings)]
    rc = build_main([*argv, "-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err[-4000:]
    assert err.strip() == "" and warnings.read_text(encoding="utf-8") == "", err[-4000:]
    pages = {p.stem for p in out.glob("*.html")}
    assert {"index", "api", "problems", "optimisers", "ik", "bench", "spec"} <= pages
    api = (out / "api.html").read_text(encoding="utf-8")
    for name in ("fofly.runner.minimize", "fofly.ik.solve", "fofly.algorithms.Algorithm"):
        assert f'id="{name}"' in api, f"{name} is not in the API reference"
    assert (out / "_images" / "ik_yumi.png").is_file()  # the figure the IK page shows
