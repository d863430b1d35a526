"""Small immutable records for what the Stance server sends back.

Units are SI (metres, radians, seconds, kilograms); positions are ``(x, y, z)`` tuples in world
(+Y up, +Z forward, +X the figure's left) and orientations unit quaternions ``(x, y, z, w)``.
Every record built from a server message keeps that message in ``raw`` (not compared, not
printed), so fields this version of the client does not model are still reachable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

__all__ = [
    "Vec3",
    "Quat",
    "SitePose",
    "BalanceInfo",
    "SolveInfo",
    "Frame",
    "Pose",
    "Edit",
    "Constraint",
    "ConstraintEdit",
    "SceneInfo",
    "FootGoal",
    "BalanceSettings",
    "Bend",
    "BehaviorWeights",
    "Behaviors",
    "Posture",
    "SceneState",
    "Figure",
    "Hello",
    "Action",
    "TimelineEdit",
    "Timeline",
    "ClockState",
    "ClockAnswer",
    "Export",
    "distance",
]

Vec3 = Tuple[float, float, float]
Quat = Tuple[float, float, float, float]


def _vec3(v: Any) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def _quat(v: Any) -> Quat:
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]))


def _opt_vec3(v: Any) -> Optional[Vec3]:
    return None if v is None else _vec3(v)


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    """Euclidean distance between two points, m."""
    if len(a) != len(b):
        raise ValueError(f"distance: points of {len(a)} and {len(b)} coordinates")
    return math.sqrt(sum((float(x) - float(y)) ** 2 for x, y in zip(a, b)))


@dataclass(frozen=True)
class SitePose:
    """The world pose of a site (or of the root segment)."""

    position: Vec3  #: m, world
    orientation: Quat  #: unit quaternion (x, y, z, w), world

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "SitePose":
        return cls(_vec3(d["position"]), _quat(d["orientation"]))


@dataclass(frozen=True)
class BalanceInfo:
    """How the centre of mass stands over the feet in a frame."""

    point: Vec3  #: the balance point on the floor (y = 0), m
    inside: bool  #: the centre of mass is over the support polygon
    margin: float  #: signed distance of the COM's floor projection inside the polygon, m
    error: float  #: horizontal distance between the COM and the balance point, m

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "BalanceInfo":
        return cls(_vec3(d["point"]), bool(d["inside"]), float(d["margin"]), float(d["error"]))


@dataclass(frozen=True)
class SolveInfo:
    """The report of the solve that produced a frame."""

    status: str  #: "converged", "minimum", "stalled", "iteration_limit", "time_limit"
    iterations: int  #: solver iterations
    outer_iterations: int  #: balance loop iterations
    energy: float  #: final weighted constraint energy
    micros: float  #: wall time of the solve, microseconds
    #: a solve stuck with a behaviour unmet is tried again (from rest, then from a fixed posture
    #: drawn within the limits): "none" (not tried), "kept" (a retry at least halved the energy)
    #: or "discarded" (the first try stands)
    restart: str = "none"

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "SolveInfo":
        return cls(
            str(d["status"]),
            int(d["iterations"]),
            int(d["outer_iterations"]),
            float(d["energy"]),
            float(d["micros"]),
            str(d.get("restart", "none")),
        )


@dataclass(frozen=True)
class Frame:
    """One posture of a scene: a ``frame`` notification, or the ``frame`` of an edit's answer.

    Fields a subscription did not ask for (``frames.subscribe`` ``fields``) are ``None``.
    """

    scene: str  #: scene id
    seq: int  #: the scene's frame counter (increases with every solve)
    t: float  #: scene time, s
    rev: int  #: the scene revision the frame shows
    root: Optional[SitePose] = None  #: world pose of the model's root segment (the pelvis)
    q: Optional[Tuple[float, ...]] = None  #: DOF values in figure.describe's dof_order
    com: Optional[Vec3] = None  #: centre of mass, m, world
    balance: Optional[BalanceInfo] = None
    support_polygon: Optional[Tuple[Vec3, ...]] = None  #: floor points, counter-clockwise
    solve: Optional[SolveInfo] = None
    #: every segment's world pose (px, py, pz, qx, qy, qz, qw), figure.describe order; opt-in
    segments: Optional[Tuple[Tuple[float, ...], ...]] = None
    subscription: Optional[int] = None  #: the subscription it came on (notifications only)
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Frame":
        def opt(key: str, convert: Any) -> Any:
            v = d.get(key)
            return None if v is None else convert(v)

        return cls(
            scene=str(d.get("scene", "")),
            seq=int(d.get("seq", 0)),
            t=float(d.get("t", 0.0)),
            rev=int(d.get("rev", 0)),
            root=opt("root", SitePose.from_json),
            q=opt("q", lambda v: tuple(float(x) for x in v)),
            com=opt("com", _vec3),
            balance=opt("balance", BalanceInfo.from_json),
            support_polygon=opt("support_polygon", lambda v: tuple(_vec3(p) for p in v)),
            solve=opt("solve", SolveInfo.from_json),
            segments=opt("segments", lambda v: tuple(tuple(float(x) for x in s) for s in v)),
            subscription=opt("subscription", int),
            raw=dict(d),
        )


@dataclass(frozen=True)
class Pose:
    """``pose.get``'s answer: the current frame and the world pose of each site asked for."""

    frame: Frame
    sites: Dict[str, SitePose]

    def position(self, site: str) -> Vec3:
        """The world position of `site` (one of those asked for), m."""
        return self.sites[site].position

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Pose":
        sites = {name: SitePose.from_json(p) for name, p in (d.get("sites") or {}).items()}
        return cls(Frame.from_json(d), sites)


