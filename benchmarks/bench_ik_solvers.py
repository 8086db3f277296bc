"""IK solvers side by side, one process, same targets: fofly.ik.solve, pytorch-kinematics
``PseudoInverseIK`` and roboticstoolbox-python ``ik_LM``, under one fixed protocol.

Protocol (printed with its settings): for every arm in the ``fofly.robots`` registry, targets
are the FK of joint vectors drawn uniformly within the limits (seeded; 10,000, ``--quick``
500) plus a hard set (1,000, quick 100) whose every joint lies within 5 % of a limit; every
solver starts from its own random restarts (no target-derived seeds).  Success = position
error <= 1e-5 m and orientation error <= 1e-5 rad, joints within the limits (also reported at
1e-3 m / 1e-2 rad).  Reported: success, targets/s for the batch, the latency of one target
per call (fofly and rtb ``ik_LM`` in interleaved rounds over the same targets, one warm-up
call each excluded: median and p99 of the wall time and of the thread's CPU time, and
fofly's over rtb's), limit violations, solutions per target with ``num_solutions=8``, the paper's
position-only targets (the uniform set's first 1,000 positions, each orientation turned by 2.5
rad about a random axis: out of reach as poses) with ``mask="position"`` against rtb's
``ik_LM`` with ``mask=[1, 1, 1, 0, 0, 0]`` (success = position error <= 1e-5 m, joints within
the limits), the paper's eq. 25 target (solve at 1e-3 mm / 1e-6 rad, then
``refine_paper_fitness``: eq. 24 fitness <= 1.5e-10 in 50 seeds, time per seed), and the
global stage ("hmfoa") on the hard set.

pytorch-kinematics (10 retries x 50 iterations, its defaults otherwise) runs on the same
targets (all of them by default, ``--pk-targets`` for fewer), in batches of ``--pk-batch``
(1,000: its early stop ends a batch once every target in it has converged, so smaller batches
favour it) with ``--torch-threads`` threads (default 1: on the shared 2-core development machine
two torch threads run pk ~20x slower than one; fofly and roboticstoolbox are single-threaded).

    pip install -e '.[ik-bench]'    # roboticstoolbox-python (installs with numpy >= 2)
    python benchmarks/bench_ik_solvers.py [--quick] [--smoke]

``--smoke``: every step at a tiny size (5 + 3 targets per arm, pk in batches of 3, 1 round,
2 latency and num_solutions targets, 2 seeds of eq. 25; rtb skipped with a note when not
installed), to check that the script runs, not to measure.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
import torch

import fofly
import fofly.ik
import fofly.robots as robots
from fofly.paper import IK_TARGET

#: --smoke: (targets, hard targets, latency targets, num_solutions targets, eq. 25 seeds)
SMOKE_SIZES = (5, 3, 2, 2, 2)
#: --smoke: pk targets per solve call (two calls on 5 targets), and the global stage's options
SMOKE_PK_BATCH, SMOKE_GLOBAL = 3, dict(pop_size=5, max_iter=3)


def _tols(arm, pos_m):
    return pos_m * 1000.0 / arm.mm_per_unit  # metres -> the robot's unit


def _hard_joints(arm, rng, n):
    lo, hi = arm.lower, arm.upper
    span = 0.05 * (hi - lo)
    u = rng.random((n, arm.dof))
    side = rng.random((n, arm.dof)) < 0.5
    return np.where(side, lo + u * span, hi - u * span)


def _score(arm, q, T, tight, loose):
    """success tight, success loose, limit violations for joints q (K, n) (NaN = none)."""
    ok = np.isfinite(q).all(-1)
    qq = np.where(ok[:, None], q, arm.lower)
    pos, rot = arm.pose_error(qq, T)
    inside = np.all((qq >= arm.lower - 1e-12) & (qq <= arm.upper + 1e-12), -1)
    viol = int(np.sum(ok & ~inside))
    s1 = ok & inside & (pos <= tight[0]) & (rot <= tight[1])
    s2 = ok & inside & (pos <= loose[0]) & (rot <= loose[1])
    return float(s1.mean()), float(s2.mean()), viol


def run_fofly(arm, T, tight, seed=1, **kw):
    t = time.perf_counter()
    r = fofly.ik.solve(arm, T, pos_tol=tight[0], rot_tol=tight[1], seed=seed, **kw)
    return r.joints[:, 0], time.perf_counter() - t, r


def run_pk(arm, T, tight, batch=1000):
    import pytorch_kinematics as pk

    lim = torch.tensor(np.stack([arm.lower, arm.upper], 1))
    ik = pk.PseudoInverseIK(
        arm.chain, max_iterations=50, num_retries=10, joint_limits=lim,
        early_stopping_any_converged=True, pos_tolerance=tight[0], rot_tolerance=tight[1],
    )  # fmt: skip
    out, dt = [], 0.0
    for i in range(0, len(T), batch):
        t = time.perf_counter()
        sol = ik.solve(pk.Transform3d(matrix=torch.from_numpy(T[i : i + batch])))
        dt += time.perf_counter() - t
        S = sol.solutions.detach().numpy()  # (k, retries, n)
        err = (sol.err_pos / tight[0]).detach().numpy()
        err = err + (sol.err_rot / tight[1]).detach().numpy()
        out.append(S[np.arange(len(S)), np.argmin(err, 1)])
    return np.concatenate(out), dt


def _rtb_robot(arm):
    import roboticstoolbox as rtb

    scale = arm.mm_per_unit / 1000.0  # to metres
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(arm.to_urdf(length_scale=scale))
    try:
        r = rtb.Robot.URDF(f.name)
    finally:
        os.unlink(f.name)
    return r.ets(end=arm.end_link), scale


def run_rtb(arm, T, tight, mask=None):
    """(joints, seconds) of rtb's ``ik_LM`` target by target (``mask``: its 6 weights)."""
    ets, scale = _rtb_robot(arm)
    Tm = T.copy()
    Tm[:, :3, 3] *= scale
    options = {} if mask is None else {"mask": mask}
    out = np.full((len(T), arm.dof), np.nan)
    t = time.perf_counter()
    for k in range(len(T)):
        s = ets.ik_LM(Tm[k], tol=1e-14, ilimit=30, slimit=100, joint_limits=True, **options)
        out[k] = s[0]
    return out, time.perf_counter() - t


