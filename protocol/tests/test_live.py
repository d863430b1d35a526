"""Drift between the server and the documentation: every example request of protocol/examples/
is sent to a real stance-server (its scene, constraint, action and subscription ids and revision
replaced by the ones the server handed out), and every response and every notification that
arrives — on the sending connection and on a second client watching the same scene — must
validate against its schema. Every invalid example request must be refused by the server too
(with a valid error response), except the few the server is known to accept (SERVER_ACCEPTS,
listed in PROTOCOL.md's "Schemas and examples"). Also: the errors a well-formed request can
meet, playback frames and clock.stopped."""

import copy

import pytest

from conftest import EXAMPLES_DIR, INVALID_DIR, load_json

# The order in which the valid example requests are sent (every one must be listed: see
# test_every_request_example_is_sent). Each is sent by client A; B watches the scene.
SEQUENCE = [
    "scene.list.request",
    "scene.list.request.no_params",
    "scene.create.request",  # the scene every later example acts on
    "scene.get.request",
    "figure.describe.request",
    "pose.get.request",
    "pose.set.request",
    "constraint.add.request",  # its id is the one later examples use
    "constraint.add.request.pose",
    "constraint.add.request.aim",
    "constraint.add.request.dof_value",
    "constraint.list.request",
    "constraint.update.request",
    "goal.move.request",
    "goal.move.request.notification",
    "constraint.remove.request",
    "behavior.get.request",
    "behavior.set.request",
    "behavior.set.request.bend",
    "manipulate.bend_torso.request",
    "manipulate.rotate_pelvis.request",
    "manipulate.move_com.request",
    "manipulate.move_com.request.position",
    "manipulate.rise_onto_toes.request",
    "manipulate.move_foot.request",
    "manipulate.raise_heel.request",
    "scene.undo.request",
    "scene.redo.request",
    "manipulate.reset.request",
    "action.create.request",  # its id is the one later examples use
    "action.create.request.bend_torso",
    "action.create.request.constraint",
    "action.list.request",
    "action.update.request",
    "timeline.set.request",
    "macro.shift_weight.request",
    "macro.step.request",
    "macro.turn.request",
    "scene.export.request",
    "clock.get.request",
    "clock.play.request",
    "clock.pause.request",
    "clock.play.request.no_loop",
    "clock.seek.request",
    "clock.step.request",
    "clock.freeze.request",
    "action.delete.request",
    "frames.subscribe.request",
    "frames.unsubscribe.request",
    "scene.delete.request",
]

# Invalid examples (schema-invalid) that the server nevertheless accepts: documented leniencies.
# The test checks they are still accepted, so that this list cannot go stale.
SERVER_ACCEPTS = {
    "constraint.add.request.unused_target_field",
    "constraint.update.request.id_field",
}


# Methods that other clients are not told of with scene.changed (every other one is: the edits,
# and the clock's changes, which are not edits).
QUIET = {"scene.list", "scene.create", "scene.get", "figure.describe", "pose.get",
         "constraint.list", "behavior.get", "action.list", "scene.export", "clock.get",
         "frames.subscribe", "frames.unsubscribe"}


def short(message):
    text = str(message)
    return text if len(text) < 400 else text[:400] + "..."


def method_of(example):
    return example["method"]