@dataclass(frozen=True)
class Edit:
    """The answer to an accepted edit: the scene's new revision and the solved frame.

    ``data`` holds the method-specific rest of the answer (e.g. the behaviours for
    ``behavior.set``, read with ``Behaviors.from_json(edit.data)``; ``removed`` for
    ``constraint.remove``).
    """

    rev: int
    frame: Optional[Frame]
    data: Dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Edit":
        rest = {k: v for k, v in d.items() if k not in ("rev", "frame")}
        frame = d.get("frame")
        return cls(int(d["rev"]), None if frame is None else Frame.from_json(frame), rest)


@dataclass(frozen=True)
class Constraint:
    """A user constraint of a scene (``constraint.list``, ``constraint.add``)."""

    id: int
    kind: str  #: position, orientation, pose, axis_align, aim, point_on_plane, ...
    name: str
    target: Dict[str, Any]  #: position / orientation / axis / value, as the kind uses them
    weight: float
    length_scale: float  #: m per rad for angular residuals
    site: Optional[str] = None  #: the end effector (not for com_* and dof_value kinds)
    site_point: Optional[Vec3] = None  #: point in the site frame, m
    site_axis: Optional[Vec3] = None  #: axis_align and aim
    dof: Optional[str] = None  #: dof_value
    dofs: Optional[Tuple[str, ...]] = None  #: the DOFs it may move (None: the default chain)
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Constraint":
        return cls(
            id=int(d["id"]),
            kind=str(d["kind"]),
            name=str(d.get("name", "")),
            target=dict(d.get("target") or {}),
            weight=float(d.get("weight", 1.0)),
            length_scale=float(d.get("length_scale", 0.0)),
            site=d.get("site"),
            site_point=_opt_vec3(d.get("site_point")),
            site_axis=_opt_vec3(d.get("site_axis")),
            dof=d.get("dof"),
            dofs=None if d.get("dofs") is None else tuple(d["dofs"]),
            raw=dict(d),
        )


@dataclass(frozen=True)
class ConstraintEdit:
    """The answer to ``constraint.add`` / ``constraint.update``."""

    constraint: Constraint
    rev: int
    frame: Optional[Frame]

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "ConstraintEdit":
        frame = d.get("frame")
        return cls(
            Constraint.from_json(d["constraint"]),
            int(d["rev"]),
            None if frame is None else Frame.from_json(frame),
        )


