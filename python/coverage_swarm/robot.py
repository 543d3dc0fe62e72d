"""One robot process whose law is written in Python.

    python -m coverage_swarm.robot --law module:function --id 3 --scenario S.toml \\
        --connect unixsock-stream/PATH --prefix swarm

Every flag but ``--law`` is robot-node's (``python -m coverage_swarm.robot
--help`` lists them): the robot's core and its Zenoh link are robot-node's
own, inside this process, and call ``function(view)`` each tick for the
velocity of the robot's controlled point. A swarm may mix these with
``robot-node`` processes. A tick whose law raises is reported on standard
error with its traceback and commands no motion; the robot goes on.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Callable, List, Optional, Tuple

from . import _core

USAGE = "usage: python -m coverage_swarm.robot --law MODULE:FUNCTION [robot-node flags]"
EXIT_BAD_INPUT = 2


def split_law(argv: List[str]) -> Tuple[Optional[str], List[str]]:
    """``--law X`` (or ``--law=X``) taken out of ``argv``; the rest kept in order."""
    law, rest, i = None, [], 0
    while i < len(argv):
        a = argv[i]
        if a == "--law":
            if i + 1 >= len(argv):
                raise ValueError("--law: expected MODULE:FUNCTION")
            law, i = argv[i + 1], i + 2
            continue
        if a.startswith("--law="):
            law = a[len("--law="):]
        else:
            rest.append(a)
        i += 1
    return law, rest


def load_law(spec: str) -> Callable:
    """The callable ``module:function`` names (the current folder importable)."""
    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise ValueError(f"--law {spec}: expected MODULE:FUNCTION")
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        m = importlib.import_module(module)
    except ImportError as e:
        raise ValueError(f"--law {spec}: cannot import {module}: {e}") from None
    f = m
    for part in name.split("."):
        f = getattr(f, part, None)
        if f is None:
            raise ValueError(f"--law {spec}: {module} has no {name}")
    if not callable(f):
        raise ValueError(f"--law {spec}: {name} is not callable")
    return f


def main(argv: Optional[List[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        spec, rest = split_law(argv)
        if spec is None:
            if any(a in ("-h", "--help") for a in rest):
                print(USAGE)
                print("robot-node's flags:")
                return _core.run_robot(["coverage_swarm.robot", "--help"], lambda v: (0.0, 0.0))
            raise ValueError("--law: expected MODULE:FUNCTION (the robot's law)")
        law = load_law(spec)
    except ValueError as e:
        print(f"coverage_swarm.robot: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return _core.run_robot(["coverage_swarm.robot", *rest], law)


if __name__ == "__main__":
    sys.exit(main())
