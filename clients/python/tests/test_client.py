"""Unit tests of the client against the fake server: id matching, error mapping, timeouts,
notifications and frames, handshake refusals, what each typed method sends."""

from __future__ import annotations

import json
import math
import socket
import threading
import time
from pathlib import Path

import pytest

import stance
from fake_server import FakeServer


def echo(conn, msg):
    """Answers every request with its method and params."""
    if "id" in msg:
        conn.result(msg["id"], {"method": msg["method"], "params": msg.get("params")})


EDIT_RESULT = {"rev": 4, "frame": {"scene": "s2", "seq": 9, "t": 0.0, "rev": 4}}


def edit_echo(conn, msg):
    """Answers like an edit: {rev, frame} plus the params seen."""
    if "id" in msg:
        result = dict(EDIT_RESULT, seen=msg.get("params"))
        if msg["method"] == "constraint.update":
            result["constraint"] = {"id": 4, "kind": "position", "target": {}, "weight": 2.0}
        conn.result(msg["id"], result)


# ---- connecting --------------------------------------------------------------------------


def test_connect_reads_the_hello():
    with FakeServer(echo) as server, stance.connect(server.url, timeout=2) as s:
        assert s.is_open
        assert s.session_id == "feedfacecafebeef"
        assert s.hello.protocol == "stance.v1"
        assert s.hello.scenes == ("default",)
        assert s.supports("goal.move") and not s.supports("timeline.add")
    assert not s.is_open
    assert server.got_close.wait(2), "the client sends a close frame"


def test_url_without_path_gets_ws():
    with FakeServer(echo) as server:
        with stance.connect(f"ws://127.0.0.1:{server.port}", timeout=2) as s:
            assert s.url.endswith("/ws")
    with pytest.raises(ValueError, match="ws://"):
        stance.connect("http://127.0.0.1:1/ws")


def test_token_is_sent_and_refusal_carries_status_and_reason():
    with FakeServer(echo, token="sesame") as server:
        with stance.connect(server.url, token="sesame", timeout=2) as s:
            assert s.call("x") == {"method": "x", "params": {}}
        with pytest.raises(stance.HandshakeError) as e:
            stance.connect(server.url, timeout=2)
        assert e.value.status == 401
        assert e.value.reason == "wrong token"
        with pytest.raises(stance.HandshakeError) as e:
            stance.connect(server.url, token="wrong", timeout=2)
        assert e.value.status == 401


def test_server_that_ignores_the_subprotocol_is_refused():
    with FakeServer(echo, subprotocol=None) as server:
        with pytest.raises(stance.StanceException):
            stance.connect(server.url, timeout=2)


def test_no_server_is_connection_closed():
    with socket.socket() as bound:  # bound, not listening: connections to it are refused
        bound.bind(("127.0.0.1", 0))
        url = f"ws://127.0.0.1:{bound.getsockname()[1]}/ws"
        with pytest.raises(stance.ConnectionClosed, match="cannot connect"):
            stance.connect(url, timeout=1)


def test_missing_hello_times_out():
    with FakeServer(echo, hello=None) as server:
        start = time.monotonic()
        with pytest.raises(stance.StanceTimeout) as e:
            stance.connect(server.url, timeout=0.3)
        assert e.value.what == "server.hello"
        assert 0.25 < time.monotonic() - start < 3
        assert isinstance(e.value, TimeoutError)


# ---- requests and responses --------------------------------------------------------------