@dataclass(frozen=True)
class SceneInfo:
    """A scene as ``scene.list`` and ``scene.create`` name it."""

    id: str
    name: str
    rev: Optional[int] = None  #: only from scene.create


@dataclass(frozen=True)
class FootGoal:
    """Where the foot behaviour holds one foot (``behaviors.feet.left`` / ``.right``)."""

    position: Vec3  #: the ball of the foot (the ``<side>_ball`` site), m, world
    heading: float  #: rotation about +Y from facing +Z, rad
    heading_free: bool  #: the sole is held flat but free to twist (the heading is not held)
    heel_raise: float  #: heel up about the ball's lateral axis, rad (0 ... 1.2)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "FootGoal":
        return cls(_vec3(d["position"]), float(d["heading"]), bool(d["heading_free"]),
                   float(d["heel_raise"]))


@dataclass(frozen=True)
class BalanceSettings:
    """The balance behaviour (``behaviors.balance``)."""

    mode: str  #: "off", "fixed" (the COM over ``point``), "float" (between the feet by ``weight``)
    method: str  #: "exact" (the COM's own Jacobian) or "fixed_point" (the paper's loop)
    point: Vec3  #: fixed: the balance point on the floor, m, world
    weight: float  #: float: 0 = all weight on the left foot ... 1 = on the right
    hold_height: bool  #: the centre of mass is also held at ``height``
    height: float  #: the centre of mass height goal, m
    tolerance: float  #: fixed_point: accept when the COM is this close to the point held, m
    max_outer_iterations: int  #: fixed_point: cap on solve-recompute rounds

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "BalanceSettings":
        return cls(
            mode=str(d["mode"]),
            method=str(d["method"]),
            point=_vec3(d["point"]),
            weight=float(d["weight"]),
            hold_height=bool(d["hold_height"]),
            height=float(d["height"]),
            tolerance=float(d["tolerance"]),
            max_outer_iterations=int(d["max_outer_iterations"]),
        )


@dataclass(frozen=True)
class Bend:
    """The torso bend behaviour (``behaviors.bend``): absolute total angles, rad."""

    active: bool  #: the torso is bent (the spine DOFs are set and held)
    forward: float  #: flexion, rad
    lateral: float  #: lateral bend, rad
    axial: float  #: axial twist, rad
    #: how the bend spreads over the spine: {from, to, initiator, resistor, resistance, spread,
    #: zero_interpolation}, as the server sends it
    distribution: Dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Bend":
        return cls(bool(d["active"]), float(d["forward"]), float(d["lateral"]),
                   float(d["axial"]), dict(d.get("distribution") or {}))


@dataclass(frozen=True)
class BehaviorWeights:
    """The weights of the behaviours' terms in the solve (``behaviors.weights``)."""

    foot: float  #: foot position and sole orientation
    balance: float  #: centre of mass over the balance point
    hold: float  #: pelvis, torso and head orientation holds

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "BehaviorWeights":
        return cls(float(d["foot"]), float(d["balance"]), float(d["hold"]))


@dataclass(frozen=True)
class Behaviors:
    """The passive behaviours of a scene: ``behavior.get``'s answer, ``scene.get``'s
    ``behaviors``, and the ``data`` of ``behavior.set``'s :class:`Edit` (read it with
    ``Behaviors.from_json(edit.data)``). Held orientations are world rotations of the sites
    ``pelvis_centre``, ``chest`` and ``eyes_midpoint``.
    """

    dominant_foot: str  #: "left" or "right": the foot the figure is rooted at
    feet: Dict[str, FootGoal]  #: by foot: "left", "right"
    balance: BalanceSettings
    pelvis_hold: bool  #: hold the pelvis orientation
    pelvis_orientation: Quat
    torso_hold: bool  #: hold the chest orientation
    torso_orientation: Quat
    head_hold: bool  #: hold the head orientation (with the neck joints)
    head_orientation: Quat
    bend: Bend
    weights: BehaviorWeights
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Behaviors":
        return cls(
            dominant_foot=str(d["dominant_foot"]),
            feet={str(k): FootGoal.from_json(v) for k, v in d["feet"].items()},
            balance=BalanceSettings.from_json(d["balance"]),
            pelvis_hold=bool(d["pelvis_hold"]),
            pelvis_orientation=_quat(d["pelvis_orientation"]),
            torso_hold=bool(d["torso_hold"]),
            torso_orientation=_quat(d["torso_orientation"]),
            head_hold=bool(d["head_hold"]),
            head_orientation=_quat(d["head_orientation"]),
            bend=Bend.from_json(d["bend"]),
            weights=BehaviorWeights.from_json(d["weights"]),
            raw=dict(d),
        )


