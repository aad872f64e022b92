"""The PyBullet facade: the only module of the project that imports ``pybullet``.

``BulletArm`` owns one DIRECT client and one kinematic body built from a DH geometry's links.
It sets true joint angles and reads back the DH frames it is asked for; encoder offsets, the
tool, noise and movement counting live in :mod:`ik_env.robot`.
"""

from __future__ import annotations

import itertools
import os
import tempfile

import numpy as np
import pybullet
from numpy.typing import NDArray

from ik_env.geometry import DHGeometry
from ik_env.urdf import frame_link_name, joint_name, urdf_text

__all__ = ["BulletArm"]

# File names are never reused: PyBullet caches a URDF by its file name, and a rewritten file
# under a reused name loads the old robot (checked by comparing poses with the analytic FK).
_URDF_COUNTER = itertools.count()


class BulletArm:
    """A kinematic 6R arm in a PyBullet DIRECT client of its own.

    Parameters
    ----------
    geometry : DHGeometry
        Only ``alpha``, ``a``, ``d`` and ``joint_limits`` are used.
    """

    def __init__(self, geometry: DHGeometry) -> None:
        self._client: int | None = pybullet.connect(pybullet.DIRECT)
        self._joints = np.zeros(6)
        self._body = -1
        self.rebuild(geometry)

    @property
    def connected(self) -> bool:
        """Whether the client is still open."""
        return self._client is not None

    def _require_client(self) -> int:
        if self._client is None:
            raise RuntimeError("the PyBullet client of this robot is closed; make a new env")
        return self._client

    def rebuild(self, geometry: DHGeometry) -> None:
        """Replace the body by one with ``geometry``'s links, keeping the joint angles.

        PyBullet cannot move joint frames in place. ``resetSimulation`` (not ``removeBody``,
        which leaks its shapes) empties the world before the new body loads.
        """
        client = self._require_client()
        pybullet.resetSimulation(physicsClientId=client)
        pybullet.setPhysicsEngineParameter(enableFileCaching=0, physicsClientId=client)
        handle, path = tempfile.mkstemp(prefix=f"ik_env_{os.getpid()}_{next(_URDF_COUNTER)}_", suffix=".urdf")
        try:
            with os.fdopen(handle, "w") as file:
                file.write(urdf_text(geometry))
            self._body = pybullet.loadURDF(path, useFixedBase=True, physicsClientId=client)
        finally:
            os.remove(path)
        names = {}
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=client)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=client)
            names[info[1].decode()] = index  # joint name
            names[info[12].decode()] = index  # child link name; a link's index is its joint's
        self._joint_indices = [names[joint_name(i)] for i in range(1, 7)]
        self._frame_links = {i: names[frame_link_name(i)] for i in range(1, 7)}
        self._read_links = [self._frame_links[6], self._frame_links[4]]
        self.set_joints(self._joints)

    def set_joints(self, joints: NDArray[np.float64]) -> None:
        """Set the true joint angles (6,) rad; no limit is enforced here."""
        client = self._require_client()
        pybullet.resetJointStatesMultiDof(
            self._body, self._joint_indices, [[float(x)] for x in joints], physicsClientId=client
        )
        self._joints = np.array(joints, dtype=np.float64)

    @property
    def joints(self) -> NDArray[np.float64]:
        """The true joint angles the body is at, shape (6,), rad."""
        return self._joints.copy()

    def read(self, joints: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
        """Put the body at each row of true joint angles and read frames 6 and 4.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad
            True joint angles (encoder offsets already added).

        Returns
        -------
        flange_position : ndarray, shape (n, 3), m
        flange_rotation : ndarray, shape (n, 3, 3)
        cross_point : ndarray, shape (n, 3), m
            Origin of DH frame 4.
        """
        client = self._require_client()
        body, indices, links = self._body, self._joint_indices, self._read_links
        reset, states, to_matrix = (
            pybullet.resetJointStatesMultiDof,
            pybullet.getLinkStates,
            pybullet.getMatrixFromQuaternion,
        )
        n = len(joints)
        position, rotation, cross = np.empty((n, 3)), np.empty((n, 9)), np.empty((n, 3))
        for row, q in enumerate(joints.tolist()):
            reset(body, indices, [[q[0]], [q[1]], [q[2]], [q[3]], [q[4]], [q[5]]], physicsClientId=client)
            flange, wrist = states(body, links, computeForwardKinematics=1, physicsClientId=client)
            position[row] = flange[4]  # [4], [5]: the URDF link frame ([0] is the centre of mass)
            rotation[row] = to_matrix(flange[5])
            cross[row] = wrist[4]
        if n:
            self._joints = np.array(joints[-1], dtype=np.float64)
        return position, rotation.reshape(n, 3, 3), cross

    def image(self, width: int = 320, height: int = 240) -> NDArray[np.uint8]:
        """An RGB picture of the arm from a fixed camera, shape (height, width, 3)."""
        client = self._require_client()
        view = pybullet.computeViewMatrix([1.2, -1.1, 0.7], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], physicsClientId=client)
        projection = pybullet.computeProjectionMatrixFOV(50.0, width / height, 0.05, 10.0, physicsClientId=client)
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width, height, view, projection, renderer=pybullet.ER_TINY_RENDERER, physicsClientId=client
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def close(self) -> None:
        """Disconnect the client; safe to call twice."""
        if self._client is not None:
            pybullet.disconnect(physicsClientId=self._client)
            self._client = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
