"""What the example scripts share: their command line and how they end.

Every example takes ``--url`` (default ``$STANCE_URL`` or ws://127.0.0.1:8080/ws), ``--token``
(default ``$STANCE_TOKEN``), ``--timeout`` and ``--json`` (print a one-line JSON summary last, for
scripts and the tests). It exits 0 when it did what it set out to do, 1 when the server answered
but a goal was missed (the figure did not get where asked), and 2 on an error (no server, refused,
bad request), with one line on stderr and no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Callable, Dict

# Lets the examples run from a checkout without installing the package (clients/python/).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir))

import stance  # noqa: E402


def arguments(description: str) -> argparse.ArgumentParser:
    """The examples' common command line; add your own options to it."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--url", default=os.environ.get("STANCE_URL", stance.DEFAULT_URL),
                        help="server WebSocket URL (default: $STANCE_URL or %(default)s)")
    parser.add_argument("--token", default=os.environ.get("STANCE_TOKEN"),
                        help="the server's --token (default: $STANCE_TOKEN)")
    parser.add_argument("--timeout", type=float, default=10.0,
                        help="seconds to wait for each answer (default: %(default)s)")
    parser.add_argument("--json", action="store_true",
                        help="print a one-line JSON summary at the end")
    return parser


def run(main: Callable[[argparse.Namespace], Dict[str, Any]],
        parser: argparse.ArgumentParser) -> None:
    """Parses the command line, runs `main` and exits with the examples' codes.

    `main` returns its summary; its key ``"ok"`` says whether every goal was met.
    """
    args = parser.parse_args()
    try:
        summary = main(args)
    except stance.StanceException as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        sys.exit(130)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    sys.exit(0 if summary.get("ok") else 1)


def mm(metres: float) -> str:
    """A distance for printing, in millimetres."""
    return f"{metres * 1000:.2f} mm"
