"""load_urdf reads what the file says or refuses it: malformed vectors, loops, and the side branches
of mimic joints that large industrial arms carry (balancing cylinders, parallelogram levers)."""

import re

import numpy as np
import pytest
import yourdfpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ik_env import forward_kinematics, load_urdf

# A 6R arm of the ROS-Industrial kind (base_link, link_1 .. link_6, tool0), numbers made up here.
CHAIN = [
    ("joint_1", "base_link", "link_1", "0 0 0.5", "0 0 0", "0 0 1"),
    ("joint_2", "link_1", "link_2", "0.3 0 0.2", "0 0 0", "0 1 0"),
    ("joint_3", "link_2", "link_3", "0 0 1.1", "0 0 0", "0 -1 0"),
    ("joint_4", "link_3", "link_4", "0 0 0.25", "0 0 0", "-1 0 0"),
    ("joint_5", "link_4", "link_5", "1.3 0 0", "0 0 0", "0 -1 0"),
    ("joint_6", "link_5", "link_6", "0.3 0 0", "0 0 0", "-1 0 0"),
]


def _joint(name, parent, child, xyz, rpy, axis, kind="revolute", extra=""):
    limit = '<limit lower="-3" upper="3" effort="0" velocity="1"/>' if kind == "revolute" else ""
    axis_element = "" if kind == "fixed" else f'<axis xyz="{axis}"/>'
    return (
        f'<joint name="{name}" type="{kind}"><origin xyz="{xyz}" rpy="{rpy}"/><parent link="{parent}"/>'
        f'<child link="{child}"/>{axis_element}{limit}{extra}</joint>'
    )


def _urdf(joints, extra_links=()):
    links = {"base_link", "tool0", *extra_links}
    for joint in joints:
        links.update(re.findall(r'link="([^"]+)"', joint))
    body = "".join(f'<link name="{link}"/>' for link in sorted(links))
    return f'<?xml version="1.0"?><robot name="synthetic">{body}{"".join(joints)}</robot>'


def _arm(chain=CHAIN, side=()):
    joints = [_joint(*joint) for joint in chain]
    joints.append(_joint("joint_6-tool0", "link_6", "tool0", "0.1 0 0", "0 1.5707963267948966 0", "", "fixed"))
    return _urdf(joints + list(side))