class Session:
    """Sends examples with the live server's ids substituted, and checks what comes back."""

    def __init__(self, client, validators):
        self.client = client
        self.validators = validators
        self.scene = None
        self.rev = None
        self.constraint = None
        self.subscription = None
        self.action = None
        self.edits = []  # methods of the accepted edits, for scene.changed

    def adjust(self, message):
        message = copy.deepcopy(message)
        params = message.get("params")
        if not isinstance(params, dict):
            return message
        # Only well-typed values are replaced: an invalid example's bad id stays as it is.
        if isinstance(params.get("scene"), str) and self.scene is not None:
            params["scene"] = self.scene
        for key in ("constraint", "action", "subscription", "rev"):
            value = params.get(key)
            ok = isinstance(value, int) and not isinstance(value, bool) and value >= 0
            if ok and getattr(self, key) is not None:
                params[key] = getattr(self, key)
        return message

    def check(self, schema, message, what):
        errors = self.validators.errors(schema, message)
        assert not errors, f"{what} does not match {schema}:\n  " + "\n  ".join(errors)

    def send(self, message):
        """Sends an adjusted example; returns the checked response (None for a notification)."""
        message = self.adjust(message)
        method = method_of(message)
        if "id" not in message:
            self.client.send(message)
            if method == "goal.move":
                self.edits.append(method)
            return None
        reply = self.client.call(message)
        assert "result" in reply, f"{method} was refused: {short(reply)}"
        self.check(method + ".response.json", reply, f"the response to {method}")
        result = reply["result"]
        if method == "scene.create":
            self.scene = result["scene"]
        if method == "constraint.add" and self.constraint is None:
            self.constraint = result["constraint"]["id"]
        if method == "action.create" and self.action is None:
            self.action = result["action"]["id"]
        if method == "frames.subscribe":
            self.subscription = result["subscription"]
        if method not in QUIET:
            self.edits.append(method)
        if method in ("scene.create", "scene.get") or "rev" in result:
            self.rev = result["rev"]
        return reply

    def check_notifications(self, client=None):
        for n in (client or self.client).notifications:
            self.check(n["method"] + ".json", n, f"the notification {n['method']}")


def run_sequence(a, b, validators, record=None):
    """Sends SEQUENCE from client a while client b watches the scene; `record`, when given,
    collects {example stem: (request sent, response)}."""
    s = Session(a, validators)
    for stem in SEQUENCE:
        example = load_json(EXAMPLES_DIR / (stem + ".json"))
        sent = s.adjust(example)
        reply = s.send(example)
        if record is not None:
            record[stem] = (sent, reply)
        if stem == "scene.create.request":
            # b becomes a client of the scene: it gets scene.changed for a's edits from now on.
            watch = b.call({"jsonrpc": "2.0", "method": "scene.get",
                            "params": {"scene": s.scene}})
            s.check("scene.get.response.json", watch, "the response to scene.get")
        if stem == "goal.move.request.notification":
            # No response; its solve shows as a scene.changed to b with a newer revision.
            old = s.rev
            changed = b.wait_for(lambda n: n.get("method") == "scene.changed"
                                 and n["params"]["what"] == "goal.move"
                                 and n["params"]["rev"] > old)
            s.rev = changed["params"]["rev"]
        if stem == "frames.subscribe.request":
            a.wait_for(lambda n: n.get("method") == "frame"
                       and n["params"]["subscription"] == s.subscription)
    b.wait_for(lambda n: n.get("method") == "scene.changed"
               and n["params"]["what"] == "scene.delete")
    return s


def test_every_request_example_is_sent():
    examples = sorted(p.name[: -len(".json")] for p in EXAMPLES_DIR.glob("*.request*.json"))
    assert sorted(SEQUENCE) == examples


def test_hello_matches_schema(connect, validators):
    c = connect()
    assert not validators.errors("server.hello.json", c.hello)


def test_example_requests_and_their_notifications(connect, validators):
    a, b = connect(), connect()
    s = run_sequence(a, b, validators)
    s.check_notifications(a)
    s.check_notifications(b)
    # b heard of every edit a made, once each, with a's revisions, and nothing else.
    # (clock.stopped, which the server sends when playback reaches the end, is not a's.)
    changed = [n["params"] for n in b.notifications
               if n["method"] == "scene.changed" and n["params"]["what"] != "clock.stopped"]
    assert [c["what"] for c in changed] == s.edits
    assert all(c["scene"] == s.scene for c in changed)
    revs = [c["rev"] for c in changed if not c["what"].startswith("clock.")]
    assert revs[:-1] == sorted(set(revs[:-1]))  # each edit a new revision
    assert revs[-1] == revs[-2]  # the delete names the revision the scene ended at
    # a got at least one frame of its subscription, with the fields it asked for only.
    frames = [n["params"] for n in a.notifications if n["method"] == "frame"]
    assert frames
    sub = load_json(EXAMPLES_DIR / "frames.subscribe.request.json")["params"]["fields"]
    for f in frames:
        assert set(f) == {"subscription", "scene", "seq", "t", "rev", *sub}