def _turned(T, rng):
    """``T`` with each orientation turned by 2.5 rad about a random axis (positions kept)."""
    from scipy.spatial.transform import Rotation

    axes = rng.normal(size=(len(T), 3))
    axes *= 2.5 / np.linalg.norm(axes, axis=1, keepdims=True)
    out = T.copy()
    out[:, :3, :3] = Rotation.from_rotvec(axes).as_matrix() @ T[:, :3, :3]
    return out


def _position_score(arm, q, T, tol):
    """(success, limit violations): position error <= tol and inside the limits."""
    ok = np.isfinite(q).all(-1)
    qq = np.where(ok[:, None], q, arm.lower)
    pos = np.linalg.norm(arm.pose(qq)[:, :3, 3] - T[:, :3, 3], axis=-1)
    inside = np.all((qq >= arm.lower - 1e-12) & (qq <= arm.upper + 1e-12), -1)
    return float(np.mean(ok & inside & (pos <= tol))), int(np.sum(ok & ~inside))


def run_position_only(arm, T, tol, have_rtb):
    """The position-only rows: fofly ``mask="position"`` and rtb ``ik_LM`` with a mask."""
    t = time.perf_counter()
    r = fofly.ik.solve(arm, T, mask="position", pos_tol=tol, seed=1)
    dt = time.perf_counter() - t
    ok, viol = _position_score(arm, r.joints[:, 0], T, tol)
    label = f"fofly mask=position[{len(T)}]"
    print(f"{'position':<8} {label:<22} {ok:>8.2%} {viol:>5d} {len(T) / dt:>10.0f}")
    if not have_rtb:
        print("  rtb position-only skipped: roboticstoolbox-python is not installed")
        return
    q, dt = run_rtb(arm, T, None, mask=[1, 1, 1, 0, 0, 0])
    ok, viol = _position_score(arm, q, T, tol)
    label = f"rtb ik_LM mask[{len(T)}]"
    print(f"{'position':<8} {label:<22} {ok:>8.2%} {viol:>5d} {len(T) / dt:>10.0f}")


