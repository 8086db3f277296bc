"""``fofly ik``: inverse kinematics of one or many target poses with :func:`fofly.ik.solve`.

Targets (one of):

* ``--pose T``: a 4x4 transform as JSON text (``'[[1,0,0,0.3],...]'``) or a ``.json`` /
  ``.npy`` file holding one 4x4 or a stack ``(K, 4, 4)``;
* ``--xyz X Y Z`` with ``--quat W X Y Z`` (unit quaternion, scalar first; normalised) or
  ``--rpy R P Y`` (URDF's fixed-axis roll-pitch-yaw, ``R = Rz(Y) Ry(P) Rx(R)``, radians or
  ``--degrees``); ``--xyz`` alone needs ``--position-only``;
* ``--targets FILE``: many targets: ``.npy`` / ``.json`` of ``(K, 4, 4)``, ``(K, 7)`` rows
  ``x y z qw qx qy qz`` or ``(K, 6)`` rows ``x y z roll pitch yaw``; or a ``.csv`` with a header
  naming the columns ``x,y,z,qw,qx,qy,qz`` or ``x,y,z,roll,pitch,yaw``;
* ``--random K``: K reachable targets, the pose of joint vectors drawn uniformly within the
  limits from ``--target-seed`` (its own stream, never the solver's).

Positions are in the robot's length unit (``fofly list`` / the robot's docs: ``yumi-left`` is
in mm, the other built-ins in m).  The robot is a registered name (``--robot``) or a URDF
(``--urdf FILE``, with ``--end-link NAME`` unless the tree has a single leaf; a xacro file is
expanded with ``fofly[xacro]``; ``--limits soft`` uses the ``<safety_controller>`` limits).
``--position-only`` solves for the position alone and ``--free-axis z`` leaves the tool free to
spin about its z axis (:mod:`fofly.ik.mask`).  The solutions and their errors are printed as
a table; ``-o`` writes them (``.npy``: the joints ``(K, S, n)``, NaN-padded; ``.csv``: one
row per solution, :meth:`fofly.ik.IKResult.to_csv`; ``.json``: everything,
:meth:`fofly.ik.IKResult.to_json`) and ``--plot`` draws the arm at the solutions
(:func:`fofly.robots.drawing.draw_arm`).

Every list option (``--xyz``, ``--quat``, ``--rpy``, ``--nearest``, ``--x0``) takes its
numbers separated by spaces and/or commas (:func:`numbers`).  Input files are read with
bounds (:func:`fofly.robots.read_targets`, :func:`fofly.robots.urdf.load_urdf_text`) and
output files written whole or not at all (:func:`fofly._io.atomic_write`); every bad input
is exit 2 with one line naming the file, the line and the reason.  The engine is loaded (a
one-step solve) before the timed solve, and its loading time printed on its own line.
"""

from __future__ import annotations

import argparse
import io
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..robots.targets import pose_from_xyz, read_targets
from .args import UsageError, nonneg_int, positive_int, positive_real

__all__ = ["add_parser"]

_MAX_PLOTTED = 6
_OUT_SUFFIXES = (".npy", ".csv", ".json")
#: Options passed on to fofly.ik.solve when given (argparse dest = solve keyword).
_SOLVER_OPTIONS = (
    "pos_tol",
    "rot_tol",
    "max_iter",
    "restarts",
    "time_limit",
    "num_solutions",
    "min_distance",
    "global_stage",
    "engine",
)


