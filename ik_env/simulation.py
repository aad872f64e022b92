"""The PyBullet facade: the only module of the project that imports ``pybullet``.

``BulletArm`` owns one DIRECT client and one kinematic body built from an arm description's
chain (:mod:`ik_env.urdf`), with link masses and gravity. It sets true joint angles and reads
back the flange and the wrist centre, and gives the joints' gravity torques (PyBullet's inverse
dynamics); encoder offsets, the tool, the non-geometric errors, noise and movement counting live
in :mod:`ik_env.robot`. Its pictures draw the target pose and the reached one as small frames
(as panda-gym draws its goal as a ghost body with no collision shape), and `BulletArm.show`
mirrors the body in PyBullet's GUI, a client of its own, where a display exists.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import sys
import tempfile
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from ik_env.display import require_display
from ik_env.errors import GRAVITY, LinkMasses
from ik_env.geometry import ArmGeometry
from ik_env.urdf import WRIST_LINK, frame_link_name, joint_name, masses_for, urdf_text


@contextlib.contextmanager
def _c_stderr_silenced() -> Iterator[None]:
    """Send file descriptor 2 to /dev/null: pybullet's C code prints a build banner on import.

    Only the import itself runs inside; a failing import still raises, and its traceback is
    printed after the descriptor is back.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


with _c_stderr_silenced():
    import pybullet

__all__ = ["BulletArm", "require_display"]

# File names are never reused: PyBullet caches a URDF by its file name, and a rewritten file
# under a reused name loads the old robot (checked by comparing poses with the analytic FK).
_URDF_COUNTER = itertools.count()

_CAMERA_REACH = 1.1
"""Reach (m) of the arm the default camera frames; larger arms move it away in proportion."""

# The markers drawn at poses: the target a translucent green ball, the reached pose a smaller
# magenta one (the links are orange); each with its x, y, z axes in red, green, blue.
_MARKERS = {"target": ((0.1, 0.75, 0.2, 0.55), 1.0), "reached": ((0.85, 0.1, 0.85, 1.0), 0.8)}
_AXIS_COLOURS = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.7, 0.1, 1.0), (0.1, 0.25, 0.95, 1.0))
_MARKER_SIZE = 0.2
"""Axis length (m) of the target's marker on a PUMA-sized arm; scaled like the camera."""
_HIDDEN = (0.0, 0.0, -1000.0)  # where a marker with no pose waits, out of every camera's view


def _marker(client: int, colour: tuple[float, ...], size: float) -> int:
    """A ghost body (no collision shape, no mass): a ball at its origin and its three axes."""
    shape = pybullet.createVisualShape
    ball = shape(pybullet.GEOM_SPHERE, radius=0.25 * size, rgbaColor=colour, physicsClientId=client)
    extents = np.full((3, 3), 0.04 * size)
    np.fill_diagonal(extents, size / 2)  # box i: half the axis long along axis i, thin across
    axes = [
        shape(pybullet.GEOM_BOX, halfExtents=e.tolist(), rgbaColor=c, physicsClientId=client)
        for e, c in zip(extents, _AXIS_COLOURS, strict=True)
    ]
    return pybullet.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=ball,
        basePosition=_HIDDEN,
        linkMasses=[0.0] * 3,
        linkCollisionShapeIndices=[-1] * 3,
        linkVisualShapeIndices=axes,
        linkPositions=(np.eye(3) * size / 2).tolist(),
        linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * 3,
        linkInertialFramePositions=[[0.0, 0.0, 0.0]] * 3,
        linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * 3,
        linkParentIndices=[0] * 3,
        linkJointTypes=[pybullet.JOINT_FIXED] * 3,
        linkJointAxis=[[0.0, 0.0, 1.0]] * 3,
        physicsClientId=client,
    )


def _write_urdf(geometry: ArmGeometry, masses: LinkMasses, payload: float) -> str:
    """Write ``geometry``'s URDF to a new temporary file and return its path."""
    handle, path = tempfile.mkstemp(prefix=f"ik_env_{os.getpid()}_{next(_URDF_COUNTER)}_", suffix=".urdf")
    try:
        with os.fdopen(handle, "w") as file:
            file.write(urdf_text(geometry, masses=masses, payload=payload))
    except BaseException:
        os.remove(path)
        raise
    return path