def _latency(fn, T, n):
    ts = []
    for k in range(n):
        t = time.perf_counter()
        fn(T[k : k + 1])
        ts.append(time.perf_counter() - t)
    return np.median(ts) * 1e3, np.percentile(ts, 99) * 1e3


def _one_target_latency(arm, T, n_lat, rounds, tight, have_rtb):
    """One target per call, fofly (its default engine) and rtb ``ik_LM`` in interleaved rounds
    (each solver over the ``n_lat`` targets in turn, ``rounds`` times, after one warm-up call
    each): median and p99 of the wall time and of the thread's CPU time, in ms."""
    tol = tight[0]
    solvers = [("fofly", lambda t: fofly.ik.solve(arm, t, pos_tol=tol, seed=1), T)]
    if have_rtb:
        ets, scale = _rtb_robot(arm)
        Tm = T.copy()
        Tm[:, :3, 3] *= scale
        solvers.append((
            "rtb ",
            lambda t: ets.ik_LM(t[0], tol=1e-14, ilimit=30, slimit=100, joint_limits=True),
            Tm,
        ))  # fmt: skip
    wall = {name: [] for name, _, _ in solvers}
    cpu = {name: [] for name, _, _ in solvers}
    for _, fn, TT in solvers:
        fn(TT[:1])  # warm-up: the per-robot caches, excluded
    for _ in range(rounds):
        for name, fn, TT in solvers:
            for k in range(n_lat):
                t, c = time.perf_counter(), time.thread_time()
                fn(TT[k : k + 1])
                cpu[name].append(time.thread_time() - c)
                wall[name].append(time.perf_counter() - t)
    out = {}
    for name, _, _ in solvers:
        w, c = np.array(wall[name]) * 1e3, np.array(cpu[name]) * 1e3
        out[name] = (np.median(w), np.percentile(w, 99), np.median(c), np.percentile(c, 99))
        med, p99, cmed, cp99 = out[name]
        print(f"{name} one target: median {med:.3f} ms, p99 {p99:.3f} ms")
        print(f"{name} one target, CPU time: median {cmed:.3f} ms, p99 {cp99:.3f} ms")
    if have_rtb:
        f, r = out["fofly"], out["rtb "]
        print(f"one target, fofly / rtb ik_LM: median x{f[0] / r[0]:.2f}, p99 x{f[1] / r[1]:.2f}; "
              f"CPU median x{f[2] / r[2]:.2f}, CPU p99 x{f[3] / r[3]:.2f} "
              f"({n_lat} targets x {rounds} rounds)")  # fmt: skip


def _ur_like_urdf(limit):
    """A UR5-like arm (UR5's frames, metres) with every joint within ``±limit``."""
    frames = [("0 0 0.089", "0 0 0", "0 0 1"), ("0 0.136 0", "0 1.5708 0", "0 1 0"),
              ("0 -0.12 0.425", "0 0 0", "0 1 0"), ("0 0 0.392", "0 1.5708 0", "0 1 0"),
              ("0 0.093 0", "0 0 0", "0 0 1"), ("0 0 0.095", "0 0 0", "0 1 0")]  # fmt: skip
    links = ["base_link", *(f"link{i}" for i in range(1, 7)), "tool0"]
    body = "".join(f'<link name="{n}"/>' for n in links)
    joint = ('<joint name="{}" type="{}"><parent link="{}"/><child link="{}"/>'
             '<origin xyz="{}" rpy="{}"/><axis xyz="{}"/>{}</joint>')  # fmt: skip
    lim = f'<limit lower="{-limit!r}" upper="{limit!r}" effort="10" velocity="1"/>'
    for i, (xyz, rpy, axis) in enumerate(frames):
        body += joint.format(
            f"joint{i + 1}", "revolute", links[i], links[i + 1], xyz, rpy, axis, lim
        )
    body += joint.format("tool0_joint", "fixed", "link6", "tool0", "0 0.082 0", "-1.5708 0 0",
                         "1 0 0", "")  # fmt: skip
    return f'<robot name="ur-like">{body}</robot>'


