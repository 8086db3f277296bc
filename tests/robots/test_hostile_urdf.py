"""Hostile URDFs (issue 10, item 10): linear duplicate checks, long chains without
RecursionError, extreme axes, cycles whatever the root link, BOMs and declared encodings,
and error messages that quote only an excerpt of the input."""

from __future__ import annotations

import copy
import time

import numpy as np
import pytest
import torch

from fofly.robots import URDFError, from_dh, from_urdf
from fofly.robots.dh import MAX_DH_ROWS
from fofly.robots.urdf import MAX_CHAIN_JOINTS, parse_urdf


def _joint(name, parent, child, axis="0 0 1", jtype="revolute"):
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="{axis}"/>'
        f'<limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
    )


def _urdf(joints, links=("a", "b", "c"), name="t", head=""):
    body = "".join(f'<link name="{n}"/>' for n in links)
    return f'{head}<robot name="{name}">{body}{"".join(joints)}</robot>'


def _serial(n, prefix="l"):
    links = [f"{prefix}{i}" for i in range(n + 1)]
    joints = [_joint(f"j{i}", links[i], links[i + 1]) for i in range(n)]
    return _urdf(joints, links), links[-1]


Q = np.random.default_rng(0).uniform(-2, 2, (5, 2))


def _fk(axis):
    arm = from_urdf(_urdf([_joint("j1", "a", "b", axis), _joint("j2", "b", "c")]), "c")
    return arm, arm.fk(Q)


class TestScaling:
    @staticmethod
    def _best_parse_time(n_links):
        links = [f"link_{i}" for i in range(n_links)] + ["link_0"]  # one duplicate, at the end
        text = _urdf([], links)
        best = np.inf
        for _ in range(7):  # the best of 7: a loaded machine stalls some of them
            t0 = time.perf_counter()
            with pytest.raises(URDFError, match=r"link name\(s\) \['link_0'\] appear more"):
                parse_urdf(text, "link_1")
            best = min(best, time.perf_counter() - t0)
        return best

    def test_the_duplicate_name_check_is_linear(self):
        # before: quadratic (30k links + 1 duplicate took 10.6 s; 16k about 3 s here)
        small, big = self._best_parse_time(2000), self._best_parse_time(16000)
        assert big < 1.0
        assert big / small < 24  # 8x the links: linear 8, quadratic 64

    def test_a_dh_table_of_200_rows_builds_and_matches_pytorch_kinematics(self):
        rng = np.random.default_rng(1)
        dh = np.column_stack(
            [
                rng.uniform(0, 0.1, 200),
                rng.uniform(-1, 1, 200),
                rng.uniform(0, 0.1, 200),
                rng.uniform(-1, 1, 200),
                np.full(200, -1.0),
                np.full(200, 1.0),
            ]
        )
        arm = from_dh(dh)  # before: RecursionError (pytorch-kinematics' deep copies)
        assert arm.dof == 200
        q = rng.uniform(-1, 1, (3, 200))
        ref = arm.fk_reference(q).numpy()
        np.testing.assert_allclose(arm.fk(q), ref, rtol=0, atol=1e-12)
        # the chain still deep-copies as a full, independent copy (iteratively)
        twin = copy.deepcopy(arm.chain)
        assert twin._root is not arm.chain._root
        again = twin.forward_kinematics(torch.as_tensor(q)).get_matrix().numpy()
        np.testing.assert_array_equal(again, ref)
        frames, f = 0, twin._root
        while f.children:
            (f,) = f.children
            frames += 1
        assert frames == 201  # 200 joints and the fixed tool joint

    def test_a_chain_longer_than_the_limit_is_a_clear_error(self):
        text, end = _serial(MAX_CHAIN_JOINTS + 1)
        with pytest.raises(URDFError, match=f"{MAX_CHAIN_JOINTS + 1} joints; .* at most"):
            parse_urdf(text, end)
        dh = np.tile([0.0, 0.0, 0.1, 0.0, -1.0, 1.0], (MAX_DH_ROWS + 1, 1))
        with pytest.raises(ValueError, match=f"{MAX_DH_ROWS + 1} rows; .* at most {MAX_DH_ROWS}"):
            from_dh(dh)


