"""The robot model: a serial chain with joint limits, its fast FK and its pytorch-kinematics chain.

Build one from a URDF (:func:`from_urdf`: text or a file path, plus the end link) or from a
standard DH table (:func:`from_dh`, eq. 1 of the paper).  Every road builds the chain model
(:class:`fofly.robots.chain.ChainSpec`: the URDF reader :mod:`fofly.robots.urdf`, the tables of
:mod:`fofly.robots.dh` and :mod:`fofly.robots.mdh`); the robot builds its compiled kernel and,
on first use of :attr:`Robot.chain`, its float64 pytorch-kinematics chain from the model
(:mod:`fofly.robots.pk`; torch is imported then, not before); :meth:`Robot.to_urdf` writes
the model as URDF text for viewing elsewhere.  :meth:`Robot.with_tool` and
:meth:`Robot.with_base` add a tool frame after the end link and a base frame before the root.

``Robot.fk(q)`` is the fast batched forward kinematics (:mod:`fofly.robots._fk`), tested
against ``Robot.chain.forward_kinematics`` (pytorch-kinematics, the reference) to 1e-12.
"""

from __future__ import annotations

import functools
import math
import os
from typing import Any

import numpy as np

from .._arrays import is_torch
from ..errors import ArgumentTypeError, ArgumentValueError, check_choice
from ._fk import ChainKernel
from .chain import ChainSpec
from .dh import dh_spec
from .pk import build_chain
from .urdf import read_urdf, write_urdf

__all__ = ["LENGTH_UNITS", "Robot", "from_dh", "from_urdf", "rigid_errors"]

#: Length units a robot may declare, with their size in millimetres (the fitness of eq. 24
#: weighs the position error in mm).
LENGTH_UNITS = {"m": 1000.0, "cm": 10.0, "mm": 1.0}


def _unit(length_unit: str) -> float:
    return LENGTH_UNITS[check_choice("length_unit", length_unit, LENGTH_UNITS)]