def _distinct(sols, circ):
    """The solutions of ``sols`` pairwise 0.1 rad apart (the ``circ`` joints on the circle)."""
    from fofly.ik.selection import joint_distance

    out = []
    for q in sols:
        if all(joint_distance(q, p, circ).max() >= 0.1 for p in out):
            out.append(q)
    return out


def num_solutions_row(arm, T, pos_tol, rounds, branches):
    """``num_solutions=8`` against one solution on the same targets: the FK evaluations' and
    the wall time's ratio (median of ``rounds`` interleaved rounds), the solutions per target
    and, with ``branches`` (a 6-joint arm, whose solutions are isolated), the distinct
    branches found (modulo 2 pi on a joint spanning a full turn) against those the same
    call with 6 seeds finds together."""
    from fofly.ik.selection import circular_joints, full_turn_joints

    kw = dict(pos_tol=pos_tol, seed=1)
    fofly.ik.solve(arm, T[:1], **kw)  # warm-up: the per-robot constants of both searches
    fofly.ik.solve(arm, T[:1], num_solutions=8, **kw)
    w1, w8 = [], []
    for _ in range(max(1, rounds)):
        t = time.perf_counter()
        one = fofly.ik.solve(arm, T, **kw)
        w1.append(time.perf_counter() - t)
        t = time.perf_counter()
        many = fofly.ik.solve(arm, T, num_solutions=8, **kw)
        w8.append(time.perf_counter() - t)
    fk = many.fk_evaluations.sum() / one.fk_evaluations.sum()
    wall = float(np.median(w8) / np.median(w1))
    line = (f"num_solutions=8 on {len(T)}: FK evaluations x{fk:.1f}, wall x{wall:.1f} of one "
            f"solution; solutions per target {many.n_solutions.mean():.2f} (8 for "
            f"{np.mean(many.n_solutions == 8):.1%}); success {many.success.mean():.1%} "
            f"(one: {one.success.mean():.1%})")  # fmt: skip
    if branches:
        circ = circular_joints(arm) | full_turn_joints(arm)
        found = [list(many.joints[k, : many.n_solutions[k]]) for k in range(len(T))]
        known = [list(x) for x in found]
        for seed in range(2, 7):
            r = fofly.ik.solve(arm, T, pos_tol=pos_tol, seed=seed, num_solutions=8)
            for k in range(len(T)):
                known[k] += list(r.joints[k, : r.n_solutions[k]])
        nb = sum(len(_distinct(x, circ)) for x in found)
        nk = sum(len(_distinct(x, circ)) for x in known)
        line += (f"; branches {nb / len(T):.2f} per target of {nk / len(T):.2f} that 6 seeds "
                 f"find together ({nb / nk:.1%})")  # fmt: skip
    print(line)


def _unreachable_inside(arm, n, pos_tol, check_restarts, about_root=False):
    """``n`` poses (random orientations) whose positions lie inside the reach ball (of
    :func:`fofly.ik.solver.reach_ball`; ``about_root``: inside the ball about the root that
    holds it, the space around the arm) but that ``check_restarts`` position-only restarts
    without the probe do not reach (inside the body, beyond what the joint ranges reach)."""
    from fofly.ik.solver import reach_ball

    (c, R), rng, out = reach_ball(arm), np.random.default_rng(1), []
    if about_root:
        c, R = np.zeros(3), R + float(np.linalg.norm(c))
    while sum(len(x) for x in out) < n:
        P = rng.uniform(-R, R, (4 * n, 3))
        P = P[np.linalg.norm(P, axis=1) < 0.97 * R]
        if not len(P):
            continue
        C = arm.pose(arm.random_joints(rng, len(P)))
        C[:, :3, 3] = c + P
        chk = fofly.ik.solve(arm, C, mask="position", restarts=check_restarts, pos_tol=pos_tol,
                             seed=9, position_probe=False)  # fmt: skip
        out.append(C[~chk.success])
    return np.concatenate(out)[:n]


