"""The fast forward-kinematics kernel, compiled from the chain model.

The kernel is built from the same chain model (:class:`fofly.robots.chain.ChainSpec`) as the
robot's float64 pytorch-kinematics chain, and holds the same numbers bit for bit (the joint
origins, and the unit axes as :meth:`~fofly.robots.chain.JointSpec.unit_axis` computes them);
its poses are tested against ``chain.forward_kinematics`` to 1e-12.  torch is imported only
for torch input, so numpy work never loads it.  It computes the product differently:

* the chain is ``M = C_0 J_1(q_1) C_1 J_2(q_2) ... J_n(q_n) C_n`` with constant ``C_i`` (the
  static transforms between movable joints, fixed joints folded in);
* a joint's motion is linear in ``(1, cos q, sin q)`` for a revolute joint about the unit axis
  ``k`` (Rodrigues: ``R = I + sin q [k]x + (1 - cos q) [k]x^2``) and in ``(1, q)`` for a
  prismatic one, so every factor ``K_i = J_i(q_i) C_i`` (``C_0`` folded into ``K_1``) is
  ``P_i0 + u_i P_i1 + v_i P_i2`` with constant ``P``: one small matrix product for all
  joints and candidates at once;
* the factors are built and multiplied **elementwise**, in one fixed order per entry (``((m0
  k0 + m1 k1) + m2 k2) + m3``), never through a BLAS product over the batch: a BLAS kernel's
  blocking (and its use of FMA at the edges) depends on the batch size, so a row's last bits
  would depend on what else shares its call.  Every row's bits are the same in any batch, of
  any size, in numpy or torch (tests/robots/test_fk.py).

Two memory layouts:

* batch-last "structure of arrays" (every matrix entry a contiguous vector over the batch),
  elementwise as above, in numpy for CPU input (numpy or torch tensors; the work runs in
  numpy: less per-operation overhead than torch, single-threaded, so it does not stall when
  the CPU cores are shared) and in torch for the Jacobian of torch input; chunks of ``CHUNK``
  rows keep the working set in cache (``layout="first"``, its historical name);
* batch-last 3x4 factors multiplied as a balanced tree in torch (``ceil(log2 n)`` batched
  products: fewer operations, which is what costs on a GPU): CUDA input (``layout="last"``).

The same elementwise products give the geometric Jacobian (:meth:`ChainKernel.pose_jacobian`):
the frame of joint ``i`` is ``C_0`` or ``K_1 ... K_{i-1}``, read off the chain on the way.

numpy input in, numpy out; torch in, torch out on the input's device, whichever layout runs.
Both layouts are tested against pytorch-kinematics to 1e-12 (``layout=`` forces one).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .._arrays import is_torch
from .._jit import call
from .chain import ChainSpec, check_chain_length

__all__ = ["CHUNK", "LAYOUTS", "ChainKernel", "compiled_kernels"]

#: Candidates per chunk of the elementwise numpy layout (keeps the working set in cache).
CHUNK = 2048

#: the kernels :meth:`ChainKernel.pose34` can run: ``"compiled"`` (numba, one row after
#: another), ``"first"`` (numpy, elementwise over the batch) and ``"last"`` (torch, a
#: balanced tree of batched products, for CUDA)
LAYOUTS = ("compiled", "first", "last")


@functools.cache
def compiled_kernels() -> Any:
    """:mod:`fofly.robots.compiled` when numba imports, else ``None`` (asked once)."""
    from .._optional import importable

    if not importable("numba"):
        return None
    from . import compiled

    return compiled


def _skew(k: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])


def _motion_basis(kind: str, axis: np.ndarray) -> np.ndarray:
    """(3, 4, 4): the joint motion is ``G0 + u G1 + v G2``."""
    G = np.zeros((3, 4, 4))
    if kind == "revolute":  # u = cos q, v = sin q
        S = _skew(axis)
        S2 = S @ S
        G[0] = np.eye(4)
        G[0, :3, :3] += S2
        G[1, :3, :3] = -S2
        G[2, :3, :3] = S
    else:  # prismatic: u = q, v = 0
        G[0] = np.eye(4)
        G[1, :3, 3] = axis
    return G


def _torch() -> Any:
    import torch

    return torch


class ChainKernel:
    """Pose of the end frame of a serial chain for a batch of joint vectors."""

    def __init__(self, spec: ChainSpec) -> None:
        check_chain_length(len(spec.joints))
        consts, kinds, axes = [], [], []
        cur = np.eye(4)
        for j in spec.joints:
            # the chain's frame: its link's offset (none: the identity) @ the joint's origin;
            # the identity is multiplied, not skipped, so the operations (signed zeros
            # included) are those of reading the chain (tests/robots/test_fk.py)
            cur = cur @ np.eye(4) @ j.origin()
            if j.movable:
                consts.append(cur)
                kinds.append("prismatic" if j.type == "prismatic" else "revolute")
                axes.append(j.unit_axis())
                cur = np.eye(4)
        consts.append(cur)
        n = len(kinds)
        if n == 0:
            raise ValueError("the chain has no movable joint")
        P = np.empty((n, 3, 4, 4))
        for i in range(n):
            left = consts[0] if i == 0 else np.eye(4)
            G = _motion_basis(kinds[i], axes[i])
            P[i] = left @ G @ consts[i + 1]
        self.dof = n
        self._prismatic = np.array([k == "prismatic" for k in kinds])
        self._any_prismatic = bool(self._prismatic.any())
        # elementwise layout: (3, n, 3, 4, 1) bases [basis, joint, row, col, batch]
        self._pe = np.ascontiguousarray(P[:, :, :3].transpose(1, 0, 2, 3)[..., None])
        self._c0 = np.ascontiguousarray(consts[0][:3].T[..., None])  # (4 cols, 3 rows, 1)
        self._axes = np.array(axes, dtype=np.float64).reshape(n, 3)[:, :, None, None]
        self._torch: dict[Any, tuple[Any, ...]] = {}
        self.factors = _factors(P[:, :, :3], consts[0][:3], self._axes[:, :, 0, 0], self._prismatic)
        # the compiled kernels' arguments: writable C-contiguous copies (one numba signature)
        fa = self.factors
        self._cargs = tuple(np.array(a, order="C") for a in (fa.bases, fa.base, fa.axes))
        self._cprism = np.array(fa.prismatic, dtype=np.bool_, order="C")

    # -- the elementwise chain (structure of arrays, batch last) -----------------------------
    def _consts(self, xp: Any, like: Any) -> tuple[Any, Any, Any]:
        """The elementwise bases, ``C_0`` and the joint axes in ``like``'s library/device."""
        if xp is np:
            return self._pe, self._c0, self._axes
        return self._constants(like.device)

    def chain(self, qT: Any, *, frames: bool = False) -> tuple[Any, Any]:
        """End pose of ``qT`` (n, B), numpy or torch, as columns ``(4, 3, B)``.

        ``M[j, r, b]`` is entry ``(r, j)`` of row ``b``'s pose.  With ``frames``, also the
        frame of each joint, ``(n, 4, 3, B)``; else ``None``.  Elementwise, fixed order.
        """
        if isinstance(qT, np.ndarray):
            return self._chain_np(qT, frames)
        xp = _torch()
        P, C0, _ = self._consts(xp, qT)
        u, v = xp.cos(qT), xp.sin(qT)
        if self._any_prismatic:
            mask = xp.as_tensor(self._prismatic[:, None], device=qT.device)
            u = xp.where(mask, qT, u)
            v = xp.where(mask, xp.zeros_like(v), v)
        K = P[0] + u[:, None, None, :] * P[1]  # (n, 3 rows, 4 cols, B)
        K += v[:, None, None, :] * P[2]
        M = K[0].swapaxes(0, 1)  # columns of K_1
        partial = []
        for i in range(1, self.dof):
            if frames:
                partial.append(M)
            Ki = K[i]
            out = M[0][None] * Ki[0][:, None] + M[1][None] * Ki[1][:, None]
            out += M[2][None] * Ki[2][:, None]
            out[3] += M[3]
            M = out
        if not frames:
            return M, None
        first = xp.broadcast_to(C0, (4, 3, qT.shape[1]))
        return M, xp.stack([first, *partial], 0)

    def _chain_np(self, qT: np.ndarray, frames: bool) -> tuple[Any, Any]:
        """:meth:`chain` in numpy with preallocated buffers: the same operations, same order."""
        n, b = qT.shape
        P = self._pe
        u, v = np.cos(qT), np.sin(qT)
        if self._any_prismatic:
            mask = self._prismatic[:, None]
            u = np.where(mask, qT, u)
            v = np.where(mask, 0.0, v)
        K = np.multiply(u[:, None, None, :], P[1])  # (n, 3 rows, 4 cols, B)
        K += P[0]
        tmp = np.multiply(v[:, None, None, :], P[2])
        K += tmp
        F = np.empty((n, 4, 3, b))  # F[i]: the frame of joint i; the end pose after
        F[0] = self._c0
        end = np.empty((4, 3, b))
        (F[1] if n > 1 else end)[...] = K[0].swapaxes(0, 1)
        t = np.empty((4, 3, b))
        for i in range(1, n):
            M = F[i]
            out = F[i + 1] if i + 1 < n else end
            Ki = K[i]
            np.multiply(M[0][None], Ki[0][:, None], out=out)
            np.multiply(M[1][None], Ki[1][:, None], out=t)
            out += t
            np.multiply(M[2][None], Ki[2][:, None], out=t)
            out += t
            out[3] += M[3]
        return end, (F if frames else None)

    def pose_jacobian_soa(self, qT: Any) -> tuple[Any, Any]:
        """End pose columns ``(4, 3, B)`` and geometric Jacobian ``(6, n, B)`` of ``qT``.

        Column ``i`` of the Jacobian is ``(z_i x (p - o_i), z_i)`` for a revolute joint and
        ``(z_i, 0)`` for a prismatic one, ``z_i`` / ``o_i`` the joint's axis and origin in
        the root frame (from the joint's frame), ``p`` the end point.
        """
        xp = np if isinstance(qT, np.ndarray) else _torch()
        _, _, k = self._consts(xp, qT)
        M, F = self.chain(qT, frames=True)
        z = F[:, 0] * k[:, 0] + F[:, 1] * k[:, 1]
        z += F[:, 2] * k[:, 2]  # (n, 3, B)
        d = M[3][None] - F[:, 3]  # joint origin -> end point
        zx, zy, zz = z[:, 0], z[:, 1], z[:, 2]
        dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
        lin = [zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx]
        ang = [zx, zy, zz]
        if self._any_prismatic:
            mask: Any = self._prismatic[:, None]
            if xp is not np:
                mask = xp.as_tensor(mask, device=qT.device)
            zero = xp.zeros_like(zx)
            lin = [xp.where(mask, a, b) for a, b in zip(ang, lin, strict=True)]
            ang = [xp.where(mask, zero, a) for a in ang]
        return M, xp.stack(lin + ang, 0)

    def pose_jacobian(self, q: Any) -> tuple[Any, Any]:
        """End pose ``(B, 3, 4)`` and Jacobian ``(B, 6, n)`` of ``q`` ``(B, n)``, numpy or torch."""
        if isinstance(q, np.ndarray) and compiled_kernels() is not None:
            ck = compiled_kernels()
            b = q.shape[0]
            M, J = np.empty((b, 3, 4)), np.empty((b, 6, self.dof))
            call(ck.pose_jacobian_rows, *self._cargs, self._cprism, _kernel_array(q), M, J)
            return M, J
        if isinstance(q, np.ndarray):
            b = q.shape[0]
            M, J = np.empty((b, 3, 4)), np.empty((b, 6, self.dof))
            for i in range(0, max(b, 1), CHUNK):
                Mc, Jc = self.pose_jacobian_soa(np.ascontiguousarray(q[i : i + CHUNK].T))
                M[i : i + CHUNK] = Mc.transpose(2, 1, 0)
                J[i : i + CHUNK] = Jc.transpose(2, 0, 1)
            return M, J
        M, J = self.pose_jacobian_soa(q.T.contiguous())
        return M.permute(2, 1, 0), J.permute(2, 0, 1)

    def _first_np(self, q: np.ndarray) -> np.ndarray:
        """Elementwise numpy layout: (B, n) -> (B, 3, 4), in chunks of CHUNK rows."""
        b = q.shape[0]
        out = np.empty((b, 3, 4))
        for i in range(0, b, CHUNK):
            M = self.chain(np.ascontiguousarray(q[i : i + CHUNK].T))[0]
            out[i : i + CHUNK] = M.transpose(2, 1, 0)
        return out

    def _constants(self, device: Any) -> tuple[Any, ...]:
        """The elementwise bases, ``C_0`` and axes as tensors on ``device``."""
        torch = _torch()
        key = torch.device(device)
        if key not in self._torch:
            self._torch[key] = tuple(
                torch.as_tensor(a, dtype=torch.float64, device=key)
                for a in (self._pe, self._c0, self._axes)
            )
        return self._torch[key]

    # -- public ----------------------------------------------------------------------------
    def pose34(self, q: Any, *, layout: str | None = None) -> Any:
        """Top 3 rows of the end pose, shape ``q.shape[:-1] + (3, 4)``, same library as ``q``.

        ``q`` is float64 (numpy or torch); ``layout`` forces ``"first"`` or ``"last"``.
        """
        lead, flat, is_t, layout = self._prepare(q, layout)
        if layout == "compiled":
            out = self._compiled_pose(flat, is_t, rows=3)
        elif layout == "first":
            qn = flat.detach().numpy() if is_t else flat
            out = self._first_np(np.ascontiguousarray(qn))
            out = _torch().from_numpy(np.asarray(out)) if is_t else out
        elif layout == "last":
            qt = flat if is_t else _torch().from_numpy(np.array(flat, dtype=np.float64))
            out = self.chain(qt.T.contiguous())[0].permute(2, 1, 0)
            out = out if is_t else out.numpy()
        return out.reshape(*lead, 3, 4)

    def _prepare(self, q: Any, layout: str | None) -> tuple[tuple[int, ...], Any, bool, str]:
        """(leading shape, q as (B, dof), is torch, the layout to run), checked."""
        is_t = is_torch(q)
        cpu = not is_t or q.device.type == "cpu"
        if layout is None:
            layout = "last" if not cpu else "first" if compiled_kernels() is None else "compiled"
        elif layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS} or None, got {layout!r}")
        elif layout != "last" and not cpu:
            raise ValueError(f"the {layout!r} layout needs CPU input")
        elif layout == "compiled" and compiled_kernels() is None:
            raise ValueError("the 'compiled' layout needs numba: pip install 'fofly[fast]'")
        return tuple(q.shape[:-1]), q.reshape(-1, self.dof), is_t, layout

    def _rows(self, flat: Any, is_t: bool) -> np.ndarray:
        """``flat`` (B, dof) as a C-contiguous float64 numpy array (a view where it can)."""
        qn = flat.detach().numpy() if is_t else flat
        return _kernel_array(qn)

    def _compiled_pose(self, flat: Any, is_t: bool, rows: int) -> Any:
        """Poses of ``flat`` (B, dof) by the compiled kernel: (B, rows, 4), rows 3 or 4."""
        ck = compiled_kernels()
        out = np.empty((flat.shape[0], rows, 4))
        call(ck.pose_rows, self._cargs[0], self._cprism, self._rows(flat, is_t), out)
        return _torch().from_numpy(out) if is_t else out

    def l1_kernel(self, target34: np.ndarray, weights34: np.ndarray) -> tuple[Any, tuple] | None:
        """``(kernel, args)`` of :meth:`fitness` for one target as a compiled kernel
        (``compiled.l1_fitness``: the bits of the "compiled" layout), or ``None`` without
        numba."""
        ck = compiled_kernels()
        if ck is None:
            return None
        T = _kernel_array(np.asarray(target34, dtype=np.float64).reshape(1, 3, 4))
        W = _kernel_array(np.asarray(weights34, dtype=np.float64))
        return ck.l1_fitness, (self._cargs[0], self._cprism, T, W)

    def fitness(
        self, q: Any, target34: np.ndarray, weights34: np.ndarray, *, layout: str | None = None
    ) -> Any:
        """``sum(weights * |target - pose|)`` over the 12 entries (eqs. 22-24).

        ``target34`` (numpy, shape ``(..., 3, 4)``) broadcasts against ``q.shape[:-1] + (3,
        4)``; ``weights34`` is one (3, 4) numpy array; ``layout`` forces one as in
        :meth:`pose34`.
        """
        lead, flat, is_t, layout = self._prepare(q, layout)
        if layout == "compiled":
            ck = compiled_kernels()
            T = np.asarray(target34, dtype=np.float64)
            if T.size == 12:
                T = _kernel_array(T.reshape(1, 3, 4))
            else:
                T = _kernel_array(np.broadcast_to(T, (*lead, 3, 4)).reshape(-1, 3, 4))
            W = _kernel_array(weights34)
            F = np.empty(flat.shape[0])
            call(ck.l1_rows, self._cargs[0], self._cprism, self._rows(flat, is_t), T, W, F)
            F = F.reshape(lead)
            return _torch().from_numpy(F) if is_t else F
        if layout == "first":
            qn = flat.detach().numpy() if is_t else flat
            M = self._first_np(np.ascontiguousarray(qn)).reshape(*lead, 3, 4)
            D = np.abs(M - target34) * weights34
            return _torch().from_numpy(np.asarray(_sum12(D))) if is_t else _sum12(D)
        torch = _torch()
        qt = flat if is_t else torch.from_numpy(np.array(flat, dtype=np.float64))
        M = self.chain(qt.T.contiguous())[0].permute(2, 1, 0).reshape(*lead, 3, 4)
        tt = torch.tensor(target34, dtype=torch.float64, device=qt.device)
        ww = torch.tensor(weights34, dtype=torch.float64, device=qt.device)
        F = _sum12((M - tt).abs_() * ww)
        return F if is_t else F.numpy()

    def matrices(self, q: Any) -> Any:
        """Full 4x4 end poses, shape ``q.shape[:-1] + (4, 4)``."""
        ck = compiled_kernels()
        if ck is not None and type(q) is np.ndarray:  # the common case, straight to the kernel
            out = np.empty((*q.shape[:-1], 4, 4))
            rows = _kernel_array(q.reshape(-1, self.dof))
            call(ck.pose_rows, self._cargs[0], self._cprism, rows, out.reshape(-1, 4, 4))
            return out
        lead, flat, is_t, layout = self._prepare(q, None)
        if layout == "compiled":
            return self._compiled_pose(flat, is_t, rows=4).reshape(*lead, 4, 4)
        M = self.pose34(q)
        if is_torch(M):
            torch = _torch()
            bottom = torch.zeros((*M.shape[:-2], 1, 4), dtype=M.dtype, device=M.device)
            bottom[..., 0, 3] = 1.0
            return torch.cat([M, bottom], -2)
        last = np.zeros((*M.shape[:-2], 1, 4))
        last[..., 0, 3] = 1.0
        return np.concatenate([M, last], -2)


def _kernel_array(a: Any) -> np.ndarray:
    """``a`` as the compiled kernels take every array: float64, C-contiguous and writable
    (numba compiles one specialisation per layout and flag set; a copy only if needed)."""
    return np.require(a, dtype=np.float64, requirements=["C", "W"])


def _factors(P: np.ndarray, c0: np.ndarray, axes: np.ndarray, prismatic: np.ndarray) -> Any:
    """The public, read-only :class:`~fofly.robots.factors.ChainFactors` of the kernel."""
    from .factors import ChainFactors

    arrays = [
        np.array(a, dtype=d)
        for a, d in ((P, np.float64), (c0, np.float64), (axes, np.float64), (prismatic, bool))
    ]
    for a in arrays:
        a.flags.writeable = False
    return ChainFactors(*arrays)


def _sum12(D: Any) -> Any:
    """Sum of the 12 entries of ``D`` (..., 3, 4), one entry after the other in a fixed order
    (a library reduction may group a row's terms differently for different batch shapes)."""
    F = D[..., 0, 0] + D[..., 0, 1]
    for r in range(3):
        for c in range(4):
            if r or c > 1:
                F = F + D[..., r, c]
    return F