def test_responses_are_matched_by_id_when_they_come_out_of_order():
    held = []
    lock = threading.Lock()

    def reverse(conn, msg):
        # Holds the first three requests, then answers them newest first.
        with lock:
            held.append(msg)
            if len(held) < 3:
                return
            batch = list(reversed(held))
            held.clear()
        for m in batch:
            conn.result(m["id"], {"n": m["params"]["n"]})

    with FakeServer(reverse) as server, stance.connect(server.url, timeout=3) as s:
        results = {}

        def ask(n):
            results[n] = s.call("probe", {"n": n})

        threads = [threading.Thread(target=ask, args=(n,)) for n in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(5)
        assert results == {0: {"n": 0}, 1: {"n": 1}, 2: {"n": 2}}
        ids = [m["id"] for m in server.received]
        assert len(set(ids)) == 3, "every request has its own id"


def test_request_envelope():
    with FakeServer(echo) as server, stance.connect(server.url, timeout=2) as s:
        s.call("scene.get", {"scene": "default"})
        (msg,) = server.wait_received(1)
        assert msg["jsonrpc"] == "2.0" and isinstance(msg["id"], int)
        assert msg["method"] == "scene.get" and msg["params"] == {"scene": "default"}


def test_nan_is_refused_before_sending():
    with FakeServer(echo) as server, stance.connect(server.url, timeout=2) as s:
        with pytest.raises(ValueError, match="not JSON"):
            s.call("pose.set", {"scene": "default", "dofs": {"knee_left.flexion": math.nan}})
        s.call("ping")
        assert [m["method"] for m in server.received] == ["ping"]


def test_numpy_like_values_are_sent_as_numbers():
    class Arr:
        def tolist(self):
            return [1.0, 2.0, 3.0]

    with FakeServer(echo) as server, stance.connect(server.url, timeout=2) as s:
        assert s.call("m", {"p": Arr()})["params"] == {"p": [1.0, 2.0, 3.0]}


@pytest.mark.parametrize(
    "code,cls,name",
    [
        (-32700, stance.ParseError, "parse_error"),
        (-32600, stance.InvalidRequest, "invalid_request"),
        (-32601, stance.MethodNotFound, "method_not_found"),
        (-32602, stance.InvalidParams, "invalid_params"),
        (-32603, stance.InternalError, "internal_error"),
        (-32001, stance.UnknownScene, "unknown_scene"),
        (-32002, stance.UnknownConstraint, "unknown_constraint"),
        (-32003, stance.UnknownAction, "unknown_action"),
        (-32004, stance.UnknownSite, "unknown_site"),
        (-32005, stance.StaleRevision, "stale_revision"),
        (-32006, stance.RateLimited, "rate_limited"),
        (-32007, stance.LimitExceeded, "limit_exceeded"),
        (-32008, stance.Unauthorized, "unauthorized"),
        (-32009, stance.StorageFailed, "storage_failed"),
        (-32010, stance.NothingToUndo, "nothing_to_undo"),
        (-32011, stance.UnknownSubscription, "unknown_subscription"),
    ],
)
def test_every_error_code_maps_to_its_class(code, cls, name):
    def fail(conn, msg):
        conn.error(msg["id"], code, "it went wrong", {"field": "target.position[2]"})

    with FakeServer(fail) as server, stance.connect(server.url, timeout=2) as s:
        with pytest.raises(cls) as e:
            s.call("constraint.add", {})
        err = e.value
        assert isinstance(err, stance.StanceError)
        assert type(err) is cls
        assert (err.code, err.name, err.message) == (code, name, "it went wrong")
        assert err.field == "target.position[2]"
        assert err.method == "constraint.add"
        assert name in str(err) and "constraint.add" in str(err)


def test_error_data_accessors():
    answers = iter(
        [
            (-32005, "stale", {"field": "rev", "rev": 12}),
            (-32006, "slow down", {"retry_after_ms": 250}),
            (-32007, "too many", {"limit": 64}),
            (-32099, "something new", None),
        ]
    )

    def fail(conn, msg):
        code, message, data = next(answers)
        conn.error(msg["id"], code, message, data)

    with FakeServer(fail) as server, stance.connect(server.url, timeout=2) as s:
        with pytest.raises(stance.StaleRevision) as e:
            s.call("pose.set")
        assert e.value.rev == 12 and e.value.field == "rev"
        with pytest.raises(stance.RateLimited) as e:
            s.call("pose.set")
        assert e.value.retry_after_ms == 250
        with pytest.raises(stance.LimitExceeded) as e:
            s.call("constraint.add")
        assert e.value.limit == 64
        with pytest.raises(stance.StanceError) as e:
            s.call("x")
        assert type(e.value) is stance.StanceError
        assert e.value.code == -32099 and e.value.field is None and e.value.data == {}


def test_malformed_error_member_is_internal_error():
    def fail(conn, msg):
        conn.send_json({"jsonrpc": "2.0", "id": msg["id"], "error": "boom"})

    with FakeServer(fail) as server, stance.connect(server.url, timeout=2) as s:
        with pytest.raises(stance.InternalError, match="malformed"):
            s.call("x")


def test_timeout_then_late_answer_is_dropped():
    held = []

    def slow(conn, msg):
        if msg["method"] == "slow":
            held.append(msg)  # answered later
            return
        for m in held:
            conn.result(m["id"], "late")
        held.clear()
        conn.result(msg["id"], "fast")

    with FakeServer(slow) as server, stance.connect(server.url, timeout=2) as s:
        start = time.monotonic()
        with pytest.raises(stance.StanceTimeout) as e:
            s.call("slow", timeout=0.2)
        elapsed = time.monotonic() - start
        assert 0.15 < elapsed < 1.5
        assert e.value.what == "response to slow" and e.value.timeout == 0.2
        # The late answer to the timed-out request does not confuse the next call.
        assert s.call("fast") == "fast"
        assert s.is_open


def test_a_server_that_stops_reading_times_a_send_out():
    stop = threading.Event()

    def stalled(conn, msg):
        stop.wait(30)  # the connection's thread stops reading: the socket's buffers fill

    with FakeServer(stalled) as server, stance.connect(server.url, timeout=0.3) as s:
        payload = "x" * 65536
        start = time.monotonic()
        with pytest.raises(stance.StanceTimeout) as e:
            for _ in range(2000):  # far more than loopback's buffers hold
                s.notify("goal.move", {"pad": payload})
        elapsed = time.monotonic() - start
        stop.set()
        assert "not reading" in e.value.what and e.value.timeout == 0.3
        assert elapsed < 20


def test_default_timeout_applies_to_typed_methods():
    with FakeServer(lambda conn, msg: None) as server, stance.connect(server.url, timeout=0.2) as s:
        with pytest.raises(stance.StanceTimeout):
            s.scene_get("default")


def test_server_close_fails_waiting_call_with_its_code():
    def close(conn, msg):
        conn.close(1008, "slow consumer")

    with FakeServer(close) as server, stance.connect(server.url, timeout=2) as s:
        with pytest.raises(stance.ConnectionClosed) as e:
            s.call("x")
        assert e.value.code == 1008 and "slow consumer" in e.value.reason
        assert not s.is_open
        with pytest.raises(stance.ConnectionClosed):
            s.call("y")


def test_calls_after_close_raise():
    with FakeServer(echo) as server:
        s = stance.connect(server.url, timeout=2)
        s.close()
        s.close()  # idempotent
        with pytest.raises(stance.ConnectionClosed):
            s.scene_list()
        with pytest.raises(stance.ConnectionClosed):
            s.goal_move("default", 1, (0, 1, 0))


# ---- notifications -------------------------------------------------------------------------


def test_notifications_are_queued_and_passed_to_listeners():
    def changed(conn, msg):
        conn.notify("scene.changed", {"scene": "default", "rev": 3, "what": "pose.set"})
        conn.notify("server.warning", {"reason": "slow consumer"})
        conn.result(msg["id"], {})

    with FakeServer(changed) as server, stance.connect(server.url, timeout=2) as s:
        seen = []
        remove = s.add_listener(seen.append, "scene.changed")
        s.call("x")
        warning = s.next_notification("server.warning", timeout=1)
        assert warning.params == {"reason": "slow consumer"}
        n = s.next_notification(timeout=1)
        assert n.method == "scene.changed" and n.params["rev"] == 3
        assert [x.method for x in seen] == ["scene.changed"]
        remove()
        s.call("x")
        s.next_notification("scene.changed", timeout=1)
        assert len(seen) == 1, "a removed listener is not called"
        with pytest.raises(stance.StanceTimeout):
            s.next_notification("scene.changed", timeout=0.1)


def test_listener_cannot_wait_for_a_response():
    errors = []

    def changed(conn, msg):
        if msg.get("method") == "go":
            conn.notify("scene.changed", {"scene": "default", "rev": 1, "what": "x"})
            conn.result(msg["id"], {})

    with FakeServer(changed) as server, stance.connect(server.url, timeout=2) as s:

        def listener(n):
            try:
                s.call("nested")
            except RuntimeError as e:
                errors.append(str(e))

        s.add_listener(listener)
        s.call("go")
        s.next_notification("scene.changed", timeout=1)
        assert errors and "reader thread" in errors[0]


FRAME = {
    "scene": "default",
    "seq": 5,
    "t": 0.0,
    "rev": 2,
    "root": {"position": [0, 1, 0], "orientation": [0, 0, 0, 1]},
    "q": [0.1, 0.2],
    "com": [0.0, 0.98, 0.01],
    "balance": {"point": [0, 0, 0], "inside": True, "margin": 0.05, "error": 1e-4},
    "support_polygon": [[0.1, 0, 0], [-0.1, 0, 0], [0, 0, 0.2]],
    "solve": {"status": "converged", "iterations": 2, "outer_iterations": 1,
              "restart": "kept", "energy": 1e-9, "micros": 150.0},
}


def frames_server(frames_before_response=0, frames_after=3):
    """frames.subscribe answered with subscription 7, frames sent around the response."""

    def handler(conn, msg):
        if msg.get("method") == "frames.subscribe":
            for i in range(frames_before_response):
                conn.notify("frame", dict(FRAME, subscription=7, seq=i))
            conn.result(msg["id"], {"subscription": 7, "scene": "default", "max_hz": 60.0})
            for i in range(frames_before_response, frames_before_response + frames_after):
                conn.notify("frame", dict(FRAME, subscription=7, seq=i))
            conn.notify("frame", dict(FRAME, subscription=99, seq=1000))  # someone else's
        elif msg.get("method") == "frames.unsubscribe":
            conn.result(msg["id"], {"unsubscribed": msg["params"]["subscription"]})
            conn.notify("frame", dict(FRAME, subscription=7, seq=2000))  # after unsubscribing
        elif "id" in msg:
            conn.result(msg["id"], {})

    return handler


def test_frames_are_routed_to_their_subscription_in_order():
    with FakeServer(frames_server(frames_before_response=2, frames_after=2)) as server:
        with stance.connect(server.url, timeout=2) as s:
            with s.frames("default", max_hz=60, timeout=1) as sub:
                assert (sub.id, sub.scene, sub.max_hz) == (7, "default", 60.0)
                seqs = [next(iter(sub)).seq for _ in range(4)]
                assert seqs == [0, 1, 2, 3], "frames before the response are kept, in order"
                with pytest.raises(stance.StanceTimeout):
                    sub.next(timeout=0.1)
            assert sub.closed
            unsub = [m for m in server.received if m["method"] == "frames.unsubscribe"]
            assert unsub and unsub[0]["params"] == {"scene": "default", "subscription": 7}
            with pytest.raises(StopIteration):
                sub.next(timeout=0.1)
            assert list(sub) == []


def test_frame_fields_are_parsed():
    with FakeServer(frames_server(frames_after=1)) as server:
        with stance.connect(server.url, timeout=2) as s:
            with s.frames_subscribe("default", fields=["q", "com"]) as sub:
                f = sub.next(1)
    assert server.received[0]["params"] == {"scene": "default", "fields": ["q", "com"]}
    assert f.subscription == 7 and f.scene == "default" and f.rev == 2
    assert f.root == stance.SitePose((0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert f.q == (0.1, 0.2) and f.com == (0.0, 0.98, 0.01)
    assert f.balance.inside and f.balance.margin == 0.05
    assert f.support_polygon[2] == (0.0, 0.0, 0.2)
    assert f.solve.status == "converged" and f.solve.iterations == 2
    assert f.solve.restart == "kept"
    assert f.segments is None


def test_iteration_times_out_and_latest_skips_older_frames():
    with FakeServer(frames_server(frames_after=5)) as server:
        with stance.connect(server.url, timeout=2) as s:
            sub = s.frames("default", timeout=0.2)
            first = sub.next()
            deadline = time.monotonic() + 2
            while sub.pending() < 4 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert sub.latest().seq == 4 and first.seq == 0
            assert sub.pending() == 0
            got = []
            with pytest.raises(stance.StanceTimeout):
                for frame in sub:
                    got.append(frame)
            assert got == []
            sub.close()


def test_slow_reader_keeps_the_newest_frames():
    with FakeServer(frames_server(frames_after=10)) as server:
        with stance.connect(server.url, timeout=2, frame_buffer=3) as s:
            sub = s.frames("default")
            deadline = time.monotonic() + 2
            while sub.dropped < 7 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert sub.dropped == 7
            assert [sub.next(1).seq for _ in range(3)] == [7, 8, 9]


def test_wait_for_predicate():
    with FakeServer(frames_server(frames_after=5)) as server:
        with stance.connect(server.url, timeout=2) as s:
            with s.frames("default") as sub:
                assert sub.wait_for(lambda f: f.seq == 3, timeout=1).seq == 3
                with pytest.raises(stance.StanceTimeout):
                    sub.wait_for(lambda f: f.seq == 100, timeout=0.2)


def test_connection_loss_ends_frame_waits():
    def handler(conn, msg):
        if msg.get("method") == "frames.subscribe":
            conn.result(msg["id"], {"subscription": 1, "scene": "default", "max_hz": 120.0})
            conn.close(1001, "going away")

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        sub = s.frames("default")
        with pytest.raises(stance.ConnectionClosed) as e:
            sub.next(2)
        assert e.value.code == 1001
        sub.close()  # on a closed connection: nothing to send, no error


# ---- typed methods -------------------------------------------------------------------------


def test_goal_move_is_a_notification_unless_waited_for():
    def handler(conn, msg):
        if "id" in msg:
            conn.result(msg["id"], {"rev": 8})

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        assert s.goal_move("default", 3, (0.1, 1.2, 0.3)) is None
        assert s.goal_move("default", 3, [0.1, 1.3, 0.3], wait=True, rev=7) == 8
        a, b = server.wait_received(2)
        assert "id" not in a and a["method"] == "goal.move"
        assert a["params"] == {"scene": "default", "constraint": 3, "position": [0.1, 1.2, 0.3]}
        assert "id" in b
        assert b["params"] == {"scene": "default", "constraint": 3, "position": [0.1, 1.3, 0.3],
                               "rev": 7}


def test_constraint_add_builds_target_and_parses_the_answer():
    def handler(conn, msg):
        p = msg["params"]
        conn.result(msg["id"], {
            "constraint": {"id": 1, "kind": p["kind"], "name": "c1", "site": p["site"],
                           "site_point": [0, 0, 0], "target": p["target"], "weight": 1.0,
                           "length_scale": 0.2},
            "rev": 2, "frame": FRAME})

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        r = s.constraint_add("s2", "pose", "right_palm", position=(0.1, 1.0, 0.4),
                             orientation=(0, 0, 0, 1), dofs=["shoulder_right"], rev=1)
        (msg,) = server.received
        assert msg["method"] == "constraint.add"
        assert msg["params"] == {"scene": "s2", "kind": "pose", "site": "right_palm", "rev": 1,
                                 "dofs": ["shoulder_right"],
                                 "target": {"position": [0.1, 1.0, 0.4],
                                            "orientation": [0, 0, 0, 1]}}
        assert r.rev == 2 and r.frame.seq == 5
        assert r.constraint.id == 1 and r.constraint.site == "right_palm"
        assert r.constraint.target["position"] == [0.1, 1.0, 0.4]


def test_edit_methods_send_protocol_params():
    calls = [
        (lambda s: s.manipulate_bend_torso("s2", forward=0.5, distribution="lower_back", rev=3),
         "manipulate.bend_torso", {"scene": "s2", "forward": 0.5, "distribution": "lower_back",
                                   "rev": 3}),
        (lambda s: s.manipulate_rotate_pelvis("s2", twist=0.2), "manipulate.rotate_pelvis",
         {"scene": "s2", "twist": 0.2}),
        (lambda s: s.manipulate_move_com("s2", delta=(0.05, 0, 0)), "manipulate.move_com",
         {"scene": "s2", "delta": [0.05, 0, 0]}),
        (lambda s: s.manipulate_rise_onto_toes("s2", 0.04), "manipulate.rise_onto_toes",
         {"scene": "s2", "rise": 0.04}),
        (lambda s: s.manipulate_move_foot("s2", "right", delta=(0, 0, 0.3), heading=0.1),
         "manipulate.move_foot", {"scene": "s2", "foot": "right", "delta": [0, 0, 0.3],
                                  "heading": 0.1}),
        (lambda s: s.manipulate_raise_heel("s2", "left", 0.3), "manipulate.raise_heel",
         {"scene": "s2", "foot": "left", "angle": 0.3}),
        (lambda s: s.manipulate_reset("s2"), "manipulate.reset", {"scene": "s2"}),
        (lambda s: s.pose_set("s2", {"knee_left.flexion": 0.3}), "pose.set",
         {"scene": "s2", "dofs": {"knee_left.flexion": 0.3}}),
        (lambda s: s.behavior_set("s2", balance={"mode": "float"}, head_hold=True),
         "behavior.set", {"scene": "s2", "balance": {"mode": "float"}, "head_hold": True}),
        (lambda s: s.constraint_update("s2", 4, weight=2.0, position=(0, 1, 0)),
         "constraint.update", {"scene": "s2", "constraint": 4, "weight": 2.0,
                               "target": {"position": [0, 1, 0]}}),
        (lambda s: s.constraint_remove("s2", 4), "constraint.remove",
         {"scene": "s2", "constraint": 4}),
        (lambda s: s.scene_undo("s2"), "scene.undo", {"scene": "s2"}),
        (lambda s: s.scene_redo("s2", rev=9), "scene.redo", {"scene": "s2", "rev": 9}),
    ]
    with FakeServer(edit_echo) as server, stance.connect(server.url, timeout=2) as s:
        for i, (call, method, params) in enumerate(calls):
            result = call(s)
            msg = server.received[i]
            assert (msg["method"], msg["params"]) == (method, params)
            assert result.rev == 4 and result.frame.seq == 9
            if isinstance(result, stance.Edit):
                assert result.data["seen"] == params
            else:
                assert isinstance(result, stance.ConstraintEdit) and result.constraint.id == 4


def test_read_methods_parse_answers():
    figure = {"name": "human", "total_mass": 73.0, "root_segment": "pelvis",
              "dof_order": ["a.x", "b.y"], "sites": [{"name": "right_palm"}],
              "segments": [{"name": "pelvis"}], "joints": [
                  {"name": "a", "dofs": [{"name": "a.x", "lower": -1.0, "upper": 2.0}]}],
              "parameters": {"stature": 1.75}, "groups": {}}
    answers = {
        "scene.list": {"scenes": [{"id": "default", "name": "default"}, {"id": "s2", "name": "x"}]},
        "scene.create": {"scene": "s3", "name": "walk", "rev": 0},
        "scene.delete": {"deleted": "s3"},
        "figure.describe": figure,
        "pose.get": dict(FRAME, sites={"right_palm": {"position": [0.1, 1, 0.4],
                                                      "orientation": [0, 0, 0, 1]}}),
        "constraint.list": {"constraints": [{"id": 2, "kind": "position", "name": "c2",
                                             "target": {"position": [0, 1, 0]}, "weight": 1,
                                             "length_scale": 0.2, "site": "left_palm"}]},
        "frames.unsubscribe": {"unsubscribed": 5},
    }

    def handler(conn, msg):
        conn.result(msg["id"], answers[msg["method"]])

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        assert s.scene_list() == [stance.SceneInfo("default", "default"),
                                  stance.SceneInfo("s2", "x")]
        created = s.scene_create("walk", stature=1.6, sex="female")
        assert created == stance.SceneInfo("s3", "walk", 0)
        assert server.received[-1]["params"] == {"name": "walk",
                                                 "figure": {"stature": 1.6, "sex": "female"}}
        assert s.scene_create().id == "s3"
        assert server.received[-1]["params"] == {}
        assert s.scene_delete("s3") == "s3"
        f = s.figure("s2")
        assert f is s.figure("s2"), "figure() is cached per scene"
        assert f.dof_index("b.y") == 1 and f.dof_limits("a.x") == (-1.0, 2.0)
        with pytest.raises(KeyError):
            f.dof_index("nope")
        assert [m["method"] for m in server.received].count("figure.describe") == 1
        pose = s.pose_get("s2", ["right_palm"])
        assert server.received[-1]["params"] == {"scene": "s2", "sites": ["right_palm"]}
        assert pose.position("right_palm") == (0.1, 1.0, 0.4) and pose.frame.com[1] == 0.98
        (c,) = s.constraint_list("s2")
        assert (c.id, c.kind, c.site, c.dofs) == (2, "position", "left_palm", None)
        assert s.frames_unsubscribe("s2", 5) == 5


def test_distance():
    assert stance.distance((0, 0, 0), (3, 4, 0)) == 5.0


def test_close_from_another_thread_fails_the_waiting_call():
    with FakeServer(lambda conn, msg: None) as server:
        s = stance.connect(server.url, timeout=5)
        errors = []

        def wait():
            try:
                s.call("never", timeout=5)
            except stance.StanceException as e:
                errors.append(e)

        t = threading.Thread(target=wait)
        t.start()
        server.wait_received(1)
        start = time.monotonic()
        s.close()
        t.join(5)
        assert time.monotonic() - start < 3
        assert len(errors) == 1 and isinstance(errors[0], stance.ConnectionClosed)


def test_pings_are_answered():
    pongs = []

    def handler(conn, msg):
        conn._send_frame(0x9, b"are you there")
        payload = None
        while payload is None:
            opcode, data = conn.recv_frame()
            if opcode == 0xA:
                payload = data
        pongs.append(payload)
        conn.result(msg["id"], "pong seen")

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        assert s.call("x") == "pong seen"
        assert pongs == [b"are you there"]


def test_handshake_that_never_completes_times_out():
    with socket.socket() as listener:  # accepts TCP, never answers the upgrade
        listener.bind(("127.0.0.1", 0))
        listener.listen(1)
        url = f"ws://127.0.0.1:{listener.getsockname()[1]}/ws"
        start = time.monotonic()
        with pytest.raises(stance.StanceTimeout) as e:
            stance.connect(url, timeout=0.3)
        assert "handshake" in e.value.what and time.monotonic() - start < 3


def test_invalid_arguments_are_refused_locally():
    with pytest.raises(ValueError, match="timeout"):
        stance.connect("ws://127.0.0.1:1/ws", timeout=0)
    with pytest.raises(ValueError, match="frame_buffer"):
        stance.connect("ws://127.0.0.1:1/ws", frame_buffer=0)


ACTION = {"id": 3, "kind": "reach", "label": "r", "site": "right_palm", "foot": "left",
          "start": 0.5, "end": 1.5, "target": {"position": [0, 1, 0.4]},
          "weight": {"kind": "constant", "scale": 1.0, "low": 0.0, "ramp": 0.25},
          "profile": {"kind": "linear", "accel": 0.25}, "distribution": "whole_spine",
          "goal": {"kind": "position"}}
PICTURE = {"duration": 1.5, "frame_rate": 60.0, "cross_fade": True, "tracks": []}
CLOCK = {"mode": "running", "t": 0.75, "rate": 2.0, "playing": True, "loop": False,
         "loop_begin": 0.0, "loop_end": 0.0}


def timeline_server(conn, msg):
    m = msg["method"]
    base = {"picture": PICTURE, "duration": 1.5, "rev": 6, "frame": FRAME}
    if m in ("action.create", "action.update"):
        conn.result(msg["id"], dict(base, action=ACTION))
    elif m == "action.delete":
        conn.result(msg["id"], dict(base, deleted=3))
    elif m.startswith("macro."):
        conn.result(msg["id"], dict(base, actions=[ACTION, dict(ACTION, id=4)]))
    elif m == "timeline.set":
        conn.result(msg["id"], base)
    elif m == "action.list":
        conn.result(msg["id"], {"actions": [ACTION], "settings": {"frame_rate": 60.0,
                                                                  "cross_fade": True},
                                "picture": PICTURE, "duration": 1.5})
    elif m.startswith("clock."):
        conn.result(msg["id"], {"clock": CLOCK, "duration": 1.5, "frame": FRAME})
    elif m == "scene.export":
        conn.result(msg["id"], {"format": "bvh", "fps": 30.0, "frames": 46, "from": 0.0,
                                "to": 1.5, "channels": "Xrotation Zrotation Yrotation",
                                "text": "HIERARCHY\n"})


def test_timeline_methods_send_protocol_params():
    calls = [
        (lambda s: s.action_create("s2", "reach", 0.5, 1.5, site="right_palm",
                                   position=(0, 1, 0.4), profile="ease_in_out", weight=2.0),
         "action.create", {"scene": "s2", "kind": "reach", "start": 0.5, "end": 1.5,
                           "site": "right_palm", "target": {"position": [0, 1, 0.4]},
                           "profile": {"kind": "ease_in_out"},
                           "weight": {"kind": "constant", "scale": 2.0}}),
        (lambda s: s.action_create("s2", "bend_torso", 0, 1, bend=(0.3,), weight="increase",
                                   distribution="lower_back", rev=5),
         "action.create", {"scene": "s2", "kind": "bend_torso", "start": 0, "end": 1, "rev": 5,
                           "target": {"bend": {"forward": 0.3, "lateral": 0.0, "axial": 0.0}},
                           "weight": {"kind": "increase"}, "distribution": "lower_back"}),
        (lambda s: s.action_update("s2", 3, end=2.0, label="longer"), "action.update",
         {"scene": "s2", "action": 3, "end": 2.0, "label": "longer"}),
        (lambda s: s.action_delete("s2", 3), "action.delete", {"scene": "s2", "action": 3}),
        (lambda s: s.action_list("s2"), "action.list", {"scene": "s2"}),
        (lambda s: s.timeline_set("s2", frame_rate=30), "timeline.set",
         {"scene": "s2", "settings": {"frame_rate": 30}}),
        (lambda s: s.macro_shift_weight("s2", "left", duration=0.8), "macro.shift_weight",
         {"scene": "s2", "foot": "left", "duration": 0.8}),
        (lambda s: s.macro_step("s2", "right", direction="side", distance=0.2, start=1.0),
         "macro.step", {"scene": "s2", "foot": "right", "direction": "side", "distance": 0.2,
                        "start": 1.0}),
        (lambda s: s.macro_turn("s2", 1.57), "macro.turn", {"scene": "s2", "angle": 1.57}),
        (lambda s: s.clock_get("s2"), "clock.get", {"scene": "s2"}),
        (lambda s: s.clock_play("s2", from_=0.0, rate=2.0, loop=(0.5, 1.0)), "clock.play",
         {"scene": "s2", "from": 0.0, "rate": 2.0, "loop": {"begin": 0.5, "end": 1.0}}),
        (lambda s: s.clock_play("s2", loop=False), "clock.play", {"scene": "s2", "loop": False}),
        (lambda s: s.clock_pause("s2"), "clock.pause", {"scene": "s2"}),
        (lambda s: s.clock_seek("s2", 0.75), "clock.seek", {"scene": "s2", "t": 0.75}),
        (lambda s: s.clock_step("s2"), "clock.step", {"scene": "s2"}),
        (lambda s: s.clock_step("s2", -1 / 60), "clock.step", {"scene": "s2", "dt": -1 / 60}),
        (lambda s: s.clock_freeze("s2"), "clock.freeze", {"scene": "s2"}),
        (lambda s: s.scene_export("s2", fps=30, from_=0.0, to=1.5, units="cm"), "scene.export",
         {"scene": "s2", "format": "bvh", "fps": 30, "from": 0.0, "to": 1.5, "units": "cm"}),
    ]
    with FakeServer(timeline_server) as server, stance.connect(server.url, timeout=2) as s:
        results = []
        for i, (call, method, params) in enumerate(calls):
            results.append(call(s))
            msg = server.received[i]
            assert (msg["method"], msg["params"]) == (method, params), method
    created = results[0]
    assert isinstance(created, stance.TimelineEdit)
    assert created.rev == 6 and created.duration == 1.5 and created.frame.seq == 5
    a = created.action
    assert (a.id, a.kind, a.site, a.start, a.end, a.duration) == (3, "reach", "right_palm", 0.5,
                                                                  1.5, 1.0)
    assert a.target == {"position": [0, 1, 0.4]} and a.profile["kind"] == "linear"
    assert results[3].data == {"deleted": 3} and results[3].action is None
    timeline = results[4]
    assert isinstance(timeline, stance.Timeline) and timeline.action(3) == a
    assert timeline.settings["frame_rate"] == 60.0
    with pytest.raises(KeyError):
        timeline.action(99)
    assert [x.id for x in results[6].actions] == [3, 4]
    clock = results[9]
    assert clock.clock == stance.ClockState("running", 0.75, 2.0, True, False, 0.0, 0.0)
    assert clock.duration == 1.5 and clock.frame.rev == 2
    export = results[-1]
    assert (export.format, export.fps, export.frames, export.start, export.end) == (
        "bvh", 30.0, 46, 0.0, 1.5)


def test_export_save(tmp_path):
    e = stance.Export("bvh", 30.0, 2, 0.0, 1 / 30, "Xrotation Zrotation Yrotation",
                      "HIERARCHY\nROOT pelvis\n")
    e.save(tmp_path / "x.bvh")
    assert (tmp_path / "x.bvh").read_text() == "HIERARCHY\nROOT pelvis\n"


def test_wait_stopped_polls_the_clock():
    polls = []

    def handler(conn, msg):
        polls.append(msg)
        playing = len(polls) < 3
        conn.result(msg["id"], {"clock": dict(CLOCK, playing=playing), "duration": 1.5})

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        answer = s.wait_stopped("s2", timeout=2)
        assert not answer.clock.playing and len(polls) == 3
        assert all(m["method"] == "clock.get" for m in polls)

    def forever(conn, msg):
        conn.result(msg["id"], {"clock": CLOCK, "duration": 1.5})

    with FakeServer(forever) as server, stance.connect(server.url, timeout=2) as s:
        with pytest.raises(stance.StanceTimeout):
            s.wait_stopped("s2", timeout=0.2)


# ---- behaviours and the scene state -------------------------------------------------------

EXAMPLES = Path(__file__).resolve().parents[3] / "protocol" / "examples"


def example_result(name: str) -> dict:
    """The ``result`` of protocol/examples/<name>.json (answers as the server writes them)."""
    return json.loads((EXAMPLES / f"{name}.json").read_text())["result"]


BEHAVIORS = example_result("behavior.get.response")

# scene.get's example, with one constraint (constraint.list's first) and one action
# (action.list's) added so that those are parsed too.
SCENE_STATE = example_result("scene.get.response")
SCENE_STATE["constraints"] = example_result("constraint.list.response")["constraints"][:1]
SCENE_STATE["next_constraint_id"] = SCENE_STATE["constraints"][0]["id"] + 1
SCENE_STATE["timeline"] = dict(SCENE_STATE["timeline"],
                               actions=example_result("action.list.response")["actions"][:1])
SCENE_STATE["timeline"]["next_id"] = SCENE_STATE["timeline"]["actions"][0]["id"] + 1

REST_BEHAVIORS = {
    "dominant_foot": "left",
    "left": stance.FootGoal((0.0905143, -1.38778e-17, 0.11665), 0.0, True, 0.0),
    "right": stance.FootGoal((-0.0905143, -1.38778e-17, 0.11665), 0.0, True, 0.0),
    "weights": stance.BehaviorWeights(foot=1000.0, balance=300.0, hold=1.0),
}


def check_rest_behaviors(b, height, point_z):
    """`b` is the Behaviors record of a scene at rest (the examples' answers)."""
    assert isinstance(b, stance.Behaviors)
    assert b.dominant_foot == "left"
    assert set(b.feet) == {"left", "right"}
    assert b.feet["left"] == REST_BEHAVIORS["left"]
    assert b.feet["right"] == REST_BEHAVIORS["right"]
    assert isinstance(b.feet["right"].position, tuple) and b.feet["right"].heading == 0.0
    assert b.balance == stance.BalanceSettings(
        mode="fixed", method="exact", point=(4.27009e-19, 0.0, point_z), weight=0.5,
        hold_height=False, height=height, tolerance=0.0001, max_outer_iterations=8)
    assert isinstance(b.balance.max_outer_iterations, int)
    assert (b.pelvis_hold, b.torso_hold, b.head_hold) == (True, False, False)
    assert b.pelvis_orientation == b.torso_orientation == b.head_orientation == (0, 0, 0, 1)
    assert b.bend == stance.Bend(active=False, forward=0.0, lateral=0.0, axial=0.0,
                                 distribution={"from": 0, "to": 16, "initiator": 2,
                                               "resistor": -1, "resistance": 0.0,
                                               "spread": 0.0, "zero_interpolation": True})
    assert b.weights == REST_BEHAVIORS["weights"]


def test_behavior_get_is_parsed_into_behaviors():
    def handler(conn, msg):
        conn.result(msg["id"], BEHAVIORS)

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        b = s.behavior_get("s2")
        (msg,) = server.received
        assert (msg["method"], msg["params"]) == ("behavior.get", {"scene": "s2"})
    check_rest_behaviors(b, height=0.983208, point_z=0.0128367)
    assert b.raw == BEHAVIORS
    assert "raw" not in repr(b) and "dominant_foot='left'" in repr(b)
    with pytest.raises(AttributeError):
        b.pelvis_hold = False  # frozen


def test_behavior_set_data_reads_as_behaviors():
    answer = dict(BEHAVIORS, rev=3, frame=dict(FRAME, rev=3),
                  head_hold=True, bend=dict(BEHAVIORS["bend"], active=True, forward=0.4))

    def handler(conn, msg):
        conn.result(msg["id"], answer)

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        edit = s.behavior_set("s2", head_hold=True, bend={"forward": 0.4})
    assert edit.rev == 3 and edit.frame.rev == 3
    b = stance.Behaviors.from_json(edit.data)
    assert b.head_hold and b.bend.active and b.bend.forward == 0.4
    assert b.feet["left"] == REST_BEHAVIORS["left"]


def test_scene_get_is_parsed_into_the_scene_state():
    def handler(conn, msg):
        conn.result(msg["id"], SCENE_STATE)

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        state = s.scene_get("s2")
        (msg,) = server.received
        assert (msg["method"], msg["params"]) == ("scene.get", {"scene": "s2"})
    assert isinstance(state, stance.SceneState)
    assert (state.id, state.name, state.rev) == ("s2", "tall woman", 0)
    assert state.figure == {"stature": 1.8, "mass": 65.0, "sex": "female"}
    assert (state.undo, state.redo, state.next_constraint_id) == (0, 0, 2)
    assert state.posture == stance.Posture(q=(0.0,) * 88, root_site="left_ball",
                                           root_position=(0.0905143, -1.38778e-17, 0.11665),
                                           root_orientation=(0.0, 0.0, 0.0, 1.0))
    check_rest_behaviors(state.behaviors, height=0.980807, point_z=0.00675454)
    (c,) = state.constraints
    assert isinstance(state.constraints, tuple) and isinstance(c, stance.Constraint)
    assert (c.id, c.kind, c.name, c.site, c.site_point) == (1, "position", "reach",
                                                            "right_palm", (0.0, 0.0, 0.0))
    assert c.target == {"position": [-0.25, 1.3, 0.45]} and c.length_scale == 0.2
    timeline = state.timeline
    assert isinstance(timeline, stance.Timeline)
    (a,) = timeline.actions
    assert timeline.action(1) == a and (a.kind, a.site, a.start, a.end) == (
        "reach", "right_palm", 0.0, 1.0)
    assert a.label == "reach for the cup" and a.profile == {"accel": 0.3, "kind": "ease_in_out"}
    assert timeline.settings == {"cross_fade": True, "frame_rate": 60.0}
    assert timeline.next_id == 2
    assert timeline.duration == 1.0, "scene.get's timeline has no duration: the last end"
    assert timeline.picture == {}
    frame = state.frame
    assert isinstance(frame, stance.Frame)
    assert (frame.scene, frame.seq, frame.rev, frame.t) == ("s2", 0, 0, 0.0)
    assert frame.com == (4.27009e-19, 0.980807, 0.00675454) and len(frame.q) == 88
    assert frame.root.position == (0.0, 0.901001, 0.0)
    assert frame.balance.inside and frame.balance.margin == 0.0517566
    assert frame.solve.status == "converged" and len(frame.support_polygon) == 8
    assert state.raw == SCENE_STATE and "raw" not in repr(state)


def test_scene_get_of_an_empty_timeline():
    answer = dict(SCENE_STATE, constraints=[], next_constraint_id=1,
                  timeline={"actions": [], "next_id": 1,
                            "settings": {"cross_fade": True, "frame_rate": 60.0}})

    def handler(conn, msg):
        conn.result(msg["id"], answer)

    with FakeServer(handler) as server, stance.connect(server.url, timeout=2) as s:
        state = s.scene_get("s2")
    assert state.constraints == () and state.timeline.actions == ()
    assert state.timeline.duration == 0.0 and state.timeline.next_id == 1