class BulletArm:
    """A kinematic 6R arm in a PyBullet DIRECT client of its own.

    Copies (``copy.deepcopy``, pickling) connect a client of their own and rebuild the body
    from the geometry and joint angles, so a copy never drives, or disconnects, the original's.

    Parameters
    ----------
    geometry : ArmGeometry
        Any arm description; its chain's fixed transforms, its joint limits and its tool point
        (where a payload sits) are used.
    masses : LinkMasses, optional
        The links' masses; :func:`ik_env.urdf.masses_for` ``(geometry)`` by default. Kept for
        every rebuild, whatever the geometry becomes.
    payload : float, kg
        Point mass at the tool point.
    gui : bool, default False
        Connect PyBullet's GUI rather than a DIRECT client (the viewer of `show`).
    """

    def __init__(
        self, geometry: ArmGeometry, masses: LinkMasses | None = None, payload: float = 0.0, *, gui: bool = False
    ) -> None:
        self.masses: LinkMasses = masses_for(geometry) if masses is None else masses
        self._payload = float(payload)
        self._connect(geometry, np.zeros(6), gui)

    def _connect(self, geometry: ArmGeometry, joints: NDArray[np.float64], gui: bool = False) -> None:
        client = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if client < 0:
            raise RuntimeError(f"PyBullet could not connect its {'GUI' if gui else 'DIRECT'} client")
        self._client: int | None = client
        self._markers: dict[str, int] = {}
        self._viewer: BulletArm | None = None
        self._joints = np.array(joints, dtype=np.float64)
        self._geometry: ArmGeometry | None = None
        self._body = -1
        try:
            self.rebuild(geometry, self._payload)
        except BaseException:
            self.close()  # nobody else holds the client of a body that never loaded
            raise

    def __getstate__(self) -> dict[str, object]:
        # The client id is only meaningful in this process and to this object: copy what rebuilds it.
        return {
            "geometry": self._geometry,
            "joints": np.array(self._joints, dtype=np.float64),
            "connected": self.connected,
            "masses": self.masses,
            "payload": self._payload,
        }

    def __setstate__(self, state: dict[str, object]) -> None:
        self.masses, self._payload = state["masses"], state["payload"]
        if state["connected"]:
            self._connect(state["geometry"], state["joints"])
        else:  # a copy of a closed arm is closed too
            self._client, self._geometry, self._joints, self._body = None, state["geometry"], state["joints"], -1
            self._markers, self._viewer = {}, None

    @property
    def payload(self) -> float:
        """The point mass (kg) at the tool point of the body."""
        return self._payload

    @property
    def connected(self) -> bool:
        """Whether the client is still open."""
        return self._client is not None

    def _require_client(self) -> int:
        if self._client is None:
            raise RuntimeError("the PyBullet client of this robot is closed; make a new env")
        return self._client

    def rebuild(self, geometry: ArmGeometry, payload: float | None = None) -> None:
        """Replace the body by one with ``geometry``'s links, keeping the joint angles.

        ``payload`` (kg, at ``geometry``'s tool point) replaces the body's; None keeps it.

        PyBullet cannot move joint frames in place. ``resetSimulation`` (not ``removeBody``,
        which leaks its shapes) empties the world before the new body loads.

        Transactional: if anything fails, the body is left as it was (the URDF is written before
        the world is emptied) or loaded again from the previous geometry at the same joint
        angles, and the exception propagates. Should even that reload fail, the client is
        closed, so the arm refuses to move rather than move a body that is not its geometry.
        """
        client = self._require_client()
        payload = self._payload if payload is None else float(payload)
        path = _write_urdf(geometry, self.masses, payload)
        try:
            self._load(client, path)
        except BaseException:
            if self._geometry is not None:
                self._restore(client)
            raise
        finally:
            os.remove(path)
        self._geometry = geometry
        self._payload = payload

    def _restore(self, client: int) -> None:
        try:
            path = _write_urdf(self._geometry, self.masses, self._payload)
            try:
                self._load(client, path)
            finally:
                os.remove(path)
        except BaseException:
            self.close()
            raise

    def _load(self, client: int, path: str) -> None:
        pybullet.resetSimulation(physicsClientId=client)
        pybullet.setPhysicsEngineParameter(enableFileCaching=0, physicsClientId=client)
        self._body = pybullet.loadURDF(path, useFixedBase=True, physicsClientId=client)
        pybullet.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=client)
        names = {}
        for index in range(pybullet.getNumJoints(self._body, physicsClientId=client)):
            info = pybullet.getJointInfo(self._body, index, physicsClientId=client)
            names[info[1].decode()] = index  # joint name
            names[info[12].decode()] = index  # child link name; a link's index is its joint's
        self._joint_indices = [names[joint_name(i)] for i in range(1, 7)]
        self._read_links = [names[frame_link_name(6)], names[WRIST_LINK]]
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
        return np.array(self._joints, dtype=np.float64)

    def read(self, joints: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Put the body at each row of true joint angles and read the flange and the wrist centre.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad
            True joint angles (encoder offsets already added).

        Returns
        -------
        flange_position : ndarray, shape (n, 3), m
        flange_rotation : ndarray, shape (n, 3, 3)
        cross_point : ndarray, shape (n, 3), m
            The wrist centre (see :func:`ik_env.cross_point`).
        """
        client = self._require_client()
        body, indices, links = self._body, self._joint_indices, self._read_links
        reset, states, to_matrix = (
            pybullet.resetJointStatesMultiDof,
            pybullet.getLinkStates,
            pybullet.getMatrixFromQuaternion,
        )
        n = len(joints)
        values = np.empty((n, 15))  # per row: the flange's position, its rotation row-major, the wrist centre
        for row, q in enumerate(joints.tolist()):
            reset(body, indices, [[q[0]], [q[1]], [q[2]], [q[3]], [q[4]], [q[5]]], physicsClientId=client)
            flange, wrist = states(body, links, computeForwardKinematics=1, physicsClientId=client)
            # [4], [5]: the URDF link frame ([0] is the centre of mass).
            values[row] = flange[4] + to_matrix(flange[5]) + wrist[4]
        if n:
            self._joints = np.array(joints[-1], dtype=np.float64)
        return values[:, :3], values[:, 3:12].reshape(n, 3, 3), values[:, 12:]

    def read_one(self, joints: list[float]) -> tuple[float, ...]:
        """`read` of one row of true joint angles (6 floats, rad): its 15 numbers as a tuple (a control loop's call)."""
        client, body = self._require_client(), self._body
        pybullet.resetJointStatesMultiDof(body, self._joint_indices, [[x] for x in joints], physicsClientId=client)
        flange, wrist = pybullet.getLinkStates(
            body, self._read_links, computeForwardKinematics=1, physicsClientId=client
        )
        self._joints = joints  # a list until an array is asked for (``joints``, copies, a rebuild)
        return flange[4] + pybullet.getMatrixFromQuaternion(flange[5]) + wrist[4]

    def gravity_torques(self, joints: NDArray[np.float64]) -> NDArray[np.float64]:
        """The torques (n, 6) N m the joints hold against gravity at each row of true joint angles.

        PyBullet's inverse dynamics at zero velocity and acceleration: the torque each motor
        must apply to keep the arm still, links and payload included. Gravity pulls each joint
        the opposite way. The body's pose is left alone.

        Parameters
        ----------
        joints : ndarray, shape (n, 6), rad
            True joint angles.
        """
        client = self._require_client()
        body, inverse_dynamics, zeros = self._body, pybullet.calculateInverseDynamics, [0.0] * 6
        torques = np.empty((len(joints), 6))
        for row, q in enumerate(joints.tolist()):
            torques[row] = inverse_dynamics(body, q, zeros, zeros, physicsClientId=client)
        return torques

    def _place_markers(self, client: int, poses: dict[str, NDArray[np.float64] | None]) -> None:
        """Put the target and reached markers at their poses (12,) (position m, rotation row-major), or hide them."""
        scale = max(1.0, self._geometry.reach / _CAMERA_REACH)
        # resetSimulation (a rebuild) removed the markers with everything else; the arm is body 0.
        if not self._markers or pybullet.getNumBodies(physicsClientId=client) != 1 + len(self._markers):
            self._markers = {
                name: _marker(client, colour, _MARKER_SIZE * size * scale) for name, (colour, size) in _MARKERS.items()
            }
        for name, body in self._markers.items():
            pose = poses.get(name)
            position = _HIDDEN if pose is None else pose[:3].tolist()
            # PyBullet's quaternions are (x, y, z, w), as SciPy's.
            rotation = np.eye(3) if pose is None else np.reshape(pose[3:], (3, 3))
            orientation = Rotation.from_matrix(rotation).as_quat().tolist()
            pybullet.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=client)

    def image(
        self,
        width: int = 320,
        height: int = 240,
        *,
        target: NDArray[np.float64] | None = None,
        reached: NDArray[np.float64] | None = None,
    ) -> NDArray[np.uint8]:
        """An RGB picture of the arm from a fixed camera, shape (height, width, 3), with the poses given.

        Parameters
        ----------
        width, height : int, pixels
        target, reached : ndarray, shape (12,), optional
            Poses (position m in the base frame, then rotation row-major) drawn as small frames:
            the target a translucent green ball, the reached pose a magenta one; their x, y, z
            axes red, green, blue.
        """
        client = self._require_client()
        self._place_markers(client, {"target": target, "reached": reached})
        # The camera frames a PUMA-sized arm (reach 1.1 m); it backs off for larger ones.
        scale = max(1.0, self._geometry.reach / _CAMERA_REACH)
        eye = [1.2 * scale, -1.1 * scale, 0.7 * scale]
        view = pybullet.computeViewMatrix(eye, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], physicsClientId=client)
        projection = pybullet.computeProjectionMatrixFOV(
            50.0, width / height, 0.05, 10.0 * scale, physicsClientId=client
        )
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width, height, view, projection, renderer=pybullet.ER_TINY_RENDERER, physicsClientId=client
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def show(self, *, target: NDArray[np.float64] | None = None, reached: NDArray[np.float64] | None = None) -> None:
        """Mirror the body, and the poses as in `image`, in PyBullet's GUI; opened at the first call.

        Raises
        ------
        RuntimeError
            In one line, where no display is set (`require_display`); PyBullet allows one GUI a process.
        """
        self._require_client()
        if self._viewer is None:
            require_display()
            self._viewer = BulletArm(self._geometry, self.masses, self._payload, gui=True)
        viewer = self._viewer
        if viewer._geometry is not self._geometry or viewer.payload != self._payload:
            viewer.rebuild(self._geometry, self._payload)
        viewer.set_joints(self._joints)
        viewer._place_markers(viewer._require_client(), {"target": target, "reached": reached})

    def close(self) -> None:
        """Disconnect the client (and the GUI's, if open); safe to call twice."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        if self._client is not None:
            pybullet.disconnect(physicsClientId=self._client)
            self._client = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
