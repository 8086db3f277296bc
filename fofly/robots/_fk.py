"""The fast forward-kinematics kernel, compiled from a pytorch-kinematics serial chain.

pytorch-kinematics stays the source of the model: the kernel reads the chain's float64 static
transforms (link offset @ joint origin of every frame) and joint axes, and is tested against
``chain.forward_kinematics`` to 1e-12.  It computes the same product differently:

* the chain is ``M = C_0 J_1(q_1) C_1 J_2(q_2) ... J_n(q_n) C_n`` with constant ``C_i`` (the
  static transforms between movable joints, fixed joints folded in);
* a joint's motion is linear in ``(1, cos q, sin q)`` for a revolute joint about the unit axis
  ``k`` (Rodrigues: ``R = I + sin q [k]x + (1 - cos q) [k]x^2``) and in ``(1, q)`` for a
  prismatic one, so every factor ``K_i = J_i(q_i) C_i`` (``C_0`` folded into ``K_1``) is
  ``P_i0 + u_i P_i1 + v_i P_i2`` with constant ``P``: one small matrix product for all
  joints and candidates at once;
* the ``n`` factors are multiplied left to right in numpy (``n - 1`` stacked 4x4
  ``matmul``, the last one on the top 3 rows only) and as a balanced tree in torch
  (``ceil(log2 n)`` batched products: fewer operations, which is what costs on a GPU).

Two memory layouts of that one algorithm:

* batch-first with 4x4 factors, in numpy, in chunks of ``CHUNK`` candidates (small stacks of
  ``matmul``; the chunk keeps the working set in cache): every CPU input, numpy or torch.
  numpy has less per-operation overhead than torch (batch-1 latency) and is single-threaded,
  so it does not stall when the CPU cores are shared (torch's OpenMP threads do: on a busy
  2-core machine a 100k-element torch op can take milliseconds);
* batch-last with 3x4 affine factors, in torch (long contiguous rows): CUDA input.

numpy input in, numpy out; torch in, torch out on the input's device, whichever layout runs.
Both layouts are tested against pytorch-kinematics to 1e-12 (``layout=`` forces one).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

__all__ = ["CHUNK", "ChainKernel"]

#: Candidates per chunk of the batch-first numpy layout (benchmarks/bench_ik.py: 512 is about
#: twice as fast as one 10,000-candidate block on this 2-core machine).
CHUNK = 512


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


def _frame_matrix(transform: Any) -> np.ndarray:
    if transform is None:
        return np.eye(4)
    m = transform.get_matrix()
    if m.dtype != torch.float64:
        raise TypeError(f"chain transforms must be float64, got {m.dtype}")
    return m.detach().cpu().numpy().reshape(-1, 4, 4)[0].astype(np.float64)


class ChainKernel:
    """Pose of the end frame of a serial chain for a batch of joint vectors."""

    def __init__(self, chain: Any) -> None:
        frames = [chain.find_frame(n) for n in chain.get_frame_names(exclude_fixed=False)]
        consts, kinds, axes = [], [], []
        cur = np.eye(4)
        for fr in frames:
            cur = cur @ _frame_matrix(fr.link.offset) @ _frame_matrix(fr.joint.offset)
            if fr.joint.joint_type != "fixed":
                consts.append(cur)
                kinds.append(fr.joint.joint_type)
                axes.append(fr.joint.axis.detach().cpu().numpy().astype(np.float64))
                cur = np.eye(4)
        consts.append(cur)
        n = len(kinds)
        if n == 0:
            raise ValueError("the chain has no movable joint")
        if n != len(chain.get_joint_parameter_names()):
            raise ValueError("the chain's joints and its serial frames disagree")
        P = np.empty((n, 3, 4, 4))
        for i in range(n):
            left = consts[0] if i == 0 else np.eye(4)
            G = _motion_basis(kinds[i], axes[i])
            P[i] = left @ G @ consts[i + 1]
        self.dof = n
        self._prismatic = np.array([k == "prismatic" for k in kinds])
        self._any_prismatic = bool(self._prismatic.any())
        self._pf = P.reshape(n, 3, 16).copy()  # batch-first: K = w (n,B,3) @ pf (n,3,16)
        self._pb = np.ascontiguousarray(P[:, :, :3].reshape(n, 3, 12).transpose(0, 2, 1))
        self._torch: dict[Any, tuple[Any, Any]] = {}

    # -- the two layouts -----------------------------------------------------------------
    def _coefficients(self, qt: Any) -> Any:
        """(n, 3, B) torch coefficients ``(1, u, v)`` of each joint's motion basis."""
        u, v = torch.cos(qt), torch.sin(qt)
        if self._any_prismatic:
            mask = torch.as_tensor(self._prismatic.reshape(-1, 1), device=qt.device)
            u = torch.where(mask, qt, u)
            v = torch.where(mask, torch.zeros_like(v), v)
        return torch.stack([torch.ones_like(u), u, v], 1)

    def _first_np(self, q: np.ndarray) -> np.ndarray:
        """Batch-first numpy layout: (B, n) -> (B, 3, 4), in chunks of CHUNK rows."""
        b = q.shape[0]
        if b <= CHUNK:
            return self._first_block(q)
        out = np.empty((b, 3, 4))
        for i in range(0, b, CHUNK):
            out[i : i + CHUNK] = self._first_block(q[i : i + CHUNK])
        return out

    def _first_block(self, q: np.ndarray) -> np.ndarray:
        qt = q.T
        n, b = qt.shape
        w = np.empty((n, b, 3))
        w[..., 0] = 1.0
        np.cos(qt, out=w[..., 1])
        np.sin(qt, out=w[..., 2])
        if self._any_prismatic:
            w[self._prismatic, :, 1] = qt[self._prismatic]
            w[self._prismatic, :, 2] = 0.0
        K = (w @ self._pf).reshape(n, b, 4, 4)
        if n == 1:
            return K[0, :, :3]
        M = K[0]
        for i in range(1, n - 1):
            M = M @ K[i]
        return M[:, :3] @ K[n - 1]

    def _last_torch(self, q: Any) -> Any:
        """Batch-last torch layout: (B, n) -> (3, 4, B)."""
        pb = self._constants(q.device)
        qt = q.T
        K = (pb @ self._coefficients(qt)).reshape(self.dof, 3, 4, q.shape[0])
        while K.shape[0] > 1:
            m, h = K.shape[0], K.shape[0] // 2
            A, B = K[0 : 2 * h : 2], K[1 : 2 * h : 2]
            prod = (A[:, :, :3, None, :] * B[:, None, :, :, :]).sum(2)
            prod[:, :, 3] += A[:, :, 3]
            K = prod if m % 2 == 0 else torch.cat([prod, K[m - 1 :]], 0)
        return K[0]

    def _constants(self, device: Any) -> Any:
        key = torch.device(device)
        if key not in self._torch:
            self._torch[key] = torch.as_tensor(self._pb, dtype=torch.float64, device=key)
        return self._torch[key]

    # -- public ----------------------------------------------------------------------------
    def pose34(self, q: Any, *, layout: str | None = None) -> Any:
        """Top 3 rows of the end pose, shape ``q.shape[:-1] + (3, 4)``, same library as ``q``.

        ``q`` is float64 (numpy or torch); ``layout`` forces ``"first"`` or ``"last"``.
        """
        lead, flat, is_t, layout = self._prepare(q, layout)
        if layout == "first":
            qn = flat.detach().numpy() if is_t else flat
            out = self._first_np(np.ascontiguousarray(qn))
            out = torch.from_numpy(np.asarray(out)) if is_t else out
        elif layout == "last":
            qt = flat if is_t else torch.from_numpy(np.array(flat, dtype=np.float64))
            out = self._last_torch(qt).permute(2, 0, 1)
            out = out if is_t else out.numpy()
        return out.reshape(*lead, 3, 4)

    def _prepare(self, q: Any, layout: str | None) -> tuple[tuple[int, ...], Any, bool, str]:
        """(leading shape, q as (B, dof), is torch, the layout to run), checked."""
        is_t = isinstance(q, torch.Tensor)
        cpu = not is_t or q.device.type == "cpu"
        if layout is None:
            layout = "first" if cpu else "last"
        if layout not in ("first", "last"):
            raise ValueError(f"layout must be 'first', 'last' or None, got {layout!r}")
        if layout == "first" and not cpu:
            raise ValueError("the batch-first numpy layout needs CPU input")
        return tuple(q.shape[:-1]), q.reshape(-1, self.dof), is_t, layout

    def fitness(
        self, q: Any, target34: np.ndarray, weights34: np.ndarray, *, layout: str | None = None
    ) -> Any:
        """``sum(weights * |target - pose|)`` over the 12 entries (eqs. 22-24).

        ``target34`` (numpy, shape ``(..., 3, 4)``) broadcasts against ``q.shape[:-1] + (3,
        4)``; ``weights34`` is one (3, 4) numpy array; ``layout`` forces one as in
        :meth:`pose34`.
        """
        lead, flat, is_t, layout = self._prepare(q, layout)
        if layout == "first":
            qn = flat.detach().numpy() if is_t else flat
            M = self._first_np(np.ascontiguousarray(qn)).reshape(*lead, 3, 4)
            D = np.abs(M - target34)
            # einsum, unlike a BLAS matmul, sums each row alike whatever the batch shape
            F = np.einsum("...k,k->...", D.reshape(*D.shape[:-2], 12), weights34.reshape(12))
            return torch.from_numpy(np.asarray(F)) if is_t else F
        qt = flat if is_t else torch.from_numpy(np.array(flat, dtype=np.float64))
        M = self._last_torch(qt).reshape(3, 4, *lead)  # batch-last: no transpose copies
        tt = torch.tensor(target34, dtype=torch.float64, device=qt.device)
        ww = torch.tensor(weights34, dtype=torch.float64, device=qt.device)
        tt, ww = _batch_last(tt, len(lead)), _batch_last(ww, len(lead))
        F = ((M - tt).abs_() * ww).sum((0, 1))
        return F if is_t else F.numpy()

    def matrices(self, q: Any) -> Any:
        """Full 4x4 end poses, shape ``q.shape[:-1] + (4, 4)``."""
        M = self.pose34(q)
        if isinstance(M, torch.Tensor):
            last = torch.zeros((*M.shape[:-2], 1, 4), dtype=M.dtype, device=M.device)
            last[..., 0, 3] = 1.0
            return torch.cat([M, last], -2)
        last = np.zeros((*M.shape[:-2], 1, 4))
        last[..., 0, 3] = 1.0
        return np.concatenate([M, last], -2)


def _batch_last(t: Any, nlead: int) -> Any:
    """(..., 3, 4) broadcastable against (*lead, 3, 4) -> (3, 4, ...) against (3, 4, *lead)."""
    extra = nlead - (t.ndim - 2)
    t = t.reshape((1,) * max(extra, 0) + tuple(t.shape))
    return t.permute(t.ndim - 2, t.ndim - 1, *range(t.ndim - 2))
