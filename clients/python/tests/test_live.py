"""The client against the real stance-server: the typed methods' answers, the protocol's errors
as exceptions with their code and field, notifications between two clients, frames."""

from __future__ import annotations

import math

import pytest

import stance


@pytest.fixture
def client(live_server):
    with live_server.connect() as s:
        yield s


@pytest.fixture
def scene(client):
    info = client.scene_create("live test")
    yield info.id
    try:
        client.scene_delete(info.id)
    except stance.StanceException:
        pass


def test_hello_announces_every_method_the_client_has(client):
    hello = client.hello
    assert hello.protocol == "stance.v1" and hello.session_id
    assert "default" in hello.scenes
    for method in ("scene.list", "scene.create", "scene.delete", "scene.get", "scene.undo",
                   "scene.redo", "figure.describe", "pose.get", "pose.set", "constraint.add",
                   "constraint.update", "constraint.remove", "constraint.list", "goal.move",
                   "behavior.get", "behavior.set", "manipulate.bend_torso",
                   "manipulate.rotate_pelvis", "manipulate.move_com",
                   "manipulate.rise_onto_toes", "manipulate.move_foot",
                   "manipulate.raise_heel", "manipulate.reset", "frames.subscribe",
                   "frames.unsubscribe"):
        assert client.supports(method), method
        assert hasattr(client, method.replace(".", "_")), method
    for method in hello.methods:
        assert hasattr(client, method.replace(".", "_")), f"no client method for {method}"


def test_wrong_token_is_refused_with_401(live_server):
    with pytest.raises(stance.HandshakeError) as e:
        stance.connect(live_server.url, "not the token", timeout=5)
    assert e.value.status == 401 and "token" in e.value.reason


def test_scene_lifecycle(client):
    info = client.scene_create("lifecycle", stature=1.6, mass=55, sex="female")
    assert info.name == "lifecycle" and info.rev == 0
    assert info in [stance.SceneInfo(i.id, i.name, 0) for i in client.scene_list()]
    state = client.scene_get(info.id)
    assert state.figure == {"stature": 1.6, "mass": 55.0, "sex": "female"}
    assert client.scene_delete(info.id) == info.id
    with pytest.raises(stance.UnknownScene) as e:
        client.scene_get(info.id)
    assert e.value.field == "scene" and e.value.code == -32001


def test_figure_and_frames_agree(client, scene):
    figure = client.figure_describe(scene)
    assert len(figure.dof_order) == 88 and "right_palm" in figure.site_names
    assert figure.total_mass == pytest.approx(73.0)
    pose = client.pose_get(scene, ["right_palm"])
    assert len(pose.frame.q) == len(figure.dof_order)
    edit = client.pose_set(scene, {"elbow_right.flexion": 1.0})
    assert edit.frame.q[figure.dof_index("elbow_right.flexion")] == pytest.approx(1.0)
    moved = client.pose_get(scene, ["right_palm"])
    assert stance.distance(moved.position("right_palm"), pose.position("right_palm")) > 0.1


def test_errors_carry_code_and_field(client, scene):
    with pytest.raises(stance.InvalidParams) as e:
        client.constraint_add(scene, "position", "right_palm", position=(0, 1, "x"))
    assert e.value.field == "target.position[2]" and e.value.code == -32602
    with pytest.raises(stance.UnknownSite) as e:
        client.constraint_add(scene, "position", "third_hand", position=(0, 1, 0))
    assert e.value.field == "site"
    with pytest.raises(stance.InvalidParams) as e:
        client.constraint_add(scene, "teleport", "right_palm", position=(0, 1, 0))
    assert e.value.field == "kind"
    with pytest.raises(stance.UnknownConstraint):
        client.constraint_remove(scene, 999)
    with pytest.raises(stance.MethodNotFound) as e:
        client.call("scene.teleport", {"scene": scene})
    assert e.value.data["method"] == "scene.teleport"
    with pytest.raises(stance.NothingToUndo):
        client.scene_undo(scene)
    with pytest.raises(stance.InvalidParams) as e:
        client.manipulate_raise_heel(scene, "left", 3.0)
    assert e.value.field == "angle"
    with pytest.raises(ValueError):
        client.manipulate_bend_torso(scene, forward=math.inf)
    assert client.scene_get(scene).rev == 0, "rejected requests changed nothing"


def test_stale_revision(client, scene):
    first = client.manipulate_bend_torso(scene, forward=0.2, rev=0)
    assert first.rev == 1
    with pytest.raises(stance.StaleRevision) as e:
        client.manipulate_bend_torso(scene, forward=0.4, rev=0)
    assert e.value.rev == 1
    assert client.behavior_get(scene).bend.forward == pytest.approx(0.2)


