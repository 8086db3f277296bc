"""Run a project script (a benchmark, an example) as ``python path args...`` would, in this
process: the scripts import the fofly these tests import, without a fresh interpreter's
imports each."""

from __future__ import annotations

import contextlib
import io
import os
import runpy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run_script(path: Path, *args: str) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``python path *args``, run as ``__main__`` from the
    project root; ``sys.argv``, the working directory and torch's thread count are restored
    after."""
    import torch

    out, err = io.StringIO(), io.StringIO()
    argv, threads, cwd, code = sys.argv, torch.get_num_threads(), os.getcwd(), 0
    try:
        sys.argv = [str(path), *args]
        os.chdir(ROOT)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                runpy.run_path(str(path), run_name="__main__")
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    finally:
        sys.argv = argv
        os.chdir(cwd)
        torch.set_num_threads(threads)
    return code, out.getvalue(), err.getvalue()