def unreachable_row(arm, T, hard, pos_tol, rounds, check_restarts):
    """The position probe (:mod:`fofly.ik.probe`): the hard targets it gives up (that the
    search without it solves), and the cost of the batch ``T`` with its last 10 % replaced
    by positions out of the workspace inside the reach ball (those only the probe can give
    up), and by ones inside the ball about the root that holds it (the space around the
    arm: some outside the reach ball), against ``T`` itself (FK evaluations, and the median
    wall time of ``rounds`` interleaved rounds), with the probe and without it."""
    on = fofly.ik.solve(arm, hard, pos_tol=pos_tol, seed=1)
    off = fofly.ik.solve(arm, hard, pos_tol=pos_tol, seed=1, position_probe=False)
    lost = int(np.sum(off.success & ~on.success))
    m = max(1, len(T) // 10)
    head = T[: len(T) - m]
    inside = np.concatenate([head, _unreachable_inside(arm, m, pos_tol, check_restarts)])
    around = np.concatenate([head, _unreachable_inside(arm, m, pos_tol, check_restarts, True)])
    runs = {
        "reachable": (T, True), "probe": (inside, True), "no probe": (inside, False),
        "around": (around, True),
    }  # fmt: skip
    wall = {k: [] for k in runs}
    fk = {}
    for _ in range(max(1, rounds)):
        for k, (TT, probe) in runs.items():
            t = time.perf_counter()
            r = fofly.ik.solve(arm, TT, pos_tol=pos_tol, seed=1, position_probe=probe)
            wall[k].append(time.perf_counter() - t)
            fk[k] = r.fk_evaluations.sum()
    w0 = np.median(wall["reachable"])

    def ratios(k: str) -> str:
        return f"x{fk[k] / fk['reachable']:.2f} / x{np.median(wall[k]) / w0:.2f}"

    print(f"unreachable 10% of {len(T)} (FK evaluations / wall, of the reachable batch): "
          f"inside the reach ball {ratios('probe')} with the position probe, "
          f"{ratios('no probe')} without; around the arm {ratios('around')}; hard targets "
          f"given up {lost} of {int(off.success.sum())} solved")  # fmt: skip


#: The probe attempts of the margin row (the default first).
PROBE_MARGIN = (20, 14, 10, 6)


def probe_margin_row(arm, n, pos_tol):
    """The reachable targets the position probe gives up with fewer attempts than its
    default (:data:`PROBE_MARGIN`): ``n`` near-limit targets in each of two draws (seeds 0
    and 7) and ``n`` uniform ones (seed 3), each given up when the search without the probe
    solves it and the search with the probe does not."""
    sets = [arm.pose(_hard_joints(arm, np.random.default_rng(s), n)) for s in (0, 7)]
    sets.append(arm.pose(arm.random_joints(np.random.default_rng(3), n)))
    solved, lost = 0, dict.fromkeys(PROBE_MARGIN, 0)
    for T in sets:
        off = fofly.ik.solve(arm, T, pos_tol=pos_tol, seed=1, position_probe=False)
        solved += int(off.success.sum())
        for P in PROBE_MARGIN:
            on = fofly.ik.solve(arm, T, pos_tol=pos_tol, seed=1, position_probe=P)
            lost[P] += int(np.sum(off.success & ~on.success))
    print(f"probe margin: {solved} reachable solved without the probe; given up with "
          f"{' / '.join(map(str, PROBE_MARGIN))} probe attempts: "
          f"{' / '.join(str(lost[P]) for P in PROBE_MARGIN)}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a short run (fewer targets)")
    ap.add_argument("--pk-targets", type=int, default=None, help="pk on the first N (all)")
    ap.add_argument("--pk-batch", type=int, default=1000, help="pk targets per solve call")
    ap.add_argument("--torch-threads", type=int, default=1, help="torch threads for pk")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved timing rounds (median)")
    ap.add_argument("--smoke", action="store_true", help="a tiny run: checks the script runs")
    args = ap.parse_args()
    torch.set_num_threads(args.torch_threads)
    n_main, n_hard = (500, 100) if args.quick else (10_000, 1_000)
    n_lat, n_multi = (20, 20) if args.quick else (200, 200)
    n_seeds, global_options = 50, dict(pop_size=20, max_iter=30)
    check_restarts = 3000  # position-only restarts that must all fail on an unreachable target
    n_probe = 300 if args.quick else 3000  # per set of the probe margin row
    if args.smoke:
        n_main, n_hard, n_lat, n_multi, n_seeds = SMOKE_SIZES
        args.pk_batch, args.rounds, global_options = SMOKE_PK_BATCH, 1, SMOKE_GLOBAL
        check_restarts = 50
        n_probe = 3
    n_pk = args.pk_targets or n_main
    print(f"targets {n_main} + hard {n_hard} per arm (seed 0); pk on the first {n_pk} "
          f"in batches of {args.pk_batch}; "
          f"latency over {n_lat} single targets; num_solutions=8 on {n_multi}; "
          f"probe margin on 3 x {n_probe}; "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE')!r}; "
          f"torch threads {torch.get_num_threads()}")  # fmt: skip
    print("tolerances: tight 1e-5 m / 1e-5 rad, loose 1e-3 m / 1e-2 rad; fofly seed 1, "
          "restarts default, max_iter default")  # fmt: skip
    t = time.perf_counter()
    warm = fofly.ik.solve("yumi-left", IK_TARGET, pos_tol=1e-2, seed=0)  # compiles (or loads)
    print(f"fofly engine {warm.settings['engine']!r} (warm-up {time.perf_counter() - t:.1f} s, "
          f"excluded); fofly, fofly[array] and rtb timed over {args.rounds} interleaved "
          "rounds (median); pk and fofly+hmfoa once")  # fmt: skip
    try:
        import roboticstoolbox  # noqa: F401

        have_rtb = True
    except ImportError:
        have_rtb = False
        print("roboticstoolbox-python is not installed: pip install -e '.[ik-bench]'")
    for name in sorted(robots.available()):
        arm = robots.make(name)
        rng = np.random.default_rng(0)
        sets = {
            "uniform": arm.pose(arm.random_joints(rng, n_main)),
            "hard": arm.pose(_hard_joints(arm, rng, n_hard)),
        }
        tight = (_tols(arm, 1e-5), 1e-5)
        loose = (_tols(arm, 1e-3), 1e-2)
        print(f"\n== {name} ({arm.dof} joints, {arm.length_unit}) ==")
        print(f"{'set':<8} {'solver':<22} {'ok 1e-5':>8} {'ok 1e-3':>8} {'viol':>5} "
              f"{'targets/s':>10}")  # fmt: skip
        for sname, T in sets.items():
            contenders = [
                ("fofly", lambda T=T, a=arm, t=tight: run_fofly(a, T, t)[:2]),
                (
                    "fofly[array]",
                    lambda T=T, a=arm, t=tight: run_fofly(a, T, t, engine="array")[:2],
                ),
                ("rtb ik_LM", lambda T=T, a=arm, t=tight: run_rtb(a, T, t)),
            ]
            if not have_rtb:
                contenders.pop()
            times = {name: [] for name, _ in contenders}
            answers = {}
            for _ in range(args.rounds):  # interleaved rounds; the median is quoted
                for name, fn in contenders:
                    q, dt = fn()
                    times[name].append(dt)
                    answers[name] = q
            rows = [(name, *_score(arm, answers[name], T, tight, loose),
                     len(T) / float(np.median(times[name]))) for name, _ in contenders]  # fmt: skip
            if sname == "hard":
                Th = T[: min(len(T), 200)]
                q, dt, _ = run_fofly(
                    arm, Th, tight, global_stage="hmfoa",
                    global_options=global_options,
                )  # fmt: skip
                rows.append((f"fofly+hmfoa[{len(Th)}]", *_score(arm, q, Th, tight, loose),
                             len(Th) / dt))  # fmt: skip
            Tp = T[:n_pk]
            q, dt = run_pk(arm, Tp, tight, args.pk_batch)
            rows.append((f"pk PseudoInverseIK[{len(Tp)}]", *_score(arm, q, Tp, tight, loose),
                         len(Tp) / dt))  # fmt: skip
            for r in rows:
                print(f"{sname:<8} {r[0]:<22} {r[1]:>8.2%} {r[2]:>8.2%} {r[3]:>5d} {r[4]:>10.0f}")
            base = dict((r[0], r[4]) for r in rows)
            ratios = [f"x{base['fofly'] / v:.1f} {k}" for k, v in base.items() if k != "fofly"]
            print(f"{sname:<8} fofly throughput: " + ", ".join(ratios))
        T = sets["uniform"]
        print(f"{'set':<8} {'solver':<22} {'ok 1e-5':>8} {'viol':>5} {'targets/s':>10}")
        Tpos = _turned(T[:1000], np.random.default_rng(1))
        run_position_only(arm, Tpos, tight[0], have_rtb)
        _one_target_latency(arm, T, n_lat, args.rounds, tight, have_rtb)
        med, p99 = _latency(
            lambda t, a=arm, p=tight[0]: fofly.ik.solve(a, t, pos_tol=p, seed=1, engine="array"),
            T, n_lat,
        )  # fmt: skip
        print(f"fofly[array] one target: median {med:.2f} ms, p99 {p99:.2f} ms")
        if not have_rtb:
            print("  rtb latency skipped: roboticstoolbox-python is not installed")
        num_solutions_row(arm, T[:n_multi], tight[0], args.rounds, branches=False)
        unreachable_row(arm, T[:n_multi], sets["hard"], tight[0], args.rounds, check_restarts)
        probe_margin_row(arm, n_probe, tight[0])
    print("\nUR5-like arms written for the benchmark (6 joints, metres):")
    for label, lim in (("±2pi", 2 * np.pi), ("±pi", np.pi)):
        arm = robots.from_urdf(_ur_like_urdf(lim), "tool0", name=f"ur-like {label}")
        rng = np.random.default_rng(0)
        Tu = arm.pose(arm.random_joints(rng, n_multi))
        print(f"== {arm.name} ==")
        num_solutions_row(arm, Tu, 1e-5, args.rounds, branches=True)
        Th = arm.pose(_hard_joints(arm, rng, n_hard))
        unreachable_row(arm, Tu, Th, 1e-5, args.rounds, check_restarts)
        probe_margin_row(arm, n_probe, 1e-5)
    arm = robots.make("yumi-left")
    problem = fofly.make("YuMiIK")
    fs, ts = [], []
    for seed in range(n_seeds):
        t = time.perf_counter()
        r = fofly.ik.solve(arm, IK_TARGET, pos_tol=1e-3, rot_tol=1e-6, seed=seed)
        q = fofly.ik.refine_paper_fitness(arm, r.joints[0, 0], IK_TARGET)
        ts.append(time.perf_counter() - t)
        fs.append(float(problem.evaluate(q)))
    fs = np.array(fs)
    print(f"\neq. 25 target: fitness <= 1.5e-10 in {int(np.sum(fs <= 1.5e-10))}/{n_seeds} seeds "
          f"(max {fs.max():.3g}, median {np.median(fs):.3g}); time per seed median "
          f"{np.median(ts) * 1e3:.1f} ms, max {max(ts) * 1e3:.1f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
