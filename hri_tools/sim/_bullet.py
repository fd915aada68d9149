"""A pybullet DIRECT client with the engine's console chatter silenced.

pybullet prints from C (its build time on import, ``argv[0]=`` on connect,
warnings while loading a URDF) straight to file descriptors 1 and 2, which
would corrupt ``--json`` output. Those calls run with both descriptors sent to
``/dev/null``.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from types import ModuleType
from typing import Any, NamedTuple

_PB: ModuleType | None = None


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Send file descriptors 1 and 2 to ``/dev/null`` for the duration."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = []
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:  # pragma: no cover
        yield
        return
    try:
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(devnull, fd)
            except OSError:  # pragma: no cover - descriptor not open
                pass
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def pybullet() -> ModuleType:
    """The ``pybullet`` module, imported quietly once."""
    global _PB
    if _PB is None:
        with quiet():
            import pybullet as pb
        _PB = pb
    return _PB


class Bullet:
    """One pybullet physics server in DIRECT mode (no window)."""

    def __init__(self) -> None:
        self.cid: int = -1  # set first: __del__ may run if connect is interrupted
        self.p = pybullet()
        with quiet():
            self.cid = self.p.connect(self.p.DIRECT)
        if self.cid < 0:  # pragma: no cover
            from hri_tools.sim.errors import SimError

            raise SimError("pybullet: could not start a DIRECT physics server")

    def call(self, name: str, *args: Any, **kwargs: Any) -> Any:
        """``pybullet.<name>(*args, **kwargs)`` on this server."""
        return getattr(self.p, name)(*args, physicsClientId=self.cid, **kwargs)

    def close(self) -> None:
        """Disconnect (idempotent)."""
        if self.cid >= 0:
            with contextlib.suppress(Exception):
                self.p.disconnect(physicsClientId=self.cid)
            self.cid = -1

    def __del__(self) -> None:
        self.close()


class BodyLinks(NamedTuple):
    """A loaded robot body's links and joints as pybullet numbers them."""

    #: URDF link name → pybullet link index (the base: -1)
    link_index: dict[str, int]
    #: pybullet joint index of each of the model's joints, in ``model.joint_names`` order
    joint_index: list[int]
    #: the model's links that have collision geometry, in ``model.links`` order
    collision_links: tuple[str, ...]


def body_links(bullet: Bullet, body: int, model: Any) -> BodyLinks:
    """:class:`BodyLinks` of ``body`` loaded from ``model``'s URDF (a
    :class:`~hri_tools.robot.RobotModel`); a joint of the model the body lacks, or a
    link the model lacks: :class:`~hri_tools.sim.errors.SimError`."""
    from hri_tools.sim.errors import SimError

    p, cid = bullet.p, bullet.cid
    base = p.getBodyInfo(body, physicsClientId=cid)[0].decode()
    link_index: dict[str, int] = {base: -1}
    joints: dict[str, int] = {}
    n = p.getNumJoints(body, physicsClientId=cid)
    for i in range(n):
        info = p.getJointInfo(body, i, physicsClientId=cid)
        joints[info[1].decode()] = i
        link_index[info[12].decode()] = i
    missing = [j for j in model.joint_names if j not in joints]
    if missing:
        raise SimError(f"pybullet body lacks joints {', '.join(missing)}")
    unknown = [name for name in link_index if name not in model.links]
    if unknown:  # pragma: no cover
        raise SimError(f"pybullet body has links the model lacks: {', '.join(unknown)}")
    colliding = {i for i in range(-1, n) if p.getCollisionShapeData(body, i,
                                                                    physicsClientId=cid)}
    return BodyLinks(link_index, [joints[j] for j in model.joint_names],
                     tuple(name for name in model.links if link_index[name] in colliding))