@dataclass(frozen=True)
class Posture:
    """A scene's stored posture (``scene.get``'s ``posture``): DOF values and where it is rooted."""

    q: Tuple[float, ...]  #: DOF values in figure.describe's dof_order
    root_site: Optional[str]  #: the site the figure is rooted at (the dominant foot's ball)
    root_position: Vec3  #: m, world
    root_orientation: Quat  #: world

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Posture":
        return cls(
            q=tuple(float(x) for x in d.get("q") or ()),
            root_site=d.get("root_site"),
            root_position=_vec3(d["root_position"]),
            root_orientation=_quat(d["root_orientation"]),
        )


@dataclass(frozen=True)
class Figure:
    """``figure.describe``'s answer: the scene's figure, its DOFs in frame order, its sites."""

    name: str
    total_mass: float  #: kg
    root_segment: str
    dof_order: Tuple[str, ...]  #: the order of Frame.q
    site_names: Tuple[str, ...]
    segment_names: Tuple[str, ...]  #: the order of Frame.segments
    joint_names: Tuple[str, ...]
    parameters: Dict[str, Any]  #: {stature, mass, sex}
    groups: Dict[str, Any]
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def dof_index(self, name: str) -> int:
        """The index of DOF `name` (e.g. ``"hip_left.flexion"``) in Frame.q; KeyError if none."""
        try:
            return self.dof_order.index(name)
        except ValueError:
            raise KeyError(f"no DOF named {name!r}") from None

    def dof_limits(self, name: str) -> Tuple[float, float]:
        """The (lower, upper) limits of DOF `name`, rad or m."""
        for joint in self.raw.get("joints", []):
            for dof in joint.get("dofs", []):
                if dof.get("name") == name:
                    return float(dof["lower"]), float(dof["upper"])
        raise KeyError(f"no DOF named {name!r}")

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Figure":
        return cls(
            name=str(d.get("name", "")),
            total_mass=float(d.get("total_mass", 0.0)),
            root_segment=str(d.get("root_segment", "")),
            dof_order=tuple(d.get("dof_order", [])),
            site_names=tuple(s["name"] for s in d.get("sites", [])),
            segment_names=tuple(s["name"] for s in d.get("segments", [])),
            joint_names=tuple(j["name"] for j in d.get("joints", [])),
            parameters=dict(d.get("parameters") or {}),
            groups=dict(d.get("groups") or {}),
            raw=dict(d),
        )


@dataclass(frozen=True)
class Hello:
    """The ``server.hello`` notification the server sends on connect."""

    protocol: str  #: "stance.v1"
    server: str  #: server name and version
    session_id: str  #: new per server process: a change after a reconnect means a restart
    connection: Optional[int]  #: this connection's id on the server
    methods: Tuple[str, ...]  #: every method the server knows
    frame_fields: Tuple[str, ...]
    limits: Dict[str, Any]  #: transport limits (message size, rate, idle timeout, queues)
    scene_limits: Dict[str, Any]
    scenes: Tuple[str, ...]  #: scene ids at connect time
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Hello":
        caps = d.get("capabilities") or {}
        return cls(
            protocol=str(d.get("protocol", "")),
            server=str(d.get("server", "")),
            session_id=str(d.get("session_id", "")),
            connection=d.get("connection"),
            methods=tuple(caps.get("methods", [])),
            frame_fields=tuple(caps.get("frame_fields", [])),
            limits=dict(d.get("limits") or {}),
            scene_limits=dict(d.get("scene_limits") or {}),
            scenes=tuple(d.get("scenes", [])),
            raw=dict(d),
        )



