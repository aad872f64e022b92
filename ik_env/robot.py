"""The simulated robot as learners see it: commanded joints in, observed poses out, counted.

``SimulatedRobot`` implements :class:`ik_env.Robot`. It wraps the PyBullet body with what the
body does not know: encoder offsets and the tool (applied in software, no reload needed), the
movement counter, the schedule of perturbations keyed by movement index, sensor noise, and the
non-geometric errors (:mod:`ik_env.errors`) between the commanded joints and the observed pose:
periodic joint errors, joint compliance under gravity and payload, thermal growth.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ik_env._one_move import NOTHING_CARRIED, move_one
from ik_env.errors import LinkMasses, thermal_scale
from ik_env.geometry import PUMA560, ArmGeometry, Perturbation, is_real_number
from ik_env.kinematics import Pose, as_joints, forward_kinematics, rotation_from_rotvec
from ik_env.loads import carried_payloads, check_payload_range, joint_error
from ik_env.schedule import perturbed_geometry, validate_schedule
from ik_env.seeding import as_generator
from ik_env.simulation import BulletArm
from ik_env.urdf import masses_for
from ik_env.workspace import Workspace, make_workspace

# as_generator and validate_schedule moved to their own modules; importable from here as before.
__all__ = ["SimulatedRobot", "as_generator", "validate_schedule"]


class SimulatedRobot:
    """A 6R arm in PyBullet with a movement counter and a perturbation schedule.

    Implements :class:`ik_env.Robot`; the ``PumaIK`` and ``ArmIK`` envs hold one as
    ``env.unwrapped.robot``.

    Parameters
    ----------
    nominal_geometry : ArmGeometry
        The robot as built (any arm description: ``DHGeometry``, ``ModifiedDHGeometry``,
        ``OPWGeometry``, ``ChainGeometry``); perturbations are added to it.
    workspace : {"paper-nn", "paper-psom", "full", "reference", "small"}, (low, high) or Workspace
        Joint box (rad) that strategies and evaluation sample from, resolved by
        :func:`ik_env.make_workspace`; it must lie inside the joint limits.
    home : array-like, shape (6,), rad, optional
        Commanded joints at start and after :meth:`restart`; the workspace centre by default.
    perturbations : sequence of (int, Perturbation), optional
        Schedule, see :func:`ik_env.schedule.validate_schedule`.
    position_noise : float, m
        Standard deviation of Gaussian noise on each observed coordinate (gripper and cross-point).
    orientation_noise : float, rad
        Standard deviation of each component of a random rotation vector applied to the
        observed orientation.
    cross_point_sensor : bool
        Whether :meth:`move` also reports the measured cross-point; anything but a bool
        (``numpy.bool_`` included) raises ``TypeError``.
    rng : numpy.random.Generator, int or None
        Source of sensor noise when :meth:`move` is given none: a generator (used, not
        copied), a seed, or None for a fresh unpredictable one. Kept as :attr:`np_random`.
    masses : LinkMasses, optional
        The links' masses, for the gravity torques of joint compliance: by default the PUMA
        560's published ones (:data:`ik_env.errors.PUMA560_MASSES`) for an arm with its links,
        rods of :data:`ik_env.errors.DEFAULT_LINK_DENSITY` for any other
        (:func:`ik_env.errors.default_masses`). They stay with the links as perturbations change them.
    payload_range : (float, float), kg, optional
        The payload the arm carries changes between movements: each movement that :meth:`move`
        is given no ``payload`` for draws one uniformly from ``(low, high)`` (with the move's
        generator), carried at the tool point on top of the perturbation's ``payload``
        (:mod:`ik_env.loads`). It moves the arm only through joint compliance. None: nothing
        carried unless :meth:`move` is told.

    Attributes
    ----------
    workspace : Workspace
        The resolved joint box.
    geometry : ArmGeometry
        The true, current geometry: nominal plus :attr:`perturbation`.
    perturbation : Perturbation
        The total perturbation in force.
    movements : int
        Movements executed since construction or the last :meth:`restart`.
    joints : ndarray, shape (6,), rad
        The joints last commanded.
    masses : LinkMasses
        The links' masses.
    payload_range : (float, float) or None
        As given.
    last_payloads : ndarray, shape (n,), kg
        The payload carried at each movement of the last :meth:`move` (zeros when none).

    Notes
    -----
    ``copy.deepcopy`` and pickling give an independent robot with a PyBullet client of its
    own, in the same state: geometry, perturbation, joints, movement counter, position in the
    schedule, noise settings and generator state, so both continue alike.
    """

    def __init__(
        self,
        nominal_geometry: ArmGeometry = PUMA560,
        *,
        workspace: str | tuple[ArrayLike, ArrayLike] | Workspace = "paper-nn",
        home: ArrayLike | None = None,
        perturbations: Iterable[tuple[int, Perturbation]] | None = None,
        position_noise: float = 0.0,
        orientation_noise: float = 0.0,
        cross_point_sensor: bool = False,
        rng: np.random.Generator | int | None = None,
        masses: LinkMasses | None = None,
        payload_range: tuple[float, float] | None = None,
    ) -> None:
        # Everything is checked before the PyBullet client exists, so bad input leaks nothing.
        if not isinstance(nominal_geometry, ArmGeometry):
            raise TypeError(
                "nominal_geometry must be an ik_env.DHGeometry or another arm description (ik_env.ArmGeometry: "
                f"ModifiedDHGeometry, OPWGeometry, ChainGeometry), got {type(nominal_geometry).__name__}"
            )
        if masses is not None and not isinstance(masses, LinkMasses):
            raise TypeError(f"masses must be an ik_env.errors.LinkMasses or None, got {type(masses).__name__}")
        for name, value in (("position_noise", position_noise), ("orientation_noise", orientation_noise)):
            if not is_real_number(value) or not np.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite standard deviation >= 0 (int or float), got {value!r}")
        # bool() would take "no" or 0.5 for a sensor switched on: only a real bool says which.
        if not isinstance(cross_point_sensor, bool | np.bool_):
            raise TypeError(f"cross_point_sensor must be a bool (True or False), got {cross_point_sensor!r}")
        self.nominal_geometry: ArmGeometry = nominal_geometry
        self.workspace: Workspace = make_workspace(workspace, nominal_geometry)
        self.schedule: tuple[tuple[int, Perturbation], ...] = validate_schedule(perturbations)
        self.payload_range: tuple[float, float] | None = check_payload_range(payload_range)
        arm_mass = float(np.sum((masses_for(nominal_geometry) if masses is None else masses).mass))
        self._heaviest, self._arm_mass = 0.0 if self.payload_range is None else self.payload_range[1], arm_mass
        total = Perturbation()
        for entry, (index, perturbation) in enumerate(self.schedule):
            # Checked now, not at movement ``index`` in the middle of a batch.
            total = total + perturbation
            what = f"perturbations (sorted) entry {entry} at movement {index}"
            perturbed_geometry(nominal_geometry, total, what, arm_mass, self._heaviest)
        self.position_noise: float = float(position_noise)
        self.orientation_noise: float = float(orientation_noise)
        self.cross_point_sensor: bool = bool(cross_point_sensor)
        self.np_random = as_generator(rng)
        home_joints = self.check_joints(self.workspace.center if home is None else home, "home")
        if len(home_joints) != 1:
            raise ValueError(f"home must be one joint vector of shape (6,), got shape {np.shape(home)}")
        self._home = home_joints[0].copy()
        self.geometry: ArmGeometry = nominal_geometry
        self._arm = BulletArm(nominal_geometry, masses)
        self.masses: LinkMasses = self._arm.masses
        self.restart()

    @property
    def np_random(self) -> np.random.Generator:
        """Source of sensor noise for :meth:`move` calls that pass no ``rng``.

        An env assigns its own ``np_random`` here, so moving the robot directly or through the
        env draws from one stream. :meth:`restart` leaves it alone.
        """
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        if not isinstance(value, np.random.Generator):
            raise TypeError(f"np_random must be a numpy.random.Generator, got {type(value).__name__}")
        self._np_random = value

    # --- state -------------------------------------------------------------------------
    def restart(self) -> None:
        """Undo every perturbation, zero the counter, re-arm the schedule, go home (uncounted).

        ``np_random`` is not reseeded: that is the caller's (the env reseeds on ``reset(seed=...)``).
        """
        self.movements: int = 0
        self.last_payloads: NDArray[np.float64] = np.zeros(0)
        self._next_scheduled = 0
        self._set_perturbation(Perturbation())
        self.joints: NDArray[np.float64] = self._home.copy()
        self._arm.set_joints(self.joints + self.geometry.theta_offset)
        self._apply_due_perturbations()
        home = self.true_pose(self.joints)
        self._last = (Pose(home.position, home.rotation, home.cross_point if self.cross_point_sensor else None), 0)

    def _set_perturbation(self, total: Perturbation) -> None:
        geometry = perturbed_geometry(self.nominal_geometry, total, "perturbation", self._arm_mass, self._heaviest)
        payload = float(total.payload)
        # The payload sits at the tool point inside the body: a new mass, or a moved tool under one, reloads it.
        moved_payload = payload and not np.array_equal(geometry.tool_translation, self.geometry.tool_translation)
        if not geometry.same_links(self.geometry) or payload != self._arm.payload or moved_payload:
            self._arm.rebuild(geometry, payload)  # leaves the body as it was if it raises
        self.perturbation: Perturbation = total
        # Asked before every chunk of movements: derived once here, where the perturbation changes.
        self._geometric_only = total.is_geometric
        self._thermal = bool(total.thermal_growth)
        self._thermal_law = (float(total.thermal_growth), float(total.thermal_time_constant))
        self.geometry = geometry
        self._tool_rotation = rotation_from_rotvec(geometry.tool_rotation)[0]
        # move()'s one-row path (ik_env._one_move): whether the tool changes the flange's pose at all.
        self._no_tool = not np.any(geometry.tool_translation) and np.array_equal(self._tool_rotation, np.eye(3))

    def perturb(self, perturbation: Perturbation) -> None:
        """Add ``perturbation`` to the robot's geometry now (the body keeps its joint angles).

        Raises
        ------
        TypeError
            If ``perturbation`` is not a :class:`ik_env.Perturbation`.
        ValueError
            If the perturbed geometry is invalid, e.g. a length beyond
            :data:`ik_env.geometry.MAX_LENGTH`. Nothing changes then, as with any failure of
            the body's rebuild.
        """
        if not isinstance(perturbation, Perturbation):
            raise TypeError(f"perturbation must be an ik_env.Perturbation, got {type(perturbation).__name__}")
        self._set_perturbation(self.perturbation + perturbation)

    def _apply_due_perturbations(self) -> None:
        schedule = self.schedule
        if self._next_scheduled >= len(schedule) or schedule[self._next_scheduled][0] > self.movements:
            return  # the common case, kept cheap: move() asks before every chunk
        due = Perturbation()
        upcoming = self._next_scheduled
        while upcoming < len(schedule) and schedule[upcoming][0] <= self.movements:
            due = due + schedule[upcoming][1]
            upcoming += 1
        self.perturb(due)
        self._next_scheduled = upcoming  # only once applied, so a failed rebuild is retried

    # --- moving --------------------------------------------------------------------------
    def check_joints(self, joints: ArrayLike, name: str = "q") -> NDArray[np.float64]:
        """Validate commanded joints: shape (6,) or (n, 6), finite, inside the joint limits."""
        q = as_joints(joints, name, check_finite=False)
        limits = self.nominal_geometry.joint_limits
        inside = (q >= limits[:, 0]) & (q <= limits[:, 1])  # False for NaN too: one test on the hot path
        if not inside.all():
            as_joints(q, name)  # names a non-finite entry first
            row, joint = np.argwhere(~inside)[0]
            low, high = np.degrees(limits[joint])
            raise ValueError(
                f"{name}[{row}, {joint}] = {q[row, joint]:.6g} rad ({np.degrees(q[row, joint]):.2f} deg) is outside "
                f"the joint limits [{low:.0f}, {high:.0f}] deg of joint {joint + 1}"
            )
        return q

    def move(
        self,
        joints: ArrayLike,
        rng: np.random.Generator | None = None,
        *,
        name: str = "q",
        payload: ArrayLike | None = None,
    ) -> Pose:
        """Execute each row of commanded joints and observe the pose; each row is one movement.

        Parameters
        ----------
        joints : array-like, shape (6,) or (n, 6), rad
        rng : numpy.random.Generator, optional
            Source of sensor noise (and of the payloads drawn from ``payload_range``);
            :attr:`np_random` when None.
        name : str
            Argument name quoted in error messages.
        payload : float or array-like of shape (n,), kg, optional
            The payload carried at each movement (on top of the perturbation's); None: drawn
            from ``payload_range``, or none. Kept in :attr:`last_payloads`.

        Returns
        -------
        Pose
            Observed (noisy where noise is on) poses, shape (n, ...); ``cross_point`` only with
            the cross-point sensor. An empty batch (0, 6) returns an empty Pose and counts nothing.
        """
        one = type(joints) is np.ndarray and joints.shape == (6,) and joints.dtype == np.float64
        carries = payload is not None or self.payload_range is not None
        if one and not carries and (rng is None or isinstance(rng, np.random.Generator)):
            pose = move_one(self, joints, self.np_random if rng is None else rng)  # a control loop's call
            if pose is not None:
                self.last_payloads = NOTHING_CARRIED
                return pose
        q = self.check_joints(joints, name)
        if rng is None:
            rng = self.np_random
        elif not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator or None, got {type(rng).__name__}")
        n = len(q)
        carried = self._carried(payload, n, rng)
        if n == 0:
            empty = np.empty((0, 3))
            return Pose(empty, np.empty((0, 3, 3)), empty.copy() if self.cross_point_sensor else None)
        chunks = []
        start = 0
        while start < n:  # one chunk per stretch of movements between scheduled perturbations
            self._apply_due_perturbations()
            stop = n
            if self._next_scheduled < len(self.schedule):
                stop = min(n, start + self.schedule[self._next_scheduled][0] - self.movements)
            geometry, commanded = self.geometry, q[start:stop]
            true_joints = commanded + geometry.theta_offset
            if not self._geometric_only:  # skipped entirely without them: today's poses, bit for bit
                part = None if carried is None else carried[start:stop]
                true_joints = true_joints + self._joint_error(commanded, part)
            flange_p, flange_R, wrist = self._arm.read(true_joints)
            position = flange_p + flange_R @ geometry.tool_translation
            if self._thermal:
                scale = thermal_scale(self.movements + np.arange(stop - start), *self._thermal_law)[:, None]
                position, wrist = position * scale, wrist * scale
            chunks.append((position, flange_R @ self._tool_rotation, wrist))
            self.movements += stop - start
            start = stop
        self._apply_due_perturbations()
        if len(chunks) == 1:
            position, rotation, cross = chunks[0]
        else:
            position, rotation, cross = (np.concatenate(parts) for parts in zip(*chunks, strict=True))
        self.joints = q[-1].copy()
        self.last_payloads = np.zeros(n) if carried is None else carried
        pose = self._observe(position, rotation, cross, rng)
        self._last = (pose, n - 1)
        return pose

    def _carried(self, payload: ArrayLike | None, n: int, rng: np.random.Generator) -> NDArray[np.float64] | None:
        """The payloads (n,) kg of a move, checked against the sag bound beyond ``payload_range``."""
        carried = carried_payloads(payload, n, self.payload_range, rng)
        heaviest = 0.0 if carried is None or not n else float(carried.max())
        if heaviest > self._heaviest:
            perturbed_geometry(self.nominal_geometry, self.perturbation, "payload", self._arm_mass, heaviest)
        return carried

    @property
    def last_pose(self) -> Pose:
        """The most recent observation (the last row of the last ``move``), shape (1, ...)."""
        pose, row = self._last
        return pose if len(pose) == 1 else pose[row]  # pose[0] would be a second Pose of the same views

    def _observe(
        self,
        position: NDArray[np.float64],
        rotation: NDArray[np.float64],
        cross: NDArray[np.float64],
        rng: np.random.Generator,
    ) -> Pose:
        if self.position_noise:
            position = position + rng.normal(0.0, self.position_noise, position.shape)
            cross = cross + rng.normal(0.0, self.position_noise, cross.shape)
        if self.orientation_noise:
            rotation = rotation_from_rotvec(rng.normal(0.0, self.orientation_noise, (len(rotation), 3))) @ rotation
        return Pose(position, rotation, cross if self.cross_point_sensor else None)

    def true_pose(self, joints: ArrayLike, payload: ArrayLike | None = None) -> Pose:
        """Noise-free pose (n, ...) of joints (6,) or (n, 6) rad on the current true robot.

        The analytic forward kinematics of the current geometry at the joints the robot really
        reaches (periodic errors and compliance included, :meth:`true_joints`), grown by the
        thermal growth of the next movement. Not counted and not limited to the joint limits:
        for evaluation only. ``payload`` (kg, one or one per row) is what the arm carries;
        None: nothing (not drawn from ``payload_range``).
        """
        q = as_joints(joints, "q")
        carried = self._carried(payload, len(q), self.np_random) if payload is not None else None
        if self._geometric_only:
            return forward_kinematics(self.geometry, q)
        pose = forward_kinematics(self.geometry, q + self._joint_error(q, carried))
        if not self._thermal:
            return pose
        scale = float(thermal_scale(self.movements, *self._thermal_law))
        cross = None if pose.cross_point is None else pose.cross_point * scale
        return Pose(pose.position * scale, pose.rotation, cross)

    def true_joints(self, joints: ArrayLike, payload: ArrayLike | None = None) -> NDArray[np.float64]:
        """The joint angles (n, 6) rad the robot really reaches when commanded ``joints`` (6,) or (n, 6).

        The commanded angles plus the encoder offsets, the periodic errors and the deflection
        under gravity and payload (``payload`` kg carried, as in :meth:`true_pose`): the
        angles the simulated body is put at. Not counted.
        """
        q = as_joints(joints, "q")
        carried = self._carried(payload, len(q), self.np_random) if payload is not None else None
        return q + self.geometry.theta_offset + self._joint_error(q, carried)

    def _joint_error(self, commanded: NDArray, carried: NDArray | None = None) -> NDArray[np.float64]:
        """True minus commanded joint angles (n, 6) rad beyond the offsets (:func:`ik_env.loads.joint_error`)."""
        return joint_error(self.perturbation, self.geometry, self._arm.gravity_torques, commanded, carried)

    def image(
        self,
        width: int = 320,
        height: int = 240,
        *,
        target: NDArray[np.float64] | None = None,
        reached: NDArray[np.float64] | None = None,
    ) -> NDArray[np.uint8]:
        """RGB picture of the simulated body, shape (height, width, 3), with the poses (12,) given drawn as frames."""
        return self._arm.image(width, height, target=target, reached=reached)

    def show(self, *, target: NDArray[np.float64] | None = None, reached: NDArray[np.float64] | None = None) -> None:
        """The body and the poses (12,) given, as in `image`, in PyBullet's GUI (RuntimeError without a display)."""
        self._arm.show(target=target, reached=reached)

    def close(self) -> None:
        """Release the PyBullet client."""
        self._arm.close()