# -- targets ------------------------------------------------------------------------------------
def _targets(args: argparse.Namespace, robot: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """(targets (K, 4, 4), the joints they came from for --random, else None)."""
    given = [n for n in ("pose", "xyz", "targets", "random") if getattr(args, n) is not None]
    if len(given) != 1:
        raise UsageError(
            "give one target: --pose, --xyz (with --quat or --rpy), --targets or --random"
            + (f" (got {', '.join('--' + g for g in given)})" if given else "")
        )
    if (args.quat is not None or args.rpy is not None) and args.xyz is None:
        raise UsageError("--quat and --rpy go with --xyz")
    joints = None
    if args.pose is not None:
        T = read_targets(args.pose, degrees=args.degrees)
    elif args.targets is not None:
        T = read_targets(args.targets, degrees=args.degrees)
    elif args.xyz is not None:
        T = pose_from_xyz(
            numbers(args.xyz, 3, "--xyz", "X Y Z"),
            quat=None if args.quat is None else numbers(args.quat, 4, "--quat", "W X Y Z"),
            rpy=None if args.rpy is None else numbers(args.rpy, 3, "--rpy", "R P Y"),
            degrees=args.degrees,
        )
    else:
        from fofly._seeding import target_generator

        joints = robot.random_joints(target_generator(args.target_seed), args.random)
        T = robot.pose(joints)
    from fofly.robots import check_target

    T = check_target(T)
    return (T[None] if T.ndim == 2 else T), joints


# -- the robot and the solver -------------------------------------------------------------------
def _robot(args: argparse.Namespace) -> Any:
    import fofly.robots as robots

    if args.urdf is not None:
        if not Path(args.urdf).exists():
            raise UsageError(f"no URDF file at {args.urdf!r}")
        try:
            return robots.from_urdf(
                args.urdf,
                args.end_link,
                root_link=args.root_link,
                length_unit=args.length_unit,
                limits=args.limits,
            )
        except ValueError as exc:  # URDFError and bad units
            raise UsageError(str(exc)) from None
    if args.end_link is not None or args.root_link is not None or args.limits != "hard":
        raise UsageError("--end-link, --root-link and --limits go with --urdf")
    return robots.make(args.robot)


def numbers(
    tokens: Any, count: int | None, what: str, names: str = "", *, infinite: bool = False
) -> np.ndarray:
    """The numbers of a list option (``--xyz``, ``--quat``, ``--rpy``, ``--nearest``,
    ``--x0``, ``--tolerances``): the tokens given, separated by spaces and/or commas,
    optionally in ``[...]``; ``count`` of them (at least one when None), each finite (or
    ``inf`` with ``infinite=True``; never NaN) and of at most
    :data:`~fofly.robots.targets.MAX_NUMBER_CHARS` characters."""
    from fofly.robots.targets import MAX_NUMBER_CHARS

    text = " ".join([tokens] if isinstance(tokens, str) else tokens)
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    parts = body.replace(",", " ").split()
    want = f"{count or 'some'} %snumbers" + (f" {names}" if names else "")
    how = "(space- or comma-separated)"
    values = []
    for part in parts:
        try:
            if len(part) > MAX_NUMBER_CHARS:
                raise ValueError
            values.append(float(part))
        except ValueError:
            raise UsageError(
                f"{what} must be {want % ''} {how}: {part[:40]!r} is not a number"
            ) from None
    v = np.array(values, dtype=np.float64)
    ok = np.all(~np.isnan(v) if infinite else np.isfinite(v))
    if (count is not None and v.size != count) or not ok or v.size == 0:
        shown = text if len(text) <= 60 else text[:60] + "..."
        kind = "" if infinite else "finite "
        raise UsageError(f"{what} must be {want % kind} {how}, got {shown!r}")
    return v


def _joint_vector(tokens: Any, robot: Any, what: str) -> np.ndarray:
    return numbers(tokens, robot.dof, what, f"for {robot.name}")


def _load_engine(args: argparse.Namespace, robot: Any, T: np.ndarray) -> tuple[str, float]:
    """(the engine that will run, seconds to load it): a one-step solve of the first target
    imports the engine and compiles (or loads from its cache) the numba kernel, so the solve
    timed next measures solving only."""
    import time

    import fofly.ik
    from fofly.ik.engine import pick_engine

    name = pick_engine("auto" if args.engine is None else args.engine, False)
    start = time.perf_counter()
    fofly.ik.solve(robot, T[0], restarts=1, max_iter=1, seed=0, engine=name)
    return name, time.perf_counter() - start


def _mask(args: argparse.Namespace) -> str | None:
    """The ``mask=`` of ``--position-only`` / ``--free-axis`` (None: the whole pose); an
    ``--xyz`` target without an orientation needs ``--position-only``."""
    if args.position_only and args.free_axis is not None:
        raise UsageError("give --position-only or --free-axis, not both")
    if args.xyz is not None and args.quat is None and args.rpy is None:
        if args.free_axis is not None:
            raise UsageError("--free-axis needs the axis direction: give --quat or --rpy")
        if not args.position_only:
            raise UsageError(
                "--xyz without --quat or --rpy has no orientation: add --position-only (any "
                "orientation), or --quat/--rpy (with --free-axis z for a tool free to spin)"
            )
    if args.position_only:
        return "position"
    if args.free_axis is not None:
        return f"xyz+{args.free_axis}-axis"
    return None


def _solve(args: argparse.Namespace, robot: Any, T: np.ndarray) -> Any:
    options: dict[str, Any] = {}
    mask = _mask(args)
    if mask is not None:
        options["mask"] = mask
    for name in _SOLVER_OPTIONS:
        value = getattr(args, name)
        if value is not None:
            options[name] = value
    if args.nearest is not None:
        options["nearest"] = _joint_vector(args.nearest, robot, "--nearest")
    if args.x0 is not None:
        options["x0"] = _joint_vector(args.x0, robot, "--x0")
    if args.tolerances is not None:
        options["tolerances"] = numbers(
            args.tolerances, 6, "--tolerances", "X Y Z RX RY RZ", infinite=True
        )
    import fofly.ik

    return fofly.ik.solve(robot, T, seed=args.seed, **options)


# -- output -------------------------------------------------------------------------------------
def _solutions(res: Any, robot: Any, T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(joints (K, S, n), position errors (K, S), orientation errors (K, S)); NaN padding.
    The errors are the result's: they follow its mask (``--position-only``, ``--free-axis``)."""
    Q = np.asarray(res.joints, dtype=np.float64).reshape(T.shape[0], -1, robot.dof)
    pos = np.asarray(res.position_error, dtype=np.float64).reshape(Q.shape[:2])
    ang = np.asarray(res.orientation_error, dtype=np.float64).reshape(Q.shape[:2])
    return Q, pos, ang


def _table(robot: Any, Q: np.ndarray, pos: np.ndarray, ang: np.ndarray, success: Any) -> str:
    from tabulate import tabulate

    unit = robot.length_unit
    headers = ["target", "sol", *robot.joint_names, f"pos err ({unit})", "rot err (rad)", "ok"]
    rows = []
    for k in range(Q.shape[0]):
        found = [s for s in range(Q.shape[1]) if np.all(np.isfinite(Q[k, s]))]
        if not found:
            rows.append([k, "-", *([""] * robot.dof), "", "", "no"])
        for s in found:
            ok = "yes" if bool(success[k]) else "no"
            rows.append([k, s, *Q[k, s], pos[k, s], ang[k, s], ok])
    return tabulate(rows, headers=headers, floatfmt=".6g")


def _write(path: str, T: np.ndarray, Q: np.ndarray, res: Any, settings: dict) -> None:
    """Write ``-o`` whole or not at all (an old file survives a full disk, which is an
    :class:`~fofly.errors.OutputFileError`: exit 2)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".npy":
        from fofly._io import atomic_write

        buffer = io.BytesIO()  # np.save on a real file writes through C stdio, whose
        np.save(buffer, Q, allow_pickle=False)  # write errors (a full disk) can go unseen
        with atomic_write(path, "wb") as fh:
            fh.write(buffer.getbuffer())
    elif suffix == ".csv":
        res.to_csv(path)
    else:
        res.to_json(path, targets=T, settings=settings)


def _plot(path: str, robot: Any, T: np.ndarray, Q: np.ndarray, success: Any) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from fofly.robots.drawing import draw_arm

    K = min(T.shape[0], _MAX_PLOTTED)
    if T.shape[0] > K:
        print(f"fofly ik: --plot draws the first {K} of {T.shape[0]} targets", file=sys.stderr)
    cols = min(K, 3)
    rows = math.ceil(K / cols)
    fig = Figure(figsize=(5.0 * cols, 5.0 * rows), dpi=100)
    FigureCanvasAgg(fig)
    for k in range(K):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        n = int(np.all(np.isfinite(Q[k]), axis=-1).sum())
        title = f"{robot.name}: target {k}, {n} solution(s)" + ("" if success[k] else " (unsolved)")
        labels = [f"solution {s}" for s in range(Q.shape[1])]
        draw_arm(robot, Q[k], T[k], ax=ax, labels=labels, title=title)
    from fofly._io import atomic_write

    kind = Path(path).suffix.lower().lstrip(".") or "png"
    try:
        with atomic_write(path, "wb") as fh:
            fig.savefig(fh, format=kind)
    except ValueError as exc:  # a format matplotlib does not write
        raise UsageError(f"cannot write the plot {path!r}: {exc}") from None


def _cmd_ik(args: argparse.Namespace) -> int:
    if args.output is not None and Path(args.output).suffix.lower() not in _OUT_SUFFIXES:
        raise UsageError(f"-o writes .npy, .csv or .json, got {args.output!r}")
    if args.plot is not None:
        from fofly._optional import require

        require("matplotlib", "plot", "--plot")
    robot = _robot(args)
    T, _ = _targets(args, robot)
    engine, loading = _load_engine(args, robot, T)
    res = _solve(args, robot, T)
    Q, pos, ang = _solutions(res, robot, T)
    success = np.asarray(res.success, dtype=bool).reshape(-1)
    print(_table(robot, Q, pos, ang, success))
    print(f"engine {engine} loaded in {loading * 1e3:.3g} ms")
    wall = getattr(res, "wall_time", None)
    timing = f" in {wall * 1e3:.3g} ms" if isinstance(wall, (int, float)) else ""
    print(f"{int(success.sum())} of {success.size} target(s) solved{timing} ({robot.name})")
    settings = {k: getattr(args, k) for k in ("seed", *_SOLVER_OPTIONS)}
    settings = {k: v for k, v in settings.items() if v is not None}
    settings["engine"] = res.settings.get("engine", settings.get("engine"))  # the one that ran
    if args.output is not None:
        _write(args.output, T, Q, res, settings)
    if args.plot is not None:
        _plot(args.plot, robot, T, Q, success)
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "ik",
        help="solve the inverse kinematics of target pose(s) (fofly.ik.solve)",
        description=(
            "Joint vectors that put the end link of a robot at target poses, within the joint "
            "limits, with fofly.ik.solve. Positions are in the robot's length unit."
        ),
        epilog=(
            "examples: fofly ik --xyz 300 100 200 --rpy 3.1416 0 0;  "
            "fofly ik --robot franka-panda --targets poses.csv -o sol.csv;  "
            "fofly ik --random 1 --num-solutions 4 --plot arm.png"
        ),
    )
    t = p.add_argument_group("target (one of)")
    t.add_argument("--pose", metavar="T", help="a 4x4 as JSON text, or a .json/.npy file")
    t.add_argument("--xyz", nargs="+", metavar="N", help="position: 3 numbers X Y Z")
    t.add_argument(
        "--quat",
        nargs="+",
        metavar="N",
        help="with --xyz: orientation as a unit quaternion W X Y Z, scalar first",
    )
    t.add_argument(
        "--rpy",
        nargs="+",
        metavar="N",
        help="with --xyz: URDF roll-pitch-yaw R P Y (radians unless --degrees)",
    )
    t.add_argument("--degrees", action="store_true", help="roll-pitch-yaw in degrees")
    t.add_argument("--targets", metavar="FILE", help="many targets: .npy, .json or .csv")
    t.add_argument(
        "--random",
        type=positive_int,
        metavar="K",
        help="K random reachable targets (from --target-seed)",
    )
    t.add_argument(
        "--target-seed",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="seed of the --random targets (0)",
    )
    r = p.add_argument_group("robot")
    r.add_argument(
        "--robot", default="yumi-left", metavar="NAME", help="a registered robot (yumi-left)"
    )
    r.add_argument("--urdf", metavar="FILE", help="a URDF file instead of --robot")
    r.add_argument(
        "--end-link",
        metavar="LINK",
        help="with --urdf: the link whose pose is the target (default: the single leaf)",
    )
    r.add_argument(
        "--root-link", metavar="LINK", help="with --urdf: the chain's root (default: the tree's)"
    )
    r.add_argument(
        "--length-unit",
        default="m",
        choices=("m", "cm", "mm"),
        help="with --urdf: the unit of its lengths (m)",
    )
    r.add_argument(
        "--limits",
        default="hard",
        choices=("hard", "soft"),
        help="with --urdf: the <limit> values (hard) or the <safety_controller> ones (soft)",
    )
    s = p.add_argument_group("solver (fofly.ik.solve; its defaults unless given)")
    s.add_argument(
        "--num-solutions", type=positive_int, metavar="S", help="up to S distinct solutions"
    )
    s.add_argument(
        "--min-distance", type=positive_real, metavar="RAD", help="between solutions, rad (L-inf)"
    )
    s.add_argument(
        "--pos-tol", type=positive_real, metavar="TOL", help="position tolerance, robot's unit"
    )
    s.add_argument(
        "--rot-tol", type=positive_real, metavar="RAD", help="orientation tolerance, rad"
    )
    s.add_argument("--max-iter", type=positive_int, metavar="N", help="iterations per restart")
    s.add_argument("--restarts", type=positive_int, metavar="N", help="random restarts per target")
    s.add_argument("--time-limit", type=positive_real, metavar="SEC", help="seconds")
    s.add_argument("--seed", type=nonneg_int, default=0, metavar="N", help="solver seed (0)")
    s.add_argument("--global-stage", metavar="ALGO", help="a fofly algorithm, e.g. hmfoa")
    s.add_argument(
        "--nearest", nargs="+", metavar="N", help="prefer solutions close to these n joints"
    )
    s.add_argument("--x0", nargs="+", metavar="N", help="warm start: n joint values")
    s.add_argument(
        "--engine", metavar="NAME", help="auto (default), numba (compiled) or array (numpy)"
    )
    s.add_argument(
        "--position-only",
        action="store_true",
        help="reach the position in any orientation (mask='position')",
    )
    s.add_argument(
        "--free-axis",
        choices=("x", "y", "z"),
        help="the tool may spin about this axis of its frame (mask='xyz+z-axis' for z)",
    )
    s.add_argument(
        "--tolerances",
        nargs="+",
        metavar="N",
        help="per-axis bounds X Y Z RX RY RZ in the target frame (robot's unit, rad; inf frees)",
    )
    o = p.add_argument_group("output")
    o.add_argument("-o", "--output", metavar="FILE", help="write the solutions: .npy/.csv/.json")
    o.add_argument("--plot", metavar="PNG", help="draw the arm at the solutions")
    p.set_defaults(func=_cmd_ik)
