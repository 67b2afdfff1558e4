"""The referee (`euroc_sim.referee`): its rules on plain contacts, and in the physics of a
`Simulation`: self-contact, the arm against the mast, a finger pushing an object, a held
object carried into a hidden wall, a grip and a set-down; and the scene's friction.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from sim_helpers import down, grasp, move_tcp, read_log, scene, set_gripper, tmp_scene

from euroc_description import robot
from euroc_description.poses import pose_to_matrix
from euroc_sim.referee import FINGER_LINKS, ROBOT, Contact, Referee, classify, self_exemptions
from euroc_sim.scenes import SceneLibrary

LEFT, RIGHT = sorted(FINGER_LINKS)
JOINTS = [("a", "b", "revolute"), ("b", "c", "fixed"), ("c", "d", "revolute")]
JOINTS += [("d", "e", "revolute"), ("e", "f", "revolute")]
EXEMPT = self_exemptions(JOINTS, solid={"a", "b", "c", "d", "f"})


def robot_on(link, body, kind, depth=0.001) -> Contact:
    return Contact(ROBOT, link, body, "", kind, depth)


# --- the rules on plain contacts ----------------------------------------------------------


def test_self_exemptions_are_parent_child_one_rigid_body_and_the_fingers():
    assert frozenset(("a", "b")) in EXEMPT and frozenset(("c", "d")) in EXEMPT
    assert frozenset(("b", "c")) in EXEMPT
    assert frozenset(("a", "c")) not in EXEMPT  # a joint moves them against each other
    assert frozenset(("b", "d")) not in EXEMPT
    assert frozenset(("d", "f")) in EXEMPT  # e has no geometry: d is f's nearest parent
    assert FINGER_LINKS in EXEMPT


@pytest.mark.parametrize(
    ("contact", "squeezing", "gripped", "verdict"),
    [
        (robot_on(LEFT, "cube", "object"), False, set(), "collision"),  # an open finger pushes
        (robot_on(LEFT, "cube", "object"), True, set(), "grip"),
        (robot_on(LEFT, "cube", "object"), False, {"cube"}, "grip"),  # releasing
        (robot_on(LEFT, "cube", "object"), True, {"cube"}, "grip"),
        (robot_on(LEFT, "table", "table"), True, set(), "collision"),
        (robot_on("gripper_base", "cube", "object"), True, {"cube"}, "collision"),
        (robot_on("lwr_link_4", "wall", "obstacle"), False, set(), "collision"),
        (robot_on("lwr_base", "table", "table"), False, set(), ""),
        (robot_on("lwr_link_2", "table", "table"), False, set(), "collision"),
        (
            Contact(ROBOT, "lwr_link_3", ROBOT, "mast_base", "robot", 0.01),
            False,
            set(),
            "collision",
        ),
        (Contact(ROBOT, "a", ROBOT, "b", "robot", 0.01), False, set(), ""),
        (Contact("cube", "", "table", "", "table", 0.001), True, {"cube"}, "touch"),
        (Contact("cube", "", "belt", "", "belt", 0.001), True, {"cube"}, "touch"),
        (Contact("cube", "", "wall", "", "obstacle", 0.001), True, {"cube"}, "collision"),
        (Contact("cube", "", "cylinder", "", "object", 0.001), True, {"cube"}, "collision"),
        (Contact("cube", "", "puzzle_fixture", "", "fixture", 0.001), True, {"cube"}, "collision"),
        (Contact("cube", "", ROBOT, LEFT, "robot", 0.001), True, {"cube"}, ""),  # robot's side
    ],
)
def test_classify(contact, squeezing, gripped, verdict):
    assert classify(contact, squeezing, set(gripped), EXEMPT) == verdict


def test_referee_joins_steps_into_events_and_releases_a_grip():
    ref = Referee(exempt=EXEMPT)
    both = [robot_on(LEFT, "cube", "object"), robot_on(RIGHT, "cube", "object")]
    ref.step(1.0, both, squeezing=True, activity="path", held="")
    assert ref.held({"cube": set(FINGER_LINKS)}) == {"cube"}
    table = Contact("cube", "", "table", "", "table", 0.002)
    for t in (1.001, 1.002):
        ref.step(t, [*both, table], squeezing=False, activity="path", held="cube")
    ref.step(1.003, both[:1], squeezing=False, activity="idle", held="cube")  # opening
    assert ref.collisions == []
    assert [(e.body_a, e.body_b, e.start, e.end, e.held) for e in ref.touches] == [
        ("cube", "table", 1.001, 1.002, "cube")
    ]
    ref.step(1.004, [], squeezing=False, activity="idle", held="", opening=True)
    ref.step(1.005, both[:1], squeezing=False, activity="idle", held="", opening=True)
    assert ref.collisions == []  # the released object bounced back while the fingers opened
    ref.step(1.006, [], squeezing=False, activity="idle", held="")
    ref.step(1.007, both[:1], squeezing=False, activity="idle", held="")  # pushed, open
    assert [(e.link_a, e.body_b, e.activity) for e in ref.collisions] == [(LEFT, "cube", "idle")]


# --- in the physics -----------------------------------------------------------------------


def self_contacts(world) -> set[tuple[str, str]]:
    pb.performCollisionDetection(physicsClientId=world.cid)
    points = pb.getContactPoints(bodyA=world.robot, bodyB=world.robot, physicsClientId=world.cid)
    return {
        tuple(sorted((world.link_name[c[3]], world.link_name[c[4]]))) for c in points if c[8] < 0
    }


def home(gripper=robot.GRIPPER_MAX_OPENING) -> np.ndarray:
    q = np.zeros(robot.N_JOINTS)
    q[robot.JOINT_INDEX[robot.GRIPPER_JOINT]] = gripper
    return q


# The tool folds onto the forearm where joint 6 bends it back this far: a true collision.
TOOL_FOLD = 1.7  # rad


@pytest.mark.parametrize("scene_name", ["task1_v1", "task3_v1", "task4_v1_1"])
def test_no_self_contact_at_rest_nor_across_each_joints_range(make_sim, scene_name):
    w = make_sim(scene_name).world
    w.set_configuration(home())
    assert self_contacts(w) == set()
    for j in robot.JOINT_NAMES:
        lim = w.scene.description.joint_limits[j]
        for v in np.linspace(lim.lower, lim.upper, 31):
            q = home()
            q[robot.JOINT_INDEX[j]] = v
            w.set_configuration(q)
            found = self_contacts(w)
            if j == "lwr_joint_6" and abs(v) > TOOL_FOLD:
                assert found <= {("gripper_base", "lwr_link_5"), ("lwr_link_5", "tcp_rgb_cam")}
            else:
                assert found == set(), (j, v, found)


def test_the_tool_folded_onto_the_forearm_is_a_collision(make_sim):
    sim = make_sim("task1_v1")
    q = home()
    q[robot.JOINT_INDEX["lwr_joint_6"]] = sim.limits["lwr_joint_6"].upper
    sim.world.set_configuration(q)
    sim.advance(5)
    hit = {(e.link_a, e.link_b) for e in sim.world.referee.collisions}
    assert ("gripper_base", "lwr_link_5") in {tuple(sorted(p)) for p in hit}


def test_the_arm_against_the_mast_is_a_collision(make_sim):
    sim = make_sim("task3_v1")  # the linear axes take the arm to the mast
    w = sim.world
    q = home()
    q[robot.JOINT_INDEX["axis_x"]] = sim.limits["axis_x"].upper
    q[robot.JOINT_INDEX["lwr_joint_1"]] = -3.0
    q[robot.JOINT_INDEX["lwr_joint_2"]] = -1.6
    w.set_configuration(q)
    assert ("lwr_link_3", "mast_base") in self_contacts(w)
    sim.advance(1)
    hits = {(e.link_a, e.link_b) for e in w.referee.collisions if e.kind == "robot"}
    assert ("lwr_link_3", "mast_base") in {tuple(sorted(p)) for p in hits}


def test_an_open_finger_pushing_an_object_is_a_collision(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    T = w.body_pose(w.objects["red_cube"].uid)
    x, y, z = T[:3, 3]
    # the left finger's outer face 1 cm inside the cube's side, the fingers open
    side = robot.GRIPPER_MAX_OPENING / 2 + robot.FINGER_THICKNESS / 2 - 0.025 + 0.01
    R = down(x, y, 0.0)[:3, :3]
    p = np.array([x, y, z + 0.05]) - R[:, 1] * side
    T_above = down(*p, 0.0)
    move_tcp(sim, T_above)
    move_tcp(sim, down(p[0], p[1], z, 0.0), v_scale=0.2)
    fingers = {e.link_a for e in w.referee.collisions if e.body_b == "red_cube"}
    assert fingers & FINGER_LINKS, w.referee.collisions


def test_grip_lift_and_set_down_are_no_collision(make_sim):
    sim = make_sim("task1_v1")
    x, y, z, yaw = grasp(sim, "red_cube", lift=0.05)
    move_tcp(sim, down(x + 0.1, y, z + 0.002, yaw), v_scale=0.1)
    set_gripper(sim, robot.GRIPPER_MAX_OPENING)
    sim.advance(300)
    move_tcp(sim, down(x + 0.1, y, z + 0.12, yaw))
    log = read_log(sim)
    assert log["collisions"] == []
    assert any(t["body_a"] == "red_cube" and t["body_b"] == "table" for t in log["touches"])


def test_a_held_cube_carried_into_a_low_hidden_wall_is_a_collision(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    # gripped 1.5 cm above its centre and lifted 6 cm: the cube's bottom 6 cm up, the
    # finger tips 8 cm; a wall 7 cm high across the way to y = 0 meets the cube only
    x, y, z, yaw = grasp(sim, "red_cube", lift=0.06, high=0.015)
    wall = [{"type": "box", "size": [0.4, 0.02, 0.07], "pose": [0] * 6}]
    pose = [x, y / 2, 0.035, 0, 0, 0]
    w._load_body("low_wall", "obstacle", wall, (0.5, 0.5, 0.5, 1), pose, True)
    move_tcp(sim, down(x, 0.0, z + 0.075, yaw), v_scale=0.1)
    hits = [e for e in w.referee.collisions if e.body_b == "low_wall"]
    assert hits, w.referee.collisions
    assert hits[0].body_a == "red_cube" and hits[0].held == "red_cube"
    assert hits[0].activity == "path" and hits[0].kind == "obstacle"
    assert not [e for e in w.referee.collisions if e.body_a == "robot"]  # the fingers pass
    entry = next(c for c in read_log(sim)["collisions"] if c["body_b"] == "low_wall")
    assert set(entry) >= {"start", "end", "body_a", "link_a", "body_b", "link_b", "max_depth"}


# --- friction from the scene --------------------------------------------------------------


def sliding_friction(world, uid, force=1.0, steps=300) -> float:
    """Pushes a body along -x (towards the table's middle) with `force` times its weight
    for `steps` steps and reads mu = (F - m a) / (m g) over the last ones; then lets it
    come to rest."""
    m = world.bodies[uid].mass
    g = world.gravity
    v0 = None
    for i in range(steps):
        pos, _ = pb.getBasePositionAndOrientation(uid, physicsClientId=world.cid)
        pb.applyExternalForce(
            uid, -1, [-force * m * g, 0, 0], pos, pb.WORLD_FRAME, physicsClientId=world.cid
        )
        world.step(1)
        if i == 99:
            v0 = world.body_velocity(uid)[0][0]
    a = -(world.body_velocity(uid)[0][0] - v0) / ((steps - 100) * world.time_step)
    world.step(500)
    return (force * m * g - m * a) / (m * g)


def with_friction(tmp_path, default, finger):
    """task1_v1 with the given physics.friction."""
    import yaml

    tmp_scene(tmp_path, "friction", {})
    path = tmp_path / "scenes" / "friction.yml"
    doc = yaml.safe_load(path.read_text())
    physics = doc.setdefault("internal_description", {}).setdefault("physics", {})
    physics["friction"] = {"default": default, "gripper_finger": finger}
    path.write_text(yaml.safe_dump(doc))
    return SceneLibrary(scene_dirs=[tmp_path / "scenes"]).load("friction")


@pytest.mark.parametrize(("default", "finger"), [(0.6, 1.0), (0.4, 0.8)])
def test_friction_comes_from_the_scene(make_sim, tmp_path, default, finger):
    sim = make_sim(
        scene("task1_v1") if default == 0.6 else with_friction(tmp_path, default, finger)
    )
    w = sim.world
    cube = w.objects["red_cube"]
    w.step(200)
    assert sliding_friction(w, cube.uid) == pytest.approx(default, abs=0.03)  # on the table
    # the cube across a wide flat cube that rests on the table: the top slides, the
    # bottom stays (its friction on the table holds twice the cube's)
    T = w.body_pose(cube.uid)
    slab = [{"type": "box", "size": [0.3, 0.3, 0.05], "pose": [0] * 6, "density": 2000}]
    bottom = w.add_object("slab", slab, "00ff00", [T[0, 3] - 0.2, T[1, 3], 0.025, 0, 0, 0])
    w.set_body_pose(cube.uid, T @ pose_to_matrix([-0.1, 0, 0.05, 0, 0, 0]))
    w.step(300)
    slab_before = w.body_pose(bottom.uid)[:3, 3]
    assert sliding_friction(w, cube.uid, force=0.8, steps=200) == pytest.approx(default, abs=0.03)
    np.testing.assert_allclose(w.body_pose(bottom.uid)[:3, 3], slab_before, atol=1e-3)
    # a finger on an object: Bullet multiplies the two coefficients
    for i in w.fingers:
        mu_finger = pb.getDynamicsInfo(w.robot, i, physicsClientId=w.cid)[1]
        mu_cube = pb.getDynamicsInfo(cube.uid, -1, physicsClientId=w.cid)[1]
        assert mu_finger * mu_cube == pytest.approx(finger)
