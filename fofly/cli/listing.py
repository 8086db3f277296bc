"""``fofly list``: the registered problems, algorithms and robots."""

from __future__ import annotations

import argparse


def _cmd_list(args: argparse.Namespace) -> int:
    import fofly

    print("problems (gymnasium ids):")
    for env_id in fofly.envs.problem_ids():
        print(f"  {env_id}")
    for title, reg in (("algorithms", fofly.algorithms.REGISTRY), ("robots", _robots())):
        if reg is None:
            continue
        print(f"{title} (entry-point group {reg.group}):")
        for name, info in reg.available().items():
            status = "" if info.status in ("available", "loaded") else f"  [{info.status}]"
            print(f"  {name:<14} {info.dist}{status}")
            if info.error and info.status != "available":
                print(f"      {info.error}")
    return 0


def _robots():
    try:
        from fofly.robots import REGISTRY
    except ImportError:
        return None
    return REGISTRY


def add_parser(sub) -> None:
    p = sub.add_parser("list", help="show the registered problems, algorithms and robots")
    p.set_defaults(func=_cmd_list)
