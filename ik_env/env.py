"""``ArmIKEnv``: the goal-conditioned Gymnasium env, the junction of a robot and a task.

``env.unwrapped.robot`` (a :class:`ik_env.SimulatedRobot`) moves and observes;
``env.unwrapped.task`` (an :class:`ik_env.IKTask`) draws targets and scores poses; the env
turns the two into Gymnasium's reset, step, observations and rewards. ``ArmIK-v0`` takes any
arm (``robot=``); ``PumaIK-v0`` (:class:`PumaIKEnv`) is the PUMA 560 of the paper.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from ik_env.assembly import build_robot, build_task
from ik_env.geometry import PUMA560, ArmGeometry, DHGeometry, Perturbation, real_array
from ik_env.kinematics import Pose
from ik_env.robot import SimulatedRobot
from ik_env.simulation import require_display
from ik_env.spaces import action_space, observation_space, observe, step_info
from ik_env.task import IKTask
from ik_env.workspace import Workspace, one_row

__all__ = ["ArmIKEnv", "PumaIKEnv"]

_MODES = ("query", "reach")


class ArmIKEnv(gym.Env[dict[str, NDArray[np.float32]], NDArray[np.float32]]):
    """Inverse kinematics of a PyBullet-simulated 6R arm as a goal-conditioned task.

    ## Description

    A 6R arm (a catalogue name such as ``"kuka-kr6-r700"``, an arm description or a URDF file;
    the PUMA 560 by default) must put its gripper at a target pose. In the default ``"query"``
    mode an episode is one IK query: ``reset`` draws a reachable target (the pose of joints
    drawn uniformly in the workspace) and the single step executes the agent's answer. In
    ``"reach"`` mode the agent may move until it succeeds or the time limit ends the episode.
    The robot's geometry can be perturbed on a schedule of movement indices, also in the middle
    of an episode. Every step is one movement of the robot, and ``env.unwrapped.robot.move`` lets
    supervised learners command joints directly; both count in the robot's one counter.

    The env joins ``robot`` (:class:`ik_env.SimulatedRobot`: moving, observing, counting,
    perturbations, noise) and ``task`` (:class:`ik_env.IKTask`: targets, errors, success,
    reward), built from the arguments or given prebuilt (``ArmIKEnv(robot=SimulatedRobot(...),
    task=IKTask(...))``). The robot has one door, ``env.unwrapped.robot`` (an :class:`ik_env.Robot`;
    :func:`ik_env.as_robot` finds it behind any wrapper); the env re-exports none of its members.

    ## Checkers, vector envs, stable-baselines3

    Gymnasium's ``check_env`` passes on ``gym.make(id)`` for every id in ``ik_env.ENV_IDS`` (it
    warns that the env is wrapped) and on ``env.unwrapped``; SB3's passes on ``env.unwrapped``. SB3's
    ``check_env(gym.make("PumaIK-v0"))`` raises ``AttributeError: 'TimeLimit' object has no
    attribute 'compute_reward'``: its checker asks the outermost wrapper for ``compute_reward``,
    which Gymnasium 1.x wrappers do not forward. SB3's training reaches it through its own
    vector env, so ``gym.make`` envs train as they are.

    A query episode is one step, so Gymnasium vector envs should reset in that same step:
    ``gym.make_vec("PumaIK-v0", num_envs=n, vectorization_mode="sync",
    vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP})``. Under the default
    ``NEXT_STEP`` every other vector step is a reset that ignores its action (10 steps make 5
    movements per env, against 10). With ``SAME_STEP`` the info of the step that answered is
    ``infos["final_info"]``; ``infos`` itself is the next episode's. SB3's own vector envs reset
    in the same step already. A saved HER model needs its env to load: ``SAC.load(path, env=env)``.

    ## Action Space

    ``Box(-1, 1, (6,), float32)``, mapped affinely onto the workspace joint box
    (-1 -> low, +1 -> high), one entry per joint, in order joint 1 .. joint 6. Actions beyond
    [-1, 1] are executed if the joints stay inside the joint limits, rejected otherwise.

    ## Observation Space

    ``Dict`` with float32 entries:

    | key | shape | content |
    |---|---|---|
    | ``observation`` | (18,) or (21,) | joints as actions (6), observed pose (12), cross-point (3, m) |
    | ``achieved_goal`` | (12,) | observed gripper pose: position (m), then rotation matrix row-major |
    | ``desired_goal`` | (12,) | target pose, same layout |

    The cross-point (the measured wrist centre, :func:`ik_env.cross_point`) is there with
    ``cross_point_sensor``. Positions are bounded by ``ceil(1.01 MAX_REACH + 14 position_noise)``
    m (:data:`ik_env.geometry.MAX_REACH`, about 2425 m): wherever the largest legal perturbation
    and thermal growth take the arm, and whatever the noise draws, observations stay in the space.

    ## Rewards

    ``"dense"``: ``-(position_weight * e_p + orientation_weight * e_o)`` with ``e_p`` the
    position error (m) and ``e_o`` the geodesic orientation error (rad) between achieved and
    desired goal. ``"sparse"``: 0 on success (both errors within their tolerances), -1 otherwise.
    ``compute_reward`` is vectorised, so HER can relabel goals. The terms are in ``info``.
    Reward and ``info["is_success"]`` are judged on the float32 goals of the observation, so
    HER's relabelled rewards match the ones the env gave. By default the position tolerance
    and weight follow the arm's size (see :class:`ik_env.IKTask`): 0.01 m and 10 per m on the
    PUMA 560.

    ## Starting State

    The robot starts at the workspace centre with the nominal geometry. ``reset(seed=...)``
    restarts the robot's life (movement counter 0, perturbations undone, schedule re-armed,
    joints home) so a seed replays a run exactly; ``reset()`` without a seed draws a new target
    and leaves the robot where it is. ``options`` may give ``target_joints`` (6,) rad inside the
    joint limits or ``target_pose`` (12,) with a proper rotation instead of a drawn target.

    ``copy.deepcopy`` and pickling give an independent env with a PyBullet client of its own
    that continues exactly where the original was (see :class:`ik_env.SimulatedRobot`).

    ## Episode End

    ``"query"``: terminated after the one step; its ids (``ArmIK-v0``, ``PumaIK-v0``) register
    no time limit. ``"reach"``: terminated on success; truncated by the registered time limit
    (``ArmIKReach-v0``, ``PumaIKReach-v0``: 50 steps). The env never truncates by itself.

    ## Arguments

    See ``__init__``; ``gym.make("ArmIK-v0", robot="kuka-kr6-r700", workspace="reference", ...)``
    passes them.

    ## Version History

    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 4}  # noqa: RUF012 - Gymnasium's convention

    def __init__(
        self,
        workspace: str | tuple[ArrayLike, ArrayLike] | Workspace | None = None,
        *,
        robot: str | os.PathLike[str] | ArmGeometry | SimulatedRobot = "puma560",
        task: IKTask | None = None,
        mode: str = "query",
        perturbations: Iterable[tuple[int, Perturbation]] | None = None,
        position_noise: float = 0.0,
        orientation_noise: float = 0.0,
        cross_point_sensor: bool = False,
        payload_range: tuple[float, float] | None = None,
        reward_type: str = "dense",
        position_weight: float | None = None,
        orientation_weight: float = 1.0,
        position_tolerance: float | None = None,
        orientation_tolerance: float = 0.05,
        render_mode: str | None = None,
    ) -> None:
        """
        Parameters
        ----------
        workspace : {"small", "reference", "full", "paper-nn", "paper-psom"}, (low, high), Workspace or None
            Joint box (rad) that targets are drawn from and actions map onto (see
            :func:`ik_env.make_workspace`). None: ``"small"`` for an arm with a reference box
            (every catalogue arm), ``"full"`` for one without (a URDF loaded without ``reference``).
        robot : str, path-like, ArmGeometry or SimulatedRobot
            A catalogue name (``ik_env.ROBOTS``), an arm description, or a ``.urdf`` path, from
            which the env builds its robot with ``workspace``, ``perturbations``, the noise and
            ``cross_point_sensor``; or a prebuilt :class:`ik_env.SimulatedRobot`, which then has
            those already (giving them too raises ``ValueError``). The env owns it: ``close``
            closes it, and ``reset`` shares the env's generator with it.
        task : IKTask, optional
            A prebuilt task on that same robot (``task.robot is robot``), with its reward and
            tolerances (giving ``reward_type``, the weights or the tolerances too raises
            ``ValueError``); None: the env builds one from those arguments.
        mode : {"query", "reach"}
            One movement per episode, or movements until success.
        perturbations : sequence of (int, Perturbation), optional
            Applied when the movement counter reaches each index.
        position_noise : float, m
            Standard deviation of the observed position (and cross-point) noise per axis, at most
            :data:`ik_env.geometry.MAX_LENGTH` (100 m).
        orientation_noise : float, rad
            Standard deviation of each rotation-vector component of the orientation noise.
        cross_point_sensor : bool
            Report the measured cross-point in observations and in ``move``; anything but a bool
            raises ``TypeError``.
        payload_range : (float, float), kg, optional
            The arm carries a payload that changes between episodes: each ``reset`` draws one
            uniformly from ``(low, high)`` for the episode's movements (it moves the arm through
            joint compliance, a ``perturbations`` entry's ``joint_compliance``), reported as
            ``info["payload"]`` and kept in :attr:`payload`. Movements made through
            ``env.unwrapped.robot`` (``decomposition.train``) draw one each.
        reward_type : {"dense", "sparse"}
        position_weight : float, 1/m, optional
            Dense weight of the position error; None: scaled with the arm's reach (10 on the PUMA).
        orientation_weight : float, 1/rad
        position_tolerance : float, m, optional
            Success needs the position error at most this; None: scaled with the arm's reach
            (0.01 m on the PUMA).
        orientation_tolerance : float, rad
            Success needs the orientation error at most this.
        render_mode : {"rgb_array", "human"} or None
            ``"rgb_array"``: `render` returns a picture (240, 320, 3) of the arm with the target
            pose (a translucent green ball) and the reached pose (magenta), each with its x, y, z
            axes in red, green, blue. ``"human"``: PyBullet's GUI shows the same, updated at
            every ``reset`` and ``step``; without a display it raises ``RuntimeError`` here.
        """
        if mode not in _MODES:
            raise ValueError(f"mode must be one of {list(_MODES)}, got {mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if render_mode == "human":
            require_display()  # before anything is built: PyBullet's GUI would end the process
        self.mode: str = mode
        self.render_mode: str | None = render_mode
        self.robot: SimulatedRobot = build_robot(
            robot,
            self.np_random,
            workspace=workspace,
            perturbations=perturbations,
            position_noise=position_noise,
            orientation_noise=orientation_noise,
            cross_point_sensor=cross_point_sensor,
            payload_range=payload_range,
        )
        self.payload: float | None = None
        """kg: what the arm carries in this episode (``payload_range``); None without a range."""
        task_settings = {
            "reward_type": reward_type,
            "position_weight": position_weight,
            "orientation_weight": orientation_weight,
            "position_tolerance": position_tolerance,
            "orientation_tolerance": orientation_tolerance,
        }
        try:
            self.task: IKTask = build_task(task, self.robot, task_settings)
        except (TypeError, ValueError):
            if not isinstance(robot, SimulatedRobot):
                self.robot.close()  # a half-built env is never closed by its caller
            raise
        self.action_space: spaces.Box = action_space()
        self.observation_space: spaces.Dict = observation_space(self.robot)

    # --- the generator, shared with the robot ---------------------------------------------------
    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator: targets and sensor noise; ``robot.np_random`` is the same object."""
        return super().np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        # Gymnasium lets users (and wrappers) replace the generator; the robot must follow.
        self.robot.np_random = value
        gym.Env.np_random.fset(self, value)

    # --- Gymnasium API ------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, Any]]:
        super().reset(seed=seed)
        # super().reset replaces the generator without the setter when seeded.
        self.robot.np_random = self.np_random
        if seed is not None:
            self.robot.restart()
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(
                "options must be None or a dict with 'target_joints' (6,) rad or 'target_pose' (12,), "
                f"got {type(options).__name__}: {options!r}"
            )
        options = dict(options or {})
        target_joints = options.pop("target_joints", None)
        target_pose = options.pop("target_pose", None)
        if options:
            raise ValueError(f"options may hold 'target_joints' or 'target_pose', got unknown keys {sorted(options)}")
        self.task.reset(self.np_random, target_joints=target_joints, target_pose=target_pose)
        if self.robot.payload_range is not None:
            self.payload = float(self.np_random.uniform(*self.robot.payload_range))
        observation = observe(self.robot, self.task)
        success = self.task.is_success(observation["achieved_goal"], observation["desired_goal"])
        if self.render_mode == "human":
            self.render()
        return observation, self._info(self.robot.last_pose, bool(success))

    def step(self, action: ArrayLike) -> tuple[dict[str, NDArray[np.float32]], float, bool, bool, dict[str, Any]]:
        if not one_row(action):  # a policy's (6,) float row needs neither conversion nor the checks' messages
            action = real_array(action, "action", "a (6,) array of normalised joint actions")
            if action.shape != (6,) or not np.all(np.isfinite(action)):
                raise ValueError(
                    f"action must be a finite array of shape (6,), in [-1, 1] for the workspace box (beyond it "
                    f"only where the joints stay inside the joint limits), got shape {action.shape}: "
                    f"{action.tolist()!r}"
                )
        pose = self.robot.move(
            self.robot.workspace.to_joints(action), self.np_random, name="joints of action", payload=self.payload
        )
        observation = observe(self.robot, self.task)
        # The reward HER recomputes from stored goals, so it is judged on the float32 observation.
        reward, success = self.task.score(observation["achieved_goal"], observation["desired_goal"])
        info = self._info(pose, bool(success))
        terminated = True if self.mode == "query" else info["is_success"]
        if self.render_mode == "human":
            self.render()
        return observation, float(reward), terminated, False, info

    def _info(self, pose: Pose, success: bool) -> dict[str, Any]:
        info = step_info(self.robot, self.task, pose, success)
        if self.payload is not None:
            info["payload"] = self.payload
        return info

    def compute_reward(self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any) -> NDArray[np.float64]:
        """The task's reward (:meth:`ik_env.IKTask.compute_reward`), vectorised for HER.

        Parameters
        ----------
        achieved_goal, desired_goal : array-like, shape (12,) or (batch, 12)
        info : Any
            Unused; accepted for HER.

        Returns
        -------
        ndarray, shape () or (batch,)
        """
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def render(self) -> NDArray[np.uint8] | None:
        poses = {"target": self.task.goal, "reached": self.robot.last_pose.to_array()[0]}
        if self.render_mode == "rgb_array":
            return self.robot.image(**poses)
        if self.render_mode == "human":
            self.robot.show(**poses)
        return None

    def close(self) -> None:
        self.robot.close()

    def goal_observations(self, desired_goals: ArrayLike) -> dict[str, NDArray[np.float32]]:
        """Observations of the robot as it is now, for each of several desired goals.

        What a policy sees when asked for those targets; nothing moves or counts.

        Parameters
        ----------
        desired_goals : array-like, shape (n, 12)
            Target poses: position (m), then rotation row-major.

        Returns
        -------
        dict of float32 arrays, each with a leading axis of n
        """
        goals = np.asarray(desired_goals, dtype=np.float64)
        if goals.ndim != 2 or goals.shape[1] != 12 or not np.all(np.isfinite(goals)):
            raise ValueError(f"desired_goals must be finite with shape (n, 12), got shape {goals.shape}")
        single = observe(self.robot, self.task)
        n = len(goals)
        return {
            "observation": np.repeat(single["observation"][None], n, axis=0),
            "achieved_goal": np.repeat(single["achieved_goal"][None], n, axis=0),
            "desired_goal": goals.astype(np.float32),
        }


class PumaIKEnv(ArmIKEnv):
    """``PumaIK-v0``: :class:`ArmIKEnv` on the PUMA 560 of the paper, its workspaces and defaults.

    The env of the paper's experiments, as it was before other arms came: ``workspace`` first
    (``"paper-nn"`` by default) and the nominal robot as ``geometry``. Everything else is
    :class:`ArmIKEnv`'s, so ``PumaIKEnv(...)`` equals ``ArmIKEnv(..., robot=PUMA560)``.

    Parameters
    ----------
    workspace : {"paper-nn", "paper-psom", "full", "reference", "small"}, (low, high) or Workspace
        Joint box (rad) that targets are drawn from and actions map onto.
    geometry : DHGeometry
        The nominal robot; the PUMA 560 by default.
    **kwargs
        The keyword arguments of :class:`ArmIKEnv` other than ``robot``.
    """

    def __init__(
        self,
        workspace: str | tuple[ArrayLike, ArrayLike] | Workspace = "paper-nn",
        *,
        geometry: DHGeometry = PUMA560,
        **kwargs: Any,
    ) -> None:
        if not isinstance(geometry, DHGeometry):
            raise TypeError(f"geometry must be an ik_env.DHGeometry, got {type(geometry).__name__}")
        super().__init__(workspace, robot=geometry, **kwargs)
