"""Stance: a Python client for the Stance posing server (protocol ``stance.v1``).

    import stance

    with stance.connect("ws://127.0.0.1:8080/ws") as s:
        scene = s.scene_create("reach").id
        s.manipulate_bend_torso(scene, forward=0.4)
        c = s.constraint_add(scene, "position", "right_palm", position=(-0.2, 1.0, 0.45))
        print(s.pose_get(scene, ["right_palm"]).position("right_palm"))

Every protocol method is a method of :class:`Client` named with underscores for dots
(``scene.get`` -> ``scene_get``); errors are :class:`StanceError` subclasses carrying the
protocol's code, name and field.
"""

from .client import DEFAULT_URL, SUBPROTOCOL, Client, Notification, Subscription, connect
from .errors import (
    ERROR_CLASSES,
    ConnectionClosed,
    HandshakeError,
    InternalError,
    InvalidParams,
    InvalidRequest,
    LimitExceeded,
    MethodNotFound,
    NothingToUndo,
    ParseError,
    RateLimited,
    StaleRevision,
    StanceError,
    StanceException,
    StanceTimeout,
    StorageFailed,
    Unauthorized,
    UnknownAction,
    UnknownConstraint,
    UnknownScene,
    UnknownSite,
    UnknownSubscription,
    error_from_response,
)
from .types import (
    Action,
    BalanceInfo,
    ClockAnswer,
    ClockState,
    Constraint,
    ConstraintEdit,
    Edit,
    Export,
    Figure,
    Frame,
    Hello,
    Pose,
    Quat,
    SceneInfo,
    SitePose,
    SolveInfo,
    Timeline,
    TimelineEdit,
    Vec3,
    distance,
)

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_URL",
    "SUBPROTOCOL",
    "Client",
    "Notification",
    "Subscription",
    "connect",
    "ERROR_CLASSES",
    "ConnectionClosed",
    "HandshakeError",
    "InternalError",
    "InvalidParams",
    "InvalidRequest",
    "LimitExceeded",
    "MethodNotFound",
    "NothingToUndo",
    "ParseError",
    "RateLimited",
    "StaleRevision",
    "StanceError",
    "StanceException",
    "StanceTimeout",
    "StorageFailed",
    "Unauthorized",
    "UnknownAction",
    "UnknownConstraint",
    "UnknownScene",
    "UnknownSite",
    "UnknownSubscription",
    "error_from_response",
    "Action",
    "BalanceInfo",
    "ClockAnswer",
    "ClockState",
    "Constraint",
    "ConstraintEdit",
    "Edit",
    "Export",
    "Figure",
    "Frame",
    "Hello",
    "Pose",
    "Quat",
    "SceneInfo",
    "SitePose",
    "SolveInfo",
    "Timeline",
    "TimelineEdit",
    "Vec3",
    "distance",
]