class TestAxes:
    @pytest.mark.parametrize("scale", [1e155, 1e-160, 5e-324, 1e300])
    def test_an_extreme_axis_length_gives_the_unit_axis(self, scale):
        arm, got = _fk(f"0 0 {scale!r}")
        _, expected = _fk("0 0 1")
        np.testing.assert_array_equal(got, expected)  # exactly the unit z axis
        axis = arm.chain.find_frame("b").joint.axis
        assert torch.equal(axis, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))

    @pytest.mark.parametrize("scale", [1e155, 1e-160])
    def test_an_oblique_extreme_axis_is_normalised(self, scale):
        arm, got = _fk(f"{scale!r} {-2 * scale!r} {2 * scale!r}")
        _, expected = _fk("1 -2 2")
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
        axis = arm.chain.find_frame("b").joint.axis.numpy()
        np.testing.assert_allclose(axis, [1 / 3, -2 / 3, 2 / 3], rtol=0, atol=1e-16)

    def test_an_ordinary_axis_is_left_exactly_as_written(self):
        spec = parse_urdf(_urdf([_joint("j1", "a", "b", "0.3 0.4 0.5")]), "b")
        assert spec.joints[0].axis == (0.3, 0.4, 0.5)

    def test_a_zero_axis_is_refused(self):
        with pytest.raises(URDFError, match="'j1' has a zero axis"):
            parse_urdf(_urdf([_joint("j1", "a", "b", "0 0 -0.0")]), "b")


class TestCycles:
    def test_a_cycle_is_refused_even_below_the_given_root_link(self):
        loop = [_joint("j1", "a", "b"), _joint("j2", "b", "c"), _joint("j3", "c", "a")]
        for root in (None, "b"):
            with pytest.raises(URDFError, match="form a loop"):
                parse_urdf(_urdf(loop), "c", root_link=root)

    def test_a_cycle_off_the_path_is_refused(self):
        joints = [_joint("j1", "a", "b"), _joint("j2", "c", "d"), _joint("j3", "d", "c")]
        with pytest.raises(URDFError, match="form a loop"):
            parse_urdf(_urdf(joints, ("a", "b", "c", "d")), "b", root_link="a")


class TestEncodings:
    LINKS = ("base_é", "mid_ß", "outil_é")
    DOC = _urdf(
        [_joint("j1", "base_é", "mid_ß"), _joint("j2", "mid_ß", "outil_é")],
        LINKS,
        name="bras_é",
    )

    @pytest.mark.parametrize("bom", ["\ufeff", "\ufeff\n  "])
    def test_a_bom_prefixed_string_is_urdf_text(self, bom):
        arm = from_urdf(bom + self.DOC, "outil_é")
        assert arm.name == "bras_é" and arm.dof == 2

    @pytest.mark.parametrize("encoding", ["UTF-16", "latin-1", "ISO-8859-1", "utf-8-sig"])
    def test_declared_encodings_are_honoured_for_bytes_and_files(self, encoding, tmp_path):
        decl = f'<?xml version="1.0" encoding="{encoding.removesuffix("-sig")}"?>\n'
        raw = (decl + self.DOC).encode(encoding)
        path = tmp_path / "arm.urdf"
        path.write_bytes(raw)
        for source in (raw, path, str(path)):
            arm = from_urdf(source, "outil_é")
            assert (arm.name, arm.root_link, arm.dof) == ("bras_é", "base_é", 2)

    def test_defusedxml_still_refuses_entities_in_utf16(self):
        bomb = '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE r [<!ENTITY a "x">]><robot/>'
        with pytest.raises(URDFError, match="DTD or entities"):
            from_urdf(bomb.encode("UTF-16"), "a")

    def test_an_undecodable_declaration_is_a_urdf_error(self):
        doc = '<?xml version="1.0" encoding="utf-16-le"?>' + self.DOC
        with pytest.raises(URDFError, match="cannot be decoded"):
            from_urdf(doc.encode("utf-16-le"), "outil_é")


class TestShortMessages:
    LIMIT = 400

    def _message(self, source, end="b", exc=(URDFError, FileNotFoundError)):
        with pytest.raises(exc) as err:
            from_urdf(source, end)
        return str(err.value)

    def test_a_huge_non_urdf_string_is_not_echoed(self):
        msg = self._message("x" * 7_000_000)
        assert len(msg) < self.LIMIT and "7000000 characters" in msg

    def test_a_huge_attribute_is_not_echoed(self):
        msg = self._message(_urdf([_joint("j1", "a", "b", "1 " * 1_000_000)]))
        assert len(msg) < self.LIMIT and "axis must be 3 finite numbers" in msg

    def test_a_huge_name_is_not_echoed(self):
        name = "n" * 1_000_000
        msg = self._message(_urdf([], ("a", name, name)))
        assert len(msg) < self.LIMIT and "appear more than once" in msg

    def test_thousands_of_links_are_not_all_listed(self):
        text, _ = _serial(3)
        text = text.replace("</robot>", "".join(f'<link name="x{i}"/>' for i in range(30000)))
        msg = self._message(text + "</robot>", end="nowhere")
        assert len(msg) < self.LIMIT and "no link named 'nowhere'" in msg
        assert "and 29994 more" in msg