def _write(tmp_path, text, name="arm.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _mimic(name, parent, child, of, multiplier, xyz="0 0 0", kind="continuous"):
    return _joint(name, parent, child, xyz, "0 0 0", "0 1 0", kind, f'<mimic joint="{of}" multiplier="{multiplier}"/>')


# The side structures of large arms: a lever pair mimicking joint 3 on links 2 and 3 (a parallelogram),
# a balancing cylinder and its piston mimicking joint 2, one nested below the other, with a fixed
# link at the end; revolute mimics with limits as well as continuous ones.
SIDE_BRANCHES = [
    _mimic("lever_a", "link_2", "lever_a_link", "joint_3", 1.0),
    _mimic("lever_b", "link_3", "lever_b_link", "joint_3", -1.0, xyz="-0.2 0 0"),
    _mimic("cylinder", "link_1", "cylinder_link", "joint_2", -0.2, xyz="-0.3 0 -0.1", kind="revolute"),
    _mimic("piston", "cylinder_link", "piston_link", "joint_2", -1.2, xyz="0.4 0 0"),
    _joint("piston_cap", "piston_link", "piston_cap_link", "0.1 0 0", "0 0 0", "", "fixed"),
    _joint("forklift_pockets", "link_1", "pockets", "0 0 -0.4", "0 0 0", "", "fixed"),
]


def _scene_poses(path, q):
    """The tool0 poses (n, 4, 4) in base_link of yourdfpy's own scene of the whole file, mimics included."""
    scene = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    assert scene.actuated_joint_names == [f"joint_{i}" for i in range(1, 7)]  # the mimics follow
    poses = []
    for row in q:
        scene.update_cfg(row)
        poses.append(scene.get_transform("tool0", "base_link"))
    return np.array(poses)


def _assert_chain_matches_scene(path, arm, q):
    expected = _scene_poses(path, q)
    pose = forward_kinematics(arm, q)
    np.testing.assert_allclose(pose.position, expected[:, :3, 3], atol=1e-12)
    np.testing.assert_allclose(pose.rotation, expected[:, :3, :3], atol=1e-12)


def test_side_branches_of_mimic_and_fixed_joints_are_left_out_and_the_chain_is_the_files(tmp_path, rng):
    """Refused before ('joint lever_a moves off it'); ABB IRB 2400/6600/6700, FANUC M-900iA/iB have such branches."""
    path = _write(tmp_path, _arm(side=SIDE_BRANCHES))
    arm = load_urdf(path)
    assert arm.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    _assert_chain_matches_scene(path, arm, rng.uniform(-3.0, 3.0, size=(20, 6)))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    origins=st.lists(st.tuples(*[st.floats(-1.0, 1.0)] * 3, *[st.floats(-3.1, 3.1)] * 3), min_size=6, max_size=6),
    continuous=st.lists(st.booleans(), min_size=6, max_size=6),
    # trimesh's scene graph stores a joint transform within 1e-8 of the identity as the identity: joint
    # angles 1e-9 from 0 would be yourdfpy's rounding, not the loader's.
    q=st.lists(st.floats(0.01, 3.0) | st.floats(-3.0, -0.01), min_size=6, max_size=6),
)
def test_any_chain_with_mimic_branches_has_the_fk_of_its_file(tmp_path, origins, continuous, q):
    """Random origins, continuous or revolute joints, the side branches of every kind attached."""
    chain = [
        (name, parent, child, " ".join(f"{x!r}" for x in o[:3]), " ".join(f"{x!r}" for x in o[3:]), axis)
        for (name, parent, child, _, _, axis), o in zip(CHAIN, origins, strict=True)
    ]
    joints = [
        _joint(*joint, kind="continuous" if free else "revolute") for joint, free in zip(chain, continuous, strict=True)
    ]
    joints.append(_joint("joint_6-tool0", "link_6", "tool0", "0.1 0 0", "0 1.5707963267948966 0", "", "fixed"))
    path = _write(tmp_path, _urdf(joints + SIDE_BRANCHES))
    arm = load_urdf(path)
    limits = np.where(np.array(continuous)[:, None], [-np.pi, np.pi], [-3.0, 3.0])
    np.testing.assert_array_equal(arm.joint_limits, limits)  # continuous: one full turn
    _assert_chain_matches_scene(path, arm, np.array([q]))


def test_a_branch_with_a_free_joint_below_a_mimic_is_still_refused(tmp_path):
    side = [*SIDE_BRANCHES, _joint("camera_pan", "lever_a_link", "camera", "0 0 0", "0 0 0", "0 0 1")]
    with pytest.raises(ValueError, match="branches at link 'link_2': joint 'camera_pan' moves off it"):
        load_urdf(_write(tmp_path, _arm(side=side)))


def test_a_mimic_joint_on_the_chain_is_still_refused(tmp_path):
    joints = [_joint(*joint) for joint in CHAIN[:3]]
    joints.append(_joint(*CHAIN[3], extra='<mimic joint="joint_3" multiplier="1"/>'))
    joints += [_joint(*joint) for joint in CHAIN[4:]]
    joints.append(_joint("joint_6-tool0", "link_6", "tool0", "0 0 0", "0 0 0", "", "fixed"))
    with pytest.raises(ValueError, match="joint 'joint_4' mimics 'joint_3'; a 6R arm has 6 free joints"):
        load_urdf(_write(tmp_path, _urdf(joints)), tip_link="tool0")


@pytest.mark.parametrize(
    ("tag", "attribute", "text"),
    [
        ("origin", "xyz", "0 0 0.705 0 1.57 0"),  # a rotation written into the translation
        ("origin", "xyz", "0 0.705"),
        ("origin", "rpy", "0 1.57"),
        ("origin", "rpy", "0 0 0 1"),
        ("origin", "xyz", "0 0 abc"),
        ("origin", "rpy", "nan 0 0"),
        ("origin", "xyz", "1_0 0 0"),
        ("axis", "xyz", "0 1 0 0"),
        ("axis", "xyz", "0 y 0"),
        ("axis", "xyz", ""),
    ],
)
def test_an_origin_or_axis_of_other_than_three_numbers_names_the_joint(tmp_path, tag, attribute, text):
    chain = list(CHAIN)
    name, parent, child, xyz, rpy, axis = chain[2]
    values = {("origin", "xyz"): xyz, ("origin", "rpy"): rpy, ("axis", "xyz"): axis} | {(tag, attribute): text}
    chain[2] = (name, parent, child, values["origin", "xyz"], values["origin", "rpy"], values["axis", "xyz"])
    with pytest.raises(ValueError, match=rf"joint 'joint_3' .*has <{tag} {attribute}='{text}'>; expected 3 numbers"):
        load_urdf(_write(tmp_path, _arm(chain)))


