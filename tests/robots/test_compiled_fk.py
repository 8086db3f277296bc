"""The compiled FK (numba) gives the numpy kernel's bits, for every arm and batch size."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
import torch
from helpers.arms import all_arms

from fofly import _jit as jt
from fofly.robots import compiled as ck
from fofly.robots._fk import compiled_kernels

BATCHES = (1, 3, 7, 1000)


@pytest.fixture(scope="module", params=all_arms(), ids=lambda a: a.name)
def arm(request):
    return request.param


def _joints(arm, b, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.lower - 0.5, arm.upper + 0.5, (b, arm.dof))


def test_numba_is_the_default_for_cpu_input():
    assert compiled_kernels() is ck


@pytest.mark.parametrize("b", BATCHES)
def test_pose_fk_and_fitness_have_the_numpy_kernels_bits(arm, b):
    k = arm._kernel
    q = _joints(arm, b)
    np.testing.assert_array_equal(k.pose34(q, layout="compiled"), k.pose34(q, layout="first"))
    full = arm.fk(q)
    assert full.shape == (b, 4, 4)
    np.testing.assert_array_equal(full[:, :3], k.pose34(q, layout="first"))
    np.testing.assert_array_equal(full[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (b, 1)))
    rng = np.random.default_rng(1)
    W = rng.uniform(0.5, 2.0, (3, 4))
    for T in (rng.normal(size=(3, 4)), rng.normal(size=(b, 3, 4))):  # shared, per row
        np.testing.assert_array_equal(
            k.fitness(q, T, W, layout="compiled"), k.fitness(q, T, W, layout="first")
        )


@pytest.mark.parametrize("b", BATCHES)
def test_the_jacobian_has_the_numpy_kernels_bits(arm, b):
    q = _joints(arm, b, seed=2)
    M, J = arm._kernel.pose_jacobian(q)  # compiled
    Ms, Js = arm._kernel.pose_jacobian_soa(np.ascontiguousarray(q.T))  # numpy, batch last
    np.testing.assert_array_equal(M, Ms.transpose(2, 1, 0))
    np.testing.assert_array_equal(J, Js.transpose(2, 0, 1))
    np.testing.assert_array_equal(arm.jacobian(q), J)


def test_a_row_is_the_same_in_any_batch(arm):
    q = _joints(arm, 1000, seed=3)
    whole = arm.fk(q)
    for i in (0, 1, 500, 999):
        np.testing.assert_array_equal(arm.fk(q[i]), whole[i])
        np.testing.assert_array_equal(arm.fk(q[i : i + 3])[0], whole[i])


def test_cpu_tensors_run_compiled_with_the_same_bits_and_stay_tensors(arm):
    q = _joints(arm, 7, seed=4)
    qt = torch.from_numpy(q)
    out = arm.fk(qt)
    assert isinstance(out, torch.Tensor) and out.dtype == torch.float64
    np.testing.assert_array_equal(out.numpy(), arm.fk(q))
    np.testing.assert_array_equal(arm.jacobian(qt).numpy(), arm.jacobian(q))


def test_one_compiled_specialisation_whatever_the_input():
    arm = all_arms()[0]
    for q in (
        _joints(arm, 5),
        _joints(arm, 5)[:, ::-1].copy()[:, ::-1],  # a non-contiguous view
        _joints(arm, 5).astype(np.float32),
        torch.from_numpy(_joints(arm, 2)),
        _joints(arm, 1)[0],
    ):
        arm.fk(q)
        arm.jacobian(q)
        arm.pose_l1(q, np.eye(4)[:3], np.ones((3, 4)))
    for kernel in (ck.pose_rows, ck.pose_jacobian_rows, ck.l1_rows):
        assert len(kernel.signatures) == 1, kernel.signatures


def test_a_kernel_without_a_cache_location_compiles_in_memory_with_a_warning(monkeypatch):
    monkeypatch.setattr(jt, "_warned", [False])
    namespace: dict = {}
    exec("def double(x):\n    return 2 * x\n", namespace)  # no file: numba cannot cache it
    with pytest.warns(RuntimeWarning, match="cannot use numba's cache"):
        kernel = jt.jit(nogil=True)(namespace["double"])
    assert kernel(21) == 42
    jt._KERNELS.remove(kernel)


def test_a_failing_cache_turns_caching_off_and_the_call_is_made_again(monkeypatch):
    monkeypatch.setattr(jt, "_warned", [False])
    turned_off = []
    monkeypatch.setattr(jt, "uncached", lambda reason: turned_off.append(str(reason)))
    calls = []

    def kernel(x):
        calls.append(x)
        if len(calls) == 1:
            raise OSError(28, "No space left on device")
        return x + 1

    assert jt.call(kernel, 1) == 2
    assert calls == [1, 1] and turned_off == ["[Errno 28] No space left on device"]


def test_uncached_kernels_still_give_the_same_bits(monkeypatch):
    arm = all_arms()[0]
    q = _joints(arm, 7, seed=5)
    before = arm.fk(q)
    monkeypatch.setattr(jt, "_warned", [False])
    for kernel in jt._KERNELS:  # given back after the test: the other tests keep the cache
        monkeypatch.setattr(kernel, "_cache", kernel._cache)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        jt.uncached("a damaged index")
    assert [str(w.message).split(";")[0] for w in caught] == [
        "fofly's compiled kernels cannot use numba's cache (a damaged index)"
    ]
    np.testing.assert_array_equal(arm.fk(q), before)


@pytest.mark.slow
def test_a_damaged_cache_index_compiles_in_memory_and_gives_the_same_poses(tmp_path):
    """A cut-off write of numba's cache index: the next process warns once and computes the
    same poses (the cache lives in a folder of the test's own, NUMBA_CACHE_DIR).  The
    children call the FK kernel as ``Robot.fk`` does, on the YuMi's factors saved here, so
    that neither imports torch to build the arm."""
    from fofly import robots

    arm = robots.make("yumi-left")
    kernel = arm._kernel
    q = np.full((1, arm.dof), 0.3)
    np.savez(tmp_path / "arm.npz", bases=kernel._cargs[0], prism=kernel._cprism, q=q)
    script = (
        "import sys, warnings; warnings.simplefilter('always')\n"
        "import numpy as np\n"
        "from fofly._jit import call\n"
        "from fofly.robots import compiled\n"
        "a = np.load(sys.argv[1]); out = np.empty((1, 4, 4))\n"
        "call(compiled.pose_rows, a['bases'], a['prism'], a['q'], out)\n"
        "print(repr(out[0].tolist()))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run() -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-c", script, str(tmp_path / "arm.npz")],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )

    first = run()
    assert first.returncode == 0 and "cache" not in first.stderr, first.stderr
    assert ast.literal_eval(first.stdout) == arm.fk(q)[0].tolist()  # the bits of Robot.fk
    indexes = list((tmp_path / "cache").rglob("*.nbi"))
    assert indexes
    for path in indexes:
        path.write_bytes(path.read_bytes()[:20])
    second = run()
    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout
    assert second.stderr.count("cannot use numba's cache (pickle data was truncated)") == 1