@dataclass(frozen=True)
class Action:
    """A timeline action (paper §6): a scripted change of one body part over [start, end] s.

    ``target``, ``weight``, ``profile`` and ``goal`` are the protocol's objects as dicts (see
    PROTOCOL.md, "Actions and the timeline").
    """

    id: int
    kind: str  #: reach, bend_torso, rotate_pelvis, move_com, move_foot, raise_heel, constraint
    start: float  #: s
    end: float  #: s
    label: str = ""
    site: Optional[str] = None  #: reach and constraint kinds
    foot: Optional[str] = None  #: move_foot, raise_heel
    target: Dict[str, Any] = field(default_factory=dict)
    weight: Dict[str, Any] = field(default_factory=dict)  #: {kind, scale, low, ramp}
    profile: Dict[str, Any] = field(default_factory=dict)  #: {kind, accel}
    distribution: Optional[str] = None  #: bend_torso
    goal: Dict[str, Any] = field(default_factory=dict)  #: constraint kind
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def duration(self) -> float:
        """end - start, s."""
        return self.end - self.start

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Action":
        return cls(
            id=int(d["id"]),
            kind=str(d["kind"]),
            start=float(d["start"]),
            end=float(d["end"]),
            label=str(d.get("label", "")),
            site=d.get("site") or None,
            foot=d.get("foot"),
            target=dict(d.get("target") or {}),
            weight=dict(d.get("weight") or {}),
            profile=dict(d.get("profile") or {}),
            distribution=d.get("distribution"),
            goal=dict(d.get("goal") or {}),
            raw=dict(d),
        )


def _frame_or_none(d: Mapping[str, Any]) -> Optional[Frame]:
    frame = d.get("frame")
    return None if frame is None else Frame.from_json(frame)


@dataclass(frozen=True)
class TimelineEdit:
    """The answer to an action, timeline or macro edit.

    ``action`` is the action created or updated (None otherwise), ``actions`` those a macro
    created; ``picture`` is the global picture of the sequence (tracks of actions per body part,
    as a UI draws it) and ``duration`` the end of the last action, s. ``data`` holds any other
    field (e.g. ``deleted``).
    """

    rev: int
    frame: Optional[Frame]
    duration: float
    picture: Dict[str, Any]
    action: Optional[Action] = None
    actions: Tuple[Action, ...] = ()
    data: Dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "TimelineEdit":
        known = ("rev", "frame", "duration", "picture", "action", "actions")
        return cls(
            rev=int(d["rev"]),
            frame=_frame_or_none(d),
            duration=float(d.get("duration", 0.0)),
            picture=dict(d.get("picture") or {}),
            action=None if not isinstance(d.get("action"), Mapping) else Action.from_json(
                d["action"]),
            actions=tuple(Action.from_json(a) for a in d.get("actions") or ()),
            data={k: v for k, v in d.items() if k not in known},
        )


@dataclass(frozen=True)
class Timeline:
    """A scene's timeline: ``action.list``'s answer (actions, settings, picture, duration), or
    ``scene.get``'s ``timeline`` (actions, settings, next_id: no picture, so ``picture`` is
    empty, and ``duration`` is the end of the last action, as the server computes it)."""

    actions: Tuple[Action, ...]
    settings: Dict[str, Any]  #: {frame_rate (Hz), cross_fade}
    picture: Dict[str, Any]
    duration: float  #: s
    next_id: Optional[int] = None  #: the id the next action gets (scene.get only)
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def action(self, action_id: int) -> Action:
        """The action with that id; KeyError when there is none."""
        for a in self.actions:
            if a.id == action_id:
                return a
        raise KeyError(f"no action {action_id}")

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Timeline":
        actions = tuple(Action.from_json(a) for a in d.get("actions") or ())
        duration = d.get("duration")
        if duration is None:
            duration = max([0.0] + [a.end for a in actions])
        next_id = d.get("next_id")
        return cls(
            actions=actions,
            settings=dict(d.get("settings") or {}),
            picture=dict(d.get("picture") or {}),
            duration=float(duration),
            next_id=None if next_id is None else int(next_id),
            raw=dict(d),
        )


