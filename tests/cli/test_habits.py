"""Everyday CLI habits: ``fofly --version``, a bare ``fofly`` prints the help, ``fofly list``
shows each algorithm's display name, description and paper."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

import pytest

import fofly
from fofly import algorithms
from fofly.cli import main
from fofly.cli.listing import metadata as class_metadata


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version(flag, capsys):
    with pytest.raises(SystemExit) as exc:
        main([flag])
    assert exc.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out == f"fofly {fofly.__version__}"
    assert fofly.__version__ == metadata.version("fofly")


def test_bare_fofly_prints_the_help_and_exits_0():
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from fofly.cli import main; sys.exit(main([]))"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: fofly")
    for command in ("list", "bench", "report", "demo"):
        assert f"    {command} " in proc.stdout


def test_list_shows_display_name_description_and_paper(toy, capsys):
    class Described(algorithms.Algorithm):
        """First docstring line."""

        display_name = "Described-Algo"
        description = "a one-line description"
        paper = "A. Author, A paper, 2020"

    algorithms.register("described", Described)
    try:
        assert main(["list"]) == 0
    finally:
        algorithms.unregister("described")
    out = capsys.readouterr().out
    lines = out.splitlines()
    k = next(i for i, line in enumerate(lines) if line.split()[:1] == ["described"])
    assert lines[k].split(None, 1)[1] == "Described-Algo: a one-line description"
    assert lines[k + 1].strip() == "paper: A. Author, A paper, 2020"
    assert lines[k + 2].strip() == "from: <runtime>"
    for name in ("hmfoa", "scipy-de", "cma-es", "nevergrad"):
        cls = algorithms.get(name)
        display, description, _ = class_metadata(cls, name)
        assert any(line.split(None, 1) == [name, f"{display}: {description}"] for line in lines)


def test_metadata_falls_back_on_the_name_and_the_docstring():
    class Bare(algorithms.Algorithm):
        """

        Does things.
        More text.
        """

    assert class_metadata(Bare, "bare") == ("bare", "Does things.", "")