def test_frames_with_default_and_every_field(connect, validators):
    a = connect()
    default = a.call({"jsonrpc": "2.0", "method": "frames.subscribe",
                      "params": {"scene": "default"}})
    fields = a.hello["params"]["capabilities"]["frame_fields"]
    every = a.call({"jsonrpc": "2.0", "method": "frames.subscribe",
                    "params": {"scene": "default", "fields": fields, "max_hz": 10}})
    for reply in (default, every):
        assert not validators.errors("frames.subscribe.response.json", reply)
    ids = {default["result"]["subscription"], every["result"]["subscription"]}
    got = {}
    while set(got) != ids:
        f = a.wait_for(lambda n: n.get("method") == "frame"
                       and n["params"]["subscription"] not in got)
        got[f["params"]["subscription"]] = f
    for f in got.values():
        assert not validators.errors("frame.json", f)
    assert "segments" not in got[default["result"]["subscription"]]["params"]
    full = got[every["result"]["subscription"]]["params"]
    assert set(fields) <= set(full)
    describe = a.call({"jsonrpc": "2.0", "method": "figure.describe",
                       "params": {"scene": "default"}})["result"]
    assert len(full["q"]) == len(describe["dof_order"])
    assert len(full["segments"]) == len(describe["segments"])


def invalid_requests():
    return sorted(p for p in INVALID_DIR.glob("*.request*.json"))


@pytest.mark.parametrize("path", invalid_requests(), ids=lambda p: p.name[: -len(".json")])
def test_invalid_request_is_refused(path, connect, validators):
    a = connect()
    s = Session(a, validators)
    s.scene = a.call({"jsonrpc": "2.0", "method": "scene.create", "params": {}})["result"]["scene"]
    s.constraint = a.call({"jsonrpc": "2.0", "method": "constraint.add", "params": {
        "scene": s.scene, "kind": "position", "site": "right_palm",
        "target": {"position": [-0.2, 1.2, 0.4]}}})["result"]["constraint"]["id"]
    s.action = a.call({"jsonrpc": "2.0", "method": "action.create", "params": {
        "scene": s.scene, "kind": "raise_heel", "foot": "left",
        "target": {"angle": 0.2}}})["result"]["action"]["id"]
    name = path.name[: -len(".json")]
    message = s.adjust(load_json(path))
    if isinstance(message.get("id"), (bool, dict, list)):
        # An id the server cannot echo: the error answers with a null id.
        a.send(message)
        reply = a.next_response()
        assert reply["id"] is None
    else:
        reply = a.call(message)
    if name in SERVER_ACCEPTS:
        assert "result" in reply, f"the server now refuses {name}: drop it from SERVER_ACCEPTS"
        return
    assert "error" in reply, f"the server accepted {name}: {short(reply)}"
    errors = validators.errors("error.response.json", reply)
    assert not errors, errors