@dataclass(frozen=True)
class SceneState:
    """``scene.get``'s answer: the whole state of a scene and its current frame."""

    id: str  #: scene id
    name: str
    rev: int
    figure: Dict[str, Any]  #: the figure's parameters {stature (m), mass (kg), sex}
    posture: Posture
    behaviors: Behaviors
    constraints: Tuple[Constraint, ...]
    next_constraint_id: int
    #: the actions and settings (``picture`` is empty here; ``duration`` is the last action's end)
    timeline: Timeline
    undo: int  #: undo steps available
    redo: int  #: redo steps available
    frame: Frame
    raw: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "SceneState":
        return cls(
            id=str(d["id"]),
            name=str(d.get("name", "")),
            rev=int(d["rev"]),
            figure=dict(d.get("figure") or {}),
            posture=Posture.from_json(d["posture"]),
            behaviors=Behaviors.from_json(d["behaviors"]),
            constraints=tuple(Constraint.from_json(c) for c in d.get("constraints") or ()),
            next_constraint_id=int(d.get("next_constraint_id", 0)),
            timeline=Timeline.from_json(d.get("timeline") or {}),
            undo=int(d.get("undo", 0)),
            redo=int(d.get("redo", 0)),
            frame=Frame.from_json(d.get("frame") or {}),
            raw=dict(d),
        )


@dataclass(frozen=True)
class ClockState:
    """The scene clock: frozen (interactive posing) or running (the timeline at t)."""

    mode: str  #: "frozen" or "running"
    t: float  #: s
    rate: float  #: timeline seconds per wall second
    playing: bool
    loop: bool
    loop_begin: float  #: s
    loop_end: float  #: s

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "ClockState":
        return cls(
            mode=str(d.get("mode", "frozen")),
            t=float(d.get("t", 0.0)),
            rate=float(d.get("rate", 1.0)),
            playing=bool(d.get("playing", False)),
            loop=bool(d.get("loop", False)),
            loop_begin=float(d.get("loop_begin", 0.0)),
            loop_end=float(d.get("loop_end", 0.0)),
        )


@dataclass(frozen=True)
class ClockAnswer:
    """The answer of every clock method: the clock, the timeline's duration, the frame shown."""

    clock: ClockState
    duration: float  #: s
    frame: Optional[Frame]

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "ClockAnswer":
        return cls(ClockState.from_json(d.get("clock") or {}), float(d.get("duration", 0.0)),
                   _frame_or_none(d))


@dataclass(frozen=True)
class Export:
    """``scene.export``'s answer: the timeline played from ``start`` to ``end`` as a file."""

    format: str  #: "bvh"
    fps: float  #: frames per second
    frames: int  #: frames in the file
    start: float  #: s (the protocol's ``from``)
    end: float  #: s (the protocol's ``to``)
    channels: str  #: the rotation channel order, e.g. "Xrotation Zrotation Yrotation"
    text: str = field(repr=False)  #: the file's contents

    def save(self, path: Any) -> None:
        """Writes ``text`` to `path` (a str or path-like)."""
        with open(path, "w", encoding="utf-8", newline="\n") as f:
            f.write(self.text)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "Export":
        return cls(
            format=str(d.get("format", "")),
            fps=float(d.get("fps", 0.0)),
            frames=int(d.get("frames", 0)),
            start=float(d.get("from", 0.0)),
            end=float(d.get("to", 0.0)),
            channels=str(d.get("channels", "")),
            text=str(d.get("text", "")),
        )
