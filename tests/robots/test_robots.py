"""Robot models: URDF and DH sources, the registry, the example plugin, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

import fofly.robots as robots
from fofly.paper import YUMI_LEFT_DH
from fofly.registry import PluginConflictError
from fofly.robots import URDFError, from_dh, from_urdf

TWO_LINK_DH = [(0.0, 0.0, 0.3, 0.0, -2.6, 2.6), (0.0, 0.0, 0.25, 0.0, -2.8, 2.8)]


def _urdf(joints: str, links: tuple[str, ...] = ("a", "b", "c")) -> str:
    body = "".join(f'<link name="{n}"/>' for n in links)
    return f'<robot name="t">{body}{joints}</robot>'


def _joint(name, parent, child, jtype="revolute", limit='lower="-1" upper="1"', extra=""):
    lim = f"<limit {limit} effort='1' velocity='1'/>" if limit is not None else ""
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<axis xyz="0 0 1"/>{lim}{extra}</joint>'
    )


GOOD = _urdf(_joint("j1", "a", "b") + _joint("j2", "b", "c"))


def _yumi_fixed_joint_urdf() -> str:
    """The YuMi arm written independently: each DH factor of eq. 1 as its own fixed joint."""
    links, joints = ['<link name="base"/>'], []
    parent = "base"
    for i, (d, off, a, alpha, lo, up) in enumerate(YUMI_LEFT_DH):
        names = [f"q{i}", f"off{i}", f"d{i}", f"a{i}"]
        links += [f'<link name="{n}"/>' for n in names]
        off_r, al_r = math.radians(off), math.radians(alpha)
        joints.append(
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="q{i}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{math.radians(lo)!r}" upper="{math.radians(up)!r}" effort="1" '
            f'velocity="1"/></joint>'
        )
        for p, c, xyz, rpy in (
            (f"q{i}", f"off{i}", "0 0 0", f"0 0 {off_r!r}"),
            (f"off{i}", f"d{i}", f"0 0 {d!r}", "0 0 0"),
            (f"d{i}", f"a{i}", f"{a!r} 0 0", f"{al_r!r} 0 0"),
        ):
            joints.append(
                f'<joint name="{c}_fixed" type="fixed"><parent link="{p}"/><child link="{c}"/>'
                f'<origin xyz="{xyz}" rpy="{rpy}"/></joint>'
            )
        parent = f"a{i}"
    return '<robot name="yumi-fixed">' + "".join(links + joints) + "</robot>"


# -- sources ---------------------------------------------------------------------------------
def test_yumi_left_is_table1_in_radians():
    arm = robots.make("yumi-left")
    assert arm.dof == 7 and arm.length_unit == "mm" and arm.mm_per_unit == 1.0
    assert arm.end_link == "tool" and arm.root_link == "base_link"
    table = np.array(YUMI_LEFT_DH, dtype=float)
    np.testing.assert_array_equal(arm.lower, np.deg2rad(table[:, 4]))
    np.testing.assert_array_equal(arm.upper, np.deg2rad(table[:, 5]))
    assert arm.joint_names == tuple(f"joint_{i}" for i in range(1, 8))
    assert arm.chain.dtype == torch.float64
    assert not arm.lower.flags.writeable


def test_urdf_string_and_dh_table_give_the_same_fk():
    arm = robots.make("yumi-left")
    other = from_urdf(_yumi_fixed_joint_urdf(), "a6", length_unit="mm")
    q = arm.random_joints(np.random.default_rng(0), 500)
    assert other.dof == 7
    np.testing.assert_allclose(other.fk(q), arm.fk(q), rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        other.fk_reference(q).numpy(), arm.fk_reference(q).numpy(), rtol=0, atol=1e-9
    )


def test_plugin_urdf_file_equals_its_dh_table(example_plugin):
    arm = robots.make("two-link")
    dh = from_dh(TWO_LINK_DH)
    q = arm.random_joints(np.random.default_rng(1), 300)
    np.testing.assert_allclose(arm.fk(q), dh.fk(q), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(arm.lower, dh.lower)


def test_to_urdf_round_trips_exactly_and_scales():
    arm = robots.make("yumi-left")
    again = from_urdf(arm.to_urdf(), "tool", length_unit="mm")
    q = arm.random_joints(np.random.default_rng(2), 100)
    np.testing.assert_array_equal(again.fk(q), arm.fk(q))
    metres = from_urdf(arm.to_urdf(length_scale=1e-3), "tool", length_unit="m")
    np.testing.assert_allclose(metres.fk(q)[..., :3, 3] * 1e3, arm.fk(q)[..., :3, 3], atol=1e-9)
    np.testing.assert_allclose(metres.fk(q)[..., :3, :3], arm.fk(q)[..., :3, :3], atol=1e-15)
    assert "<!DOCTYPE" not in arm.to_urdf() and "mm" in arm.to_urdf()
    with pytest.raises(ValueError, match="length_scale"):
        arm.to_urdf(length_scale=0)


def test_dh_to_urdf_text_is_what_from_dh_reads():
    text = robots.dh_to_urdf(YUMI_LEFT_DH, degrees=True, length_unit="mm")
    assert text.count('type="revolute"') == 7 and 'type="fixed"' in text
    a = from_urdf(text, "tool", length_unit="mm")
    b = from_dh(YUMI_LEFT_DH, degrees=True, length_unit="mm")
    q = a.random_joints(np.random.default_rng(3), 50)
    np.testing.assert_array_equal(a.fk(q), b.fk(q))


def test_urdf_from_a_file(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(GOOD)
    for src in (path, str(path), GOOD.encode()):
        r = from_urdf(src, "c")
        assert r.joint_names == ("j1", "j2")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        from_urdf(tmp_path / "missing.urdf", "c")
    with pytest.raises(TypeError, match="URDF text or a file path"):
        from_urdf(3.0, "c")


def test_branches_off_the_path_are_ignored_and_root_link_is_honoured():
    text = _urdf(
        _joint("j1", "a", "b") + _joint("j2", "b", "c") + _joint("finger", "b", "d"),
        links=("a", "b", "c", "d"),
    )
    r = from_urdf(text, "c")
    assert r.joint_names == ("j1", "j2") and r.root_link == "a"
    sub = from_urdf(text, "c", root_link="b")
    assert sub.joint_names == ("j2",) and sub.root_link == "b"
    with pytest.raises(URDFError, match="not below link 'd'"):
        from_urdf(text, "c", root_link="d")


def test_prismatic_and_tilted_axes_follow_pytorch_kinematics():
    text = _urdf(
        '<joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>'
        '<origin xyz="0.1 -0.2 0.3" rpy="0.4 -0.5 0.6"/><axis xyz="1 2 2"/>'
        '<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>'
        '<joint name="turn" type="revolute"><parent link="b"/><child link="c"/>'
        '<origin xyz="0.2 0.1 0" rpy="1.1 0.2 -0.7"/><axis xyz="0.3 -0.4 0.5"/>'
        '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
    )
    r = from_urdf(text, "c")
    q = r.random_joints(np.random.default_rng(4), 400)
    np.testing.assert_allclose(r.fk(q), r.fk_reference(q).numpy(), rtol=0, atol=1e-12)
    # a pure slide moves the end along the unit axis (1, 2, 2)/3 rotated into the base frame
    q0 = np.array([[0.0, 0.0], [0.3, 0.0]])
    d = r.fk(q0)[1, :3, 3] - r.fk(q0)[0, :3, 3]
    assert math.isclose(float(np.linalg.norm(d)), 0.3, abs_tol=1e-15)


# -- registry ----------------------------------------------------------------------------
def test_registry_lists_builtins_without_importing():
    info = robots.available()["yumi-left"]
    assert info.dist == "fofly" and info.value == "fofly.robots.yumi:yumi_left"
    assert "yumi-left" in robots.REGISTRY.names()
    assert robots.REGISTRY.group == "fofly.robots"


def test_registry_runtime_registration_and_bad_factories():
    robots.register("tiny-arm", lambda: from_dh(TWO_LINK_DH, name="tiny"))
    try:
        assert robots.make("tiny-arm").name == "tiny"
        assert robots.resolve("TINY-ARM").dof == 2
        with pytest.raises(PluginConflictError, match="already registered"):
            robots.register("tiny-arm", lambda: None)
    finally:
        robots.unregister("tiny-arm")
    robots.register("not-a-robot", lambda: "arm")
    try:
        with pytest.raises(TypeError, match=r"returned str, expected a fofly\.robots\.Robot"):
            robots.make("not-a-robot")
    finally:
        robots.unregister("not-a-robot")
    ready = from_dh(TWO_LINK_DH)
    robots.register("ready", ready)
    try:
        assert robots.make("ready") is ready
        with pytest.raises(TypeError, match="takes no arguments"):
            robots.make("ready", scale=2)
    finally:
        robots.unregister("ready")
    with pytest.raises(KeyError, match=r"unknown robot 'no-such-arm'; known: .*yumi-left"):
        robots.make("no-such-arm")
    with pytest.raises(TypeError, match=r"registered name or a fofly\.robots\.Robot"):
        robots.resolve(42)


def test_example_plugin_robot_is_found_through_its_entry_point(example_plugin):
    info = robots.available()["two-link"]
    assert info.dist == example_plugin["name"] == "fofly-example-plugin"
    assert info.value == "fofly_example_plugin.robot:two_link"
    arm = robots.make("two-link")
    assert arm.name == "two-link" and arm.dof == 2 and arm.end_link == "tip"
    assert arm.length_unit == "m" and arm.mm_per_unit == 1000.0
    np.testing.assert_allclose(arm.fk([0.0, 0.0])[:3, 3], [0.55, 0.0, 0.0], atol=1e-15)


# -- bad input -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "end", "match"),
    [
        ("<robot><link name='a'>", "a", "does not parse as XML"),
        ("not xml at all <", "a", "does not exist"),  # not text: taken as a path
        ("<robot>&unknown;</robot>", "a", "does not parse as XML"),
        (
            '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;">]>'
            "<robot>&b;</robot>",
            "a",
            "DTD or entities",
        ),
        (
            '<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot>&x;</robot>',
            "a",
            "DTD or entities",
        ),
        ("<model name='x'/>", "a", "root element must be <robot>"),
        (GOOD, "tool", r"no link named 'tool'; the URDF's links are \['a', 'b', 'c'\]"),
        (
            _urdf(_joint("j1", "a", "c") + _joint("j2", "b", "c")),
            "c",
            "not a serial chain: link 'c' is the child of two joints, 'j1' and 'j2'",
        ),
        (
            _urdf(_joint("j1", "a", "b") + _joint("j2", "b", "c") + _joint("j3", "c", "a")),
            "c",
            "not a serial chain: the joints through link .* form a loop",
        ),
        (_urdf(_joint("j1", "a", "b", limit=None)), "b", "'j1' \\(revolute\\) has no limits"),
        (_urdf(_joint("j1", "a", "b", limit='upper="1"')), "b", "has no limits"),
        (
            _urdf(_joint("j1", "a", "b", limit='lower="1" upper="-1"')),
            "b",
            "lower limit 1.0 >= upper limit -1.0",
        ),
        (_urdf(_joint("j1", "a", "b", limit='lower="x" upper="1"')), "b", "lower limit must be a"),
        (_urdf(_joint("j1", "a", "b", limit='lower="nan" upper="1"')), "b", "must be finite"),
        (_urdf(_joint("j1", "a", "b", "floating", None)), "b", "floating: only revolute"),
        (_urdf(_joint("j1", "a", "b", "ball")), "b", "type 'ball'; expected one of"),
        (_urdf(_joint("j1", "a", "z")), "b", "refers to link 'z', which is not defined"),
        (
            _urdf(_joint("j1", "a", "b", extra='<mimic joint="j0"/>')),
            "b",
            "mimics another joint",
        ),
        (
            _urdf(_joint("j1", "a", "b").replace('xyz="0 0 1"', 'xyz="0 0 0"')),
            "b",
            "zero axis",
        ),
        (
            _urdf(_joint("j1", "a", "b").replace('xyz="0 0 1"', 'xyz="0 1"')),
            "b",
            "axis must be 3 finite numbers",
        ),
        (_urdf(_joint("j1", "a", "b") + _joint("j1", "b", "c")), "c", r"\['j1'\] appear more"),
        (_urdf("", links=("a", "a")), "a", r"link name\(s\) \['a'\] appear more than once"),
        (_urdf(_joint("j1", "a", "b", "fixed", None)), "b", "has no movable joint"),
    ],
)
def test_bad_urdf_is_a_clear_error(text, end, match):
    with pytest.raises((URDFError, FileNotFoundError), match=match):
        from_urdf(text, end)


def test_urdf_errors_are_value_errors_and_end_link_is_checked():
    assert issubclass(URDFError, ValueError)
    with pytest.raises(TypeError, match="end_link must be a non-empty link name"):
        from_urdf(GOOD, "")
    with pytest.raises(ValueError, match="length_unit must be one of"):
        from_urdf(GOOD, "c", length_unit="inch")


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ([[0, 0, 1, 0, -1]], r"shape \(n_joints, 6\)"),
        ([], r"shape \(n_joints, 6\)"),
        ([[0, 0, 1, 0, -1, float("inf")]], "row 0 column 'upper' is inf"),
        ([[0, 0, 1, 0, 1, -1]], "DH row 0: lower limit 1.0 must be < upper limit -1.0"),
        ([["a", 0, 1, 0, -1, 1]], "must be numeric rows"),
    ],
)
def test_bad_dh_table_is_a_clear_error(table, match):
    with pytest.raises(ValueError, match=match):
        from_dh(table)


def test_fk_checks_the_joint_axis():
    arm = robots.make("yumi-left")
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 7\) for yumi-left"):
        arm.fk(np.zeros(6))
    with pytest.raises(TypeError, match="rng must be a numpy Generator"):
        arm.random_joints(0)


def test_numpy_work_and_the_compiled_and_numpy_ik_engines_never_import_torch():
    import os
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import numpy as np\n"
        "import fofly.ik, fofly.robots as robots\n"
        "arm = robots.make('franka-panda')\n"
        "q = np.full(7, 0.3)\n"
        "arm.jacobian(q); arm.pose_error(q, arm.fk(q))\n"
        "for engine in ('numba', 'array'):\n"
        "    assert fofly.ik.solve(arm, arm.fk(q), engine=engine, seed=0).success.all()\n"
        "print('torch' in sys.modules)\n"
        "arm.chain\n"
        "print('torch' in sys.modules)\n"
    )
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["False", "True"]  # the chain brings torch, on first use