class Robot:
    """A serial manipulator: joint names and limits, the pytorch-kinematics chain, fast FK.

    Build with :func:`from_urdf` or :func:`from_dh`.  Joint values are in radians (metres or
    the robot's length unit for prismatic joints); poses are 4x4 homogeneous transforms of
    the end link in the root link's frame, lengths in ``length_unit``.

    A continuous joint (unbounded revolute, :attr:`continuous`) has ``lower = -pi`` and
    ``upper = pi``: one turn, every angle modulo 2 pi; the IK solver never stops it there and
    wraps its solutions to ``(-pi, pi]``.
    """

    def __init__(self, spec: ChainSpec, *, name: str | None = None, length_unit: str = "m"):
        self._mm = _unit(length_unit)
        self.length_unit = length_unit
        self._spec = spec
        self.name = name or spec.robot
        movable = spec.movable
        self.joint_names: tuple[str, ...] = tuple(j.name for j in movable)
        cont = np.array([j.type == "continuous" for j in movable], dtype=bool)
        lower = np.array([-math.pi if c else j.lower for j, c in zip(movable, cont, strict=True)])
        upper = np.array([math.pi if c else j.upper for j, c in zip(movable, cont, strict=True)])
        lower.flags.writeable = upper.flags.writeable = cont.flags.writeable = False
        self.lower, self.upper = lower, upper
        self._continuous = cont
        self._kernel = ChainKernel(spec)

    @functools.cached_property
    def chain(self) -> Any:
        """The float64 pytorch-kinematics ``SerialChain`` of the model (the reference FK),
        built on first use: torch and pytorch-kinematics are imported then, not before."""
        chain = build_chain(self._spec)
        if list(self.joint_names) != list(chain.get_joint_parameter_names()):
            raise RuntimeError("pytorch-kinematics reordered the joints")  # never expected
        return chain

    # -- description -----------------------------------------------------------------------
    @property
    def dof(self) -> int:
        """Number of movable joints."""
        return len(self.joint_names)

    @property
    def prismatic(self) -> np.ndarray:
        """``(dof,)`` bool: which joints are prismatic (the others are revolute)."""
        return self._kernel._prismatic.copy()

    @property
    def continuous(self) -> np.ndarray:
        """``(dof,)`` bool: which joints are continuous (unbounded revolute; their ``lower``
        and ``upper`` are ``-pi`` and ``pi``, one turn)."""
        return self._continuous.copy()

    @property
    def spec(self) -> ChainSpec:
        """The chain model (:class:`fofly.robots.chain.ChainSpec`) the robot was built from."""
        return self._spec

    @property
    def factors(self) -> Any:
        """The chain's compiled factors (:class:`~fofly.robots.factors.ChainFactors`): the
        constants of :meth:`pose` and :meth:`jacobian`, for kernels of one's own."""
        return self._kernel.factors

    @property
    def end_link(self) -> str:
        return self._spec.end_link

    @property
    def root_link(self) -> str:
        return self._spec.root_link

    @property
    def mm_per_unit(self) -> float:
        """Millimetres per length unit (1000 for a URDF in metres, 1 for the YuMi table)."""
        return self._mm

    def to_urdf(self, *, length_scale: float = 1.0) -> str:
        """URDF text of the chain (kinematics only); ``length_scale=1e-3`` turns mm into m."""
        return write_urdf(
            self._spec,
            length_scale=length_scale,
            comment=f"fofly robot {self.name!r}: lengths in {self.length_unit} x "
            f"{float(length_scale)!r}, angles in radians",
        )

    def with_tool(self, T: Any, *, link: str = "tcp") -> Robot:
        """This robot with a tool frame: the end link becomes ``link``, at pose ``T`` (a rigid
        4x4, checked) in the old end link's frame, so ``fk`` gives ``FK(q) @ T``.

        The frame is a fixed joint of the chain, folded into the kinematics in float64 (the
        matrix is used as given) and written by :meth:`to_urdf`.
        """
        return Robot(self._spec.with_tool(_frame(T, "T"), _new_link(self, link)),
                     name=self.name, length_unit=self.length_unit)  # fmt: skip

    def with_base(self, T: Any, *, link: str = "world") -> Robot:
        """This robot in a base frame: the root link becomes ``link``, with the old root at
        pose ``T`` (a rigid 4x4, checked) in it, so ``fk`` gives ``T @ FK(q)``.

        Like :meth:`with_tool`, a fixed joint of the chain, exact in float64, kept by
        :meth:`to_urdf`.
        """
        return Robot(self._spec.with_base(_frame(T, "T"), _new_link(self, link)),
                     name=self.name, length_unit=self.length_unit)  # fmt: skip

    def __repr__(self) -> str:
        return (
            f"<Robot {self.name} dof={self.dof} {self.root_link}->{self.end_link} "
            f"({self.length_unit})>"
        )

    # -- kinematics ----------------------------------------------------------------------
    def _check_q(self, q: Any) -> Any:
        if type(q) is np.ndarray and q.dtype == np.float64 and q.ndim and q.shape[-1] == self.dof:
            return q  # the common case, without a copy or a conversion
        if is_torch(q):
            import torch

            q = q.detach().to(torch.float64)
        else:
            q = np.asarray(q, dtype=np.float64)
        if q.ndim == 0 or q.shape[-1] != self.dof:
            raise ArgumentValueError(
                f"q must have shape (..., {self.dof}) for {self.name}, got {tuple(q.shape)}"
            )
        return q

    def fk(self, q: Any) -> Any:
        """End poses for joint vectors ``q`` of shape ``(..., dof)``: shape ``(..., 4, 4)``.

        numpy (or array-like) in, numpy float64 out; torch in, torch float64 out on the
        same device.  Joint limits are not enforced here.  Same as :meth:`pose`.
        """
        return self._kernel.matrices(self._check_q(q))

    def pose(self, q: Any) -> Any:
        """The end pose ``FK(q)``, shape ``(..., 4, 4)`` float64 (eq. 2), numpy or torch."""
        return self._kernel.matrices(self._check_q(q))

    def jacobian(self, q: Any) -> Any:
        """The 6 x n geometric Jacobian of the end frame, shape ``(..., 6, dof)`` float64.

        Rows 0-2: the end point's linear velocity (robot's length unit per joint unit), rows
        3-5: the end frame's angular velocity (rad per joint unit), both in the root frame.
        Analytic, from the same compiled factors as :meth:`pose`; numpy in, numpy out; torch
        in, torch out on the same device.
        """
        q = self._check_q(q)
        lead = tuple(q.shape[:-1])
        if isinstance(q, np.ndarray):
            J = self._kernel.pose_jacobian(np.ascontiguousarray(q.reshape(-1, self.dof)))[1]
        else:
            J = self._kernel.pose_jacobian(q.reshape(-1, self.dof))[1]
        return J.reshape(*lead, 6, self.dof)

    def pose_and_jacobian(self, q: Any, *, batch_last: bool = False) -> tuple[Any, Any]:
        """:meth:`pose` and :meth:`jacobian` of ``q`` in one pass over the chain.

        ``batch_last=False``: ``q`` ``(..., dof)`` -> ``(..., 4, 4)`` and ``(..., 6, dof)``.
        ``batch_last=True`` (the layout the IK solver iterates in): ``q`` ``(dof, B)`` ->
        the pose's columns ``(4, 3, B)`` (``P[j, r, b]`` is entry ``(r, j)`` of row ``b``'s
        pose) and the Jacobian ``(6, dof, B)``, computed without transposes.  Every row's
        bits are the same in any batch.
        """
        if batch_last:
            if isinstance(q, np.ndarray):
                if q.dtype != np.float64 or q.ndim != 2 or q.shape[0] != self.dof:
                    raise ArgumentValueError(
                        f"q must be float64 of shape ({self.dof}, B), got {q.shape}"
                    )
                return self._kernel.pose_jacobian_soa(np.ascontiguousarray(q))
            return self._kernel.pose_jacobian_soa(q.detach().to(dtype=_torch_f64()).contiguous())
        q = self._check_q(q)
        lead = tuple(q.shape[:-1])
        flat = q.reshape(-1, self.dof)
        M, J = self._kernel.pose_jacobian(
            np.ascontiguousarray(flat) if isinstance(q, np.ndarray) else flat
        )
        if isinstance(M, np.ndarray):
            last = np.zeros((M.shape[0], 1, 4))
            last[:, 0, 3] = 1.0
            M = np.concatenate([M, last], 1)
        else:
            import torch

            bottom = torch.zeros((M.shape[0], 1, 4), dtype=M.dtype, device=M.device)
            bottom[:, 0, 3] = 1.0
            M = torch.cat([M, bottom], 1)
        return M.reshape(*lead, 4, 4), J.reshape(*lead, 6, self.dof)

    def pose_error(self, q: Any, target: Any) -> tuple[Any, Any]:
        """(position error, orientation error) of ``FK(q)`` against ``target``.

        ``target`` is a rigid 4x4 transform (checked by :func:`fofly.robots.check_target`) or
        a stack broadcasting against ``q.shape[:-1]``.  Position: ``|p* - p|`` in the robot's
        length unit; orientation: the angle of ``R*^T R`` in rad, computed as
        ``2 asin(|R* - R|_F / sqrt(8))`` (accurate near 0).  Same library as ``q``.
        """
        from .targets import check_target

        T = check_target(target)
        M = self._kernel.pose34(self._check_q(q))
        return rigid_errors(M, T[..., :3, :])

    def pose_l1(self, q: Any, target34: Any, weights34: Any) -> Any:
        """``sum(weights34 * |target34 - FK(q)[:3]|)`` over the 12 entries (eqs. 22-24).

        ``target34`` (numpy, ``(..., 3, 4)``, the top rows of checked targets) broadcasts
        against ``q.shape[:-1] + (3, 4)``; ``weights34`` is one (3, 4) numpy array (eq. 24:
        1 on the rotation, ``lambda`` x mm per unit on the position).  The sum runs in a fixed
        order, so a row's value does not depend on its batch.  Same library as ``q``.
        """
        return self._kernel.fitness(
            self._check_q(q), np.asarray(target34, np.float64), np.asarray(weights34, np.float64)
        )

    def fk_reference(self, q: Any) -> Any:
        """The same poses from pytorch-kinematics' ``chain.forward_kinematics`` (torch out).

        Computed on ``q``'s device with a copy of the chain there (``self.chain`` itself never
        moves).
        """
        import torch

        q = self._check_q(q)
        qt = torch.as_tensor(q, dtype=torch.float64)
        lead = tuple(qt.shape[:-1])
        chain = self._chain_on(qt.device)
        m = chain.forward_kinematics(qt.reshape(-1, self.dof)).get_matrix()
        return m.reshape(*lead, 4, 4)

    def _chain_on(self, device: Any) -> Any:
        """``self.chain`` if it lives on ``device``, else a cached float64 copy built there."""
        import torch

        device = torch.device(device)
        if device == torch.device(self.chain.device):
            return self.chain
        cache = self.__dict__.setdefault("_chains", {})
        if device not in cache:
            cache[device] = build_chain(self._spec).to(device=device)
        return cache[device]

    def random_joints(self, rng: np.random.Generator, size: int | tuple[int, ...] = ()) -> Any:
        """Joint vectors uniform within the limits, from ``rng``; shape ``size + (dof,)``."""
        if not isinstance(rng, np.random.Generator):
            raise ArgumentTypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        shape = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        return self.lower + (self.upper - self.lower) * rng.random((*shape, self.dof))