_WORD = st.text(alphabet="0123456789.eE+-_xna", min_size=1, max_size=6)
# Origins within the 100 m bound of every description; an axis needs no unit length, nor a small one.
_NUMBERS = {"origin": st.floats(-50.0, 50.0), "axis": st.floats(-50.0, 50.0) | st.floats(min_value=1e100)}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.sampled_from([("origin", "xyz"), ("origin", "rpy"), ("axis", "xyz")]), data=st.data())
def test_a_joint_vector_is_read_exactly_or_refused(tmp_path, where, data):
    words = data.draw(st.lists(_NUMBERS[where[0]].map(repr) | _WORD, max_size=7), label="words")
    """Never the first three of more numbers, never a word read as a number by accident."""
    chain = list(CHAIN)
    name, parent, child, xyz, rpy, axis = chain[1]
    values = {("origin", "xyz"): xyz, ("origin", "rpy"): rpy, ("axis", "xyz"): axis} | {where: " ".join(words)}
    chain[1] = (name, parent, child, values["origin", "xyz"], values["origin", "rpy"], values["axis", "xyz"])
    path = _write(tmp_path, _arm(chain))
    try:
        numbers = [float(word) for word in words]
        readable = len(words) == 3 and "_" not in "".join(words) and all(np.isfinite(numbers))
    except ValueError:
        readable = False
    if readable and where == ("axis", "xyz") and not np.any(numbers):
        readable = False  # three numbers, but no direction
    if not readable:
        with pytest.raises(ValueError, match="joint_2"):
            load_urdf(path)
        return
    if where == ("origin", "xyz") and np.max(np.abs(numbers)) > 100.0:
        with pytest.raises(ValueError, match="beyond the 100 m bound"):  # read, then refused as every description
            load_urdf(path)
        return
    arm = load_urdf(path)
    if where == ("origin", "xyz"):
        np.testing.assert_array_equal(arm.origins[1][:3, 3], numbers)
    elif where == ("axis", "xyz"):
        direction = np.array(numbers) / np.max(np.abs(numbers))  # scaled first: (0, 0, 1e200) squared overflows
        np.testing.assert_allclose(arm.axes[1], direction / np.linalg.norm(direction))


@pytest.mark.parametrize(
    ("joints", "match"),
    [
        (
            [("a_to_b", "link_a", "link_b"), ("b_to_a", "link_b", "link_a")],
            r"kinematic loop \(child to parent\): link 'link_a' -> joint 'b_to_a' -> link 'link_b' -> joint 'a_to_b' "
            "-> link 'link_a'",
        ),
        ([("base", "base_link", "link_a"), ("self", "link_b", "link_b")], "joint 'self' makes link 'link_b' its own"),
        (
            [("one", "base_link", "link_a"), ("two", "link_a", "link_b"), ("back", "link_b", "link_a")],
            "link 'link_a' in .* is the child of two joints, 'one' and 'back'; a URDF is a tree",
        ),
        ([("one", "base_link", "link_a"), ("two", "link_a", "nowhere")], "joint 'two' .*names child link 'nowhere'"),
    ],
)
@pytest.mark.parametrize("base_link", [None, "link_a"])
def test_a_kinematic_loop_is_refused_not_walked_forever(tmp_path, joints, match, base_link):
    """A -> B -> A and a self-parented link made load_urdf loop with memory growing."""
    text = _urdf(
        [_joint(name, parent, child, "0 0 0.1", "0 0 0", "0 0 1") for name, parent, child in joints],
        extra_links=("link_a", "link_b"),
    ).replace('<link name="nowhere"/>', "")
    with pytest.raises(ValueError, match=match):
        load_urdf(_write(tmp_path, text), base_link=base_link)