def test_error_responses(connect, validators):
    """The errors PROTOCOL.md lists that a well-formed request can meet, each with its data."""
    a = connect()
    scene = a.call({"jsonrpc": "2.0", "method": "scene.create", "params": {}})["result"]["scene"]
    constraint = a.call({"jsonrpc": "2.0", "method": "constraint.add", "params": {
        "scene": scene, "kind": "com_over_point", "target": {"position": [0, 0, 0]}}})
    assert "result" in constraint, short(constraint)
    c = constraint["result"]["constraint"]["id"]
    rev = constraint["result"]["rev"]
    cases = [
        ({"method": "scene.fly", "params": {}}, -32601, {"method": "scene.fly"}),
        ({"method": "scene.get", "params": {"scene": "nope"}}, -32001, {"field": "scene"}),
        ({"method": "constraint.remove", "params": {"scene": scene, "constraint": c + 1}}, -32002,
         {"field": "constraint"}),
        ({"method": "action.delete", "params": {"scene": scene, "action": 99}}, -32003,
         {"field": "action"}),
        ({"method": "constraint.add", "params": {
            "scene": scene, "kind": "position", "site": "third_hand",
            "target": {"position": [0, 1, 0]}}}, -32004, {"field": "site"}),
        ({"method": "pose.set", "params": {"scene": scene, "rev": rev + 5, "dofs": {}}}, -32005,
         {"field": "rev", "rev": rev}),
        ({"method": "scene.redo", "params": {"scene": scene}}, -32010, None),
        ({"method": "frames.unsubscribe", "params": {"scene": scene, "subscription": 99}},
         -32011, {"field": "subscription"}),
        ({"method": "goal.move", "params": {"scene": scene, "constraint": c,
                                            "position": [0, 1, "x"]}}, -32602,
         {"field": "position[2]"}),
        ({"method": "scene.export", "params": {"scene": scene, "fps": 240, "to": 500}}, -32007,
         {"field": "to", "limit": 100000}),
    ]
    for message, code, data in cases:
        reply = a.call({"jsonrpc": "2.0", **message})
        assert not validators.errors("error.response.json", reply), short(reply)
        assert reply["error"]["code"] == code, short(reply)
        assert reply["error"].get("data") == data, short(reply)
    # Envelope errors: not JSON, not a request, a batch.
    for text, code in (("{", -32700), ("[1]", -32600), ('{"jsonrpc":"2.0","id":3}', -32600)):
        a.ws.send(text)
        reply = a.next_response()
        assert not validators.errors("error.response.json", reply), reply
        assert reply["error"]["code"] == code, reply


def test_playback_frames_and_clock_stopped(connect, validators):
    """While the clock plays, frames carry the timeline's time; at the end of the sequence every
    client of the scene, the player included, is told clock.stopped."""
    a, b = connect(), connect()
    scene = a.call({"jsonrpc": "2.0", "method": "scene.create", "params": {}})["result"]["scene"]
    made = a.call({"jsonrpc": "2.0", "method": "action.create", "params": {
        "scene": scene, "kind": "raise_heel", "foot": "right", "start": 0, "end": 0.5,
        "target": {"angle": 0.4}}})
    assert not validators.errors("action.create.response.json", made), short(made)
    sub = b.call({"jsonrpc": "2.0", "method": "frames.subscribe",
                  "params": {"scene": scene, "fields": ["q", "solve"]}})
    assert not validators.errors("frames.subscribe.response.json", sub), short(sub)
    play = a.call({"jsonrpc": "2.0", "method": "clock.play", "params": {"scene": scene,
                                                                       "rate": 2}})
    assert not validators.errors("clock.play.response.json", play), short(play)
    assert play["result"]["clock"]["playing"] is True
    for client in (a, b):
        stopped = client.wait_for(lambda n: n.get("method") == "scene.changed"
                                  and n["params"]["what"] == "clock.stopped")
        assert not validators.errors("scene.changed.json", stopped)
    b.wait_for(lambda n: n.get("method") == "frame" and n["params"]["t"] >= 0.5)
    frames = [n for n in b.notifications if n["method"] == "frame"]
    for f in frames:
        assert not validators.errors("frame.json", f), short(f)
    ts = [f["params"]["t"] for f in frames]
    assert ts == sorted(ts) and ts[-1] == pytest.approx(0.5)
    got = a.call({"jsonrpc": "2.0", "method": "clock.get", "params": {"scene": scene}})
    assert not validators.errors("clock.get.response.json", got), short(got)
    assert got["result"]["clock"]["playing"] is False