def _frame(T: Any, name: str) -> np.ndarray:
    from .targets import check_target

    A = check_target(T, name=name)
    if A.ndim != 2:
        from ..errors import ArgumentValueError

        raise ArgumentValueError(f"{name} must be one 4x4 transform, got shape {A.shape}")
    return A


def _new_link(robot: Robot, link: Any) -> str:
    from ..errors import ArgumentTypeError, ArgumentValueError

    if not isinstance(link, str) or not link:
        raise ArgumentTypeError(f"link must be a non-empty link name, got {link!r}")
    if link in robot._spec.links:
        raise ArgumentValueError(
            f"link {link!r} is already in the chain of {robot.name}; name the new frame with link="
        )
    return link


def _framed(robot: Robot, tool: Any, base: Any) -> Robot:
    if tool is not None:
        robot = robot.with_tool(tool)
    if base is not None:
        robot = robot.with_base(base)
    return robot


def _torch_f64() -> Any:
    import torch

    return torch.float64


def rigid_errors(M: Any, T34: Any) -> tuple[Any, Any]:
    """(position error, orientation error) between poses ``M`` and ``T34`` (..., 3, 4).

    Position ``|p* - p|``; orientation ``2 asin(|R* - R|_F / sqrt(8))``, the angle of
    ``R*^T R``.  ``M`` numpy or torch (``T34`` numpy, moved to ``M``'s device).
    """
    if isinstance(M, np.ndarray):
        D = T34 - M
        pos = np.sqrt(D[..., 0, 3] ** 2 + D[..., 1, 3] ** 2 + D[..., 2, 3] ** 2)
        s = np.sqrt(np.add.reduce(D[..., :3] ** 2, axis=(-2, -1))) / math.sqrt(8.0)
        return pos, 2.0 * np.arcsin(np.minimum(s, 1.0))
    import torch

    D = torch.as_tensor(T34, dtype=torch.float64, device=M.device) - M
    pos = torch.sqrt(D[..., 0, 3] ** 2 + D[..., 1, 3] ** 2 + D[..., 2, 3] ** 2)
    s = torch.sqrt((D[..., :3] ** 2).sum((-2, -1))) / math.sqrt(8.0)
    return pos, 2.0 * torch.asin(torch.clamp(s, max=1.0))