def test_constraints_and_goal_moves(client, scene):
    added = client.constraint_add(scene, "position", "right_palm", position=(-0.3, 1.2, 0.35),
                                  name="hand")
    c = added.constraint
    assert (c.kind, c.site, c.name) == ("position", "right_palm", "hand")
    updated = client.constraint_update(scene, c.id, weight=2.0)
    assert updated.constraint.weight == 2.0 and updated.rev == added.rev + 1
    client.goal_move(scene, c.id, (-0.3, 1.25, 0.35))  # notification
    rev = client.goal_move(scene, c.id, (-0.3, 1.3, 0.35), wait=True)
    assert rev > updated.rev
    palm = client.pose_get(scene, ["right_palm"]).position("right_palm")
    assert stance.distance(palm, (-0.3, 1.3, 0.35)) < 0.005
    # A bad notification is dropped silently; a bad request raises.
    client.goal_move(scene, 999, (0, 1, 0))
    with pytest.raises(stance.UnknownConstraint):
        client.goal_move(scene, 999, (0, 1, 0), wait=True)
    removed = client.constraint_remove(scene, c.id)
    assert removed.data["removed"] == c.id and client.constraint_list(scene) == []


def test_other_clients_get_scene_changed(live_server, client, scene):
    with live_server.connect() as other:
        other.scene_get(scene)  # a client that used the scene is told of its changes
        edit = client.manipulate_rotate_pelvis(scene, twist=0.1)
        n = other.next_notification("scene.changed", timeout=5)
        assert n.params == {"scene": scene, "rev": edit.rev, "what": "manipulate.rotate_pelvis"}
        with pytest.raises(stance.StanceTimeout):
            client.next_notification("scene.changed", timeout=0.2)  # not the editor


def test_frames_follow_edits(client, scene):
    with client.frames(scene, max_hz=120, fields=["com", "balance"], timeout=5) as sub:
        first = sub.next()
        assert first.scene == scene and first.q is None and first.balance is not None
        edit = client.manipulate_move_com(scene, delta=(0.03, 0, 0))
        frame = sub.wait_for(lambda f: f.rev == edit.rev)
        assert frame.com == pytest.approx(edit.frame.com)
        assert frame.com[0] == pytest.approx(first.com[0] + 0.03, abs=0.002)
    with pytest.raises(stance.UnknownSubscription):
        client.frames_unsubscribe(scene, sub.id)


def test_undo_redo(client, scene):
    client.manipulate_move_foot(scene, "right", delta=(0, 0, 0.2))
    moved = client.pose_get(scene, ["right_ball"]).position("right_ball")
    undone = client.scene_undo(scene)
    back = client.pose_get(scene, ["right_ball"]).position("right_ball")
    assert stance.distance(moved, back) == pytest.approx(0.2, abs=0.005)
    redone = client.scene_redo(scene)
    assert redone.rev == undone.rev + 1
    again = client.pose_get(scene, ["right_ball"]).position("right_ball")
    assert stance.distance(again, moved) < 1e-6
    with pytest.raises(stance.NothingToUndo):
        client.scene_redo(scene)


def test_timeline_errors(client, scene):
    with pytest.raises(stance.UnknownAction) as e:
        client.action_update(scene, 42, end=3.0)
    assert e.value.field == "action"
    with pytest.raises(stance.InvalidParams) as e:
        client.action_create(scene, "reach", 1.0, 0.5, site="right_palm", position=(0, 1, 0.3))
    assert e.value.field == "end"
    with pytest.raises(stance.UnknownSite) as e:
        client.action_create(scene, "reach", 0, 1, site="third_hand", position=(0, 1, 0.3))
    assert e.value.field == "site"
    with pytest.raises(stance.InvalidParams) as e:
        client.clock_seek(scene, -1.0)
    assert e.value.field == "t"
    with pytest.raises(stance.InvalidParams) as e:
        client.scene_export(scene, "fbx")
    assert e.value.field == "format"
    assert client.action_list(scene).actions == ()


def test_actions_play_and_undo(live_server, client, scene):
    created = client.action_create(scene, "raise_heel", 0.0, 0.5, foot="left", angle=0.3,
                                   label="heel")
    a = created.action
    assert (a.kind, a.foot, a.target["angle"], a.label) == ("raise_heel", "left", 0.3, "heel")
    assert created.duration == pytest.approx(0.5)
    updated = client.action_update(scene, a.id, end=0.25)
    assert updated.action.end == 0.25 and updated.rev == created.rev + 1
    with live_server.connect() as other:
        other.scene_get(scene)
        played = client.clock_play(scene, from_=0.0)
        assert played.clock.mode == "running" and played.clock.playing
        stopped = client.wait_stopped(scene, timeout=10)
        assert stopped.clock.t == pytest.approx(0.25)
        # Both the player and the other client hear that the clock stopped.
        assert client.next_notification("scene.changed", timeout=5).params["what"] == \
            "clock.stopped"
        whats = set()
        while "clock.stopped" not in whats:
            whats.add(other.next_notification("scene.changed", timeout=5).params["what"])
        assert "clock.play" in whats
    heel = client.behavior_get(scene).feet["left"].heel_raise
    assert heel == 0.0, "the timeline does not change the interactive behaviours"
    frozen = client.clock_freeze(scene)
    assert frozen.clock.mode == "frozen"
    client.scene_undo(scene)
    assert client.action_list(scene).action(a.id).end == 0.5
    client.scene_undo(scene)
    assert client.action_list(scene).actions == ()