def from_urdf(
    urdf: str | os.PathLike[str] | bytes,
    end_link: str | None = None,
    *,
    root_link: str | None = None,
    name: str | None = None,
    length_unit: str = "m",
    limits: str = "hard",
    tool: Any = None,
    base: Any = None,
) -> Robot:
    """A robot from URDF text, bytes or a file path (a xacro file is expanded, with
    ``fofly[xacro]``): the serial chain from ``root_link`` to ``end_link``.

    Parameters
    ----------
    urdf:
        URDF text (starts with ``<``), bytes, or a path.  URDF lengths are metres by the
        standard; say ``length_unit="mm"`` for a file written in millimetres.
    end_link:
        The link whose pose the robot reports; default: the tree's single leaf (an error
        lists the leaves when there are several).
    root_link:
        The reference frame; default: the tree's root.  An ancestor of the end link, or a link
        joined to one by fixed joints (such as REP-103's ``base``, a sibling of ``base_link``).
    limits:
        ``"hard"`` (the ``<limit>`` values) or ``"soft"`` (the tighter of those and the
        ``<safety_controller>`` soft limits).
    tool, base:
        Optional rigid 4x4 transforms: :meth:`Robot.with_tool` (link ``tcp``) and
        :meth:`Robot.with_base` (link ``world``).

    Raises :class:`fofly.robots.URDFError` for text that does not parse, declares a DTD or
    entities, lacks the end link, is not a serial chain, or has joints without limits, and
    :class:`fofly.errors.MissingDependencyError` for a xacro file without the xacro package.
    """
    _unit(length_unit)
    spec = read_urdf(urdf, end_link, root_link, limits=limits)
    return _framed(Robot(spec, name=name, length_unit=length_unit), tool, base)


def from_dh(
    dh: Any,
    *,
    name: str = "dh-robot",
    degrees: bool = False,
    length_unit: str = "m",
    tool: Any = None,
    base: Any = None,
) -> Robot:
    """A robot from a standard DH table, rows ``(d, theta_offset, a, alpha, lower, upper)``.

    ``theta_offset`` is a constant added to the joint variable (eq. 1: ``theta_i = q_i +
    offset_i``); angles in radians (``degrees=True`` converts them).  The chain model is
    built from the table (:func:`fofly.robots.dh.dh_spec`: end link ``tool``, DH frame n);
    ``tool`` / ``base`` add frames as in :func:`from_urdf`.
    """
    _unit(length_unit)
    robot = Robot(dh_spec(dh, name=name, degrees=degrees), name=name, length_unit=length_unit)
    return _framed(robot, tool, base)
