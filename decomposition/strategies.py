"""``train``: move the robot by a learning strategy's schedule and fit the learner.

The strategies (paper Sec. III, Figs. 8-10) and what a budget of M movements buys:

- ``"independent"``: three phases. phi_0 moves nu at theta_0 (its first movement, (theta_0, nu'),
  is also the reference of Omega_0, and with ``cross_point="estimated"`` its first three are the
  cross-point steps); Omega_0 moves theta with nu held at nu'; tau moves theta and nu at random.
  M is split in thirds.
- ``"partially-overlapped"``: phase 1 moves nu at theta_0 (phi_0, phi_0^-1, the cross-point);
  phase 2 moves theta at nu' and teaches tau and Omega_0 from the same movements. M/2 each.
- ``"fully-overlapped"``: arbitrary movements (random, or the ``joints`` a task visits) teach
  every component at once, on-line; called again, it continues from where it stopped.
- ``"standard"``: random movements of all six joints for ``DirectIK``; called again on a fitted
  learner (random sampling), it continues on-line like the fully overlapped strategy.

``sampling="grid"`` puts the movements on regular grids instead: two 3-D grids of n^3 nodes
for the partially overlapped strategy, one 6-D grid of n^6 for the standard one, n as large as
the budget allows.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from tqdm.auto import tqdm

from decomposition.cross_point import (
    nominal_offset,
    offset_from_fixed_arm,
    offset_from_sensed,
    offset_from_three_observations,
)
from decomposition.estimators import DecomposedIK, DirectIK
from ik_env import Pose, project_to_so3

__all__ = ["SAMPLINGS", "STRATEGIES", "minimum_movements", "train"]

STRATEGIES = ("independent", "partially-overlapped", "fully-overlapped", "standard")
SAMPLINGS = ("random", "grid")
_CHUNK = 50  # on-line learning consumes the movements in chunks of this many


def _rng(random_state: Any) -> np.random.Generator:
    if isinstance(random_state, np.random.Generator):
        return random_state
    return np.random.default_rng(random_state)


def minimum_movements(strategy: str, cross_point: str = "estimated", sampling: str = "random") -> int:
    """The smallest budget a strategy can run on."""
    if sampling == "grid":
        return 16 if strategy == "partially-overlapped" else 64  # 2 * 2^3, 2^6
    steps = 3 if cross_point == "estimated" else 1
    return {"independent": steps + 2, "partially-overlapped": steps + 1, "fully-overlapped": steps + 1}.get(strategy, 1)


def _check_arguments(ik, env, strategy, movements, sampling, joints) -> None:
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {list(STRATEGIES)}, got {strategy!r}")
    if sampling not in SAMPLINGS:
        raise ValueError(f"sampling must be one of {list(SAMPLINGS)}, got {sampling!r}")
    if strategy == "standard" and not isinstance(ik, DirectIK):
        raise ValueError(
            f"strategy 'standard' trains a DirectIK, got {type(ik).__name__}; a DecomposedIK takes "
            "'independent', 'partially-overlapped' or 'fully-overlapped'"
        )
    if strategy != "standard" and not isinstance(ik, DecomposedIK):
        raise ValueError(
            f"strategy {strategy!r} trains a DecomposedIK, got {type(ik).__name__}; a DirectIK takes 'standard'"
        )
    if sampling == "grid" and strategy not in ("partially-overlapped", "standard"):
        raise ValueError(
            f"sampling='grid' works with strategies 'partially-overlapped' and 'standard', got {strategy!r}"
        )
    if joints is not None and strategy != "fully-overlapped":
        raise ValueError(f"joints= is for strategy 'fully-overlapped' (on-line learning), got {strategy!r}")
    if isinstance(movements, bool) or not isinstance(movements, int | np.integer):
        raise TypeError(f"movements must be an int, got {movements!r}")
    cross_point = getattr(ik, "cross_point", "nominal")
    if _continues(ik, strategy, sampling):
        least = 1
    else:
        least = minimum_movements(strategy, cross_point, sampling)
    if movements < least:
        raise ValueError(
            f"movements={movements} is too small for strategy {strategy!r} with sampling={sampling!r} and "
            f"cross_point={cross_point!r}: it needs at least {least}"
        )
    if cross_point == "sensed" and not env.unwrapped.robot.cross_point_sensor:
        raise ValueError("cross_point='sensed' needs an env made with cross_point_sensor=True")


class _Mover:
    """Moves the robot and keeps its observations: the only place training spends movements."""

    def __init__(self, env, budget: int, progress: bool, description: str) -> None:
        self.robot = env.unwrapped
        self.budget = budget
        self.spent = 0
        self.bar = tqdm(total=budget, desc=description, unit="movement", disable=not progress, leave=False)

    def move(self, q: NDArray) -> Pose:
        q = np.atleast_2d(q)
        if self.spent + len(q) > self.budget:
            raise RuntimeError(f"internal error: a schedule asked for {self.spent + len(q)} of {self.budget} movements")
        before = self.robot.movements
        pose = self.robot.move(q)
        self.spent += self.robot.movements - before
        self.bar.update(len(q))
        return pose

    def close(self) -> None:
        self.bar.close()


def _grid(low: NDArray, high: NDArray, n: int) -> NDArray:
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(low, high, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(low))


def _with(theta: NDArray, nu: NDArray) -> NDArray:
    n = max(len(np.atleast_2d(theta)), len(np.atleast_2d(nu)))
    return np.hstack([np.broadcast_to(theta, (n, 3)), np.broadcast_to(nu, (n, 3))])


def _cross_point_steps(nu_start: NDArray, workspace) -> NDArray:
    """nu at the start, after a step of nu_3 alone, then of nu_2 alone (inside the workspace)."""
    step = 0.25 * workspace.half_width[3:]
    centre = workspace.center[3:]
    direction = np.where(nu_start[1:] <= centre[1:], 1.0, -1.0)  # step towards the centre
    first = nu_start.copy()
    second = first.copy()
    second[2] += direction[1] * step[2]
    third = second.copy()
    third[1] += direction[0] * step[1]
    return np.vstack([first, second, third])


def train(
    ik: DecomposedIK | DirectIK,
    env,
    *,
    strategy: str,
    movements: int,
    sampling: str = "random",
    joints: ArrayLike | None = None,
    random_state: int | np.random.Generator | None = None,
    progress: bool = False,
) -> DecomposedIK | DirectIK:
    """Move the robot by ``strategy``'s schedule and fit ``ik`` on what it observes.

    Parameters
    ----------
    ik : DecomposedIK or DirectIK
    env : gymnasium.Env
        A ``PumaIK`` env (``env.unwrapped.move`` spends the movements).
    strategy : {"independent", "partially-overlapped", "fully-overlapped", "standard"}
    movements : int
        Budget; never exceeded. ``ik.movements_`` records what was spent (added up over calls).
    sampling : {"random", "grid"}
    joints : array-like, shape (m, 6), rad, optional
        Fully overlapped only: the configurations to move to (a task's), in order, instead of
        random ones; at most ``movements`` of them are used.
    random_state : int, Generator or None
    progress : bool
        Show a progress bar over the movements.

    Returns
    -------
    ik, fitted.
    """
    _check_arguments(ik, env, strategy, movements, sampling, joints)
    continued = _continues(ik, strategy, sampling)
    rng = _rng(random_state)
    mover = _Mover(env, int(movements), progress, f"{strategy} training")
    try:
        if strategy == "standard":
            _train_standard(ik, mover, sampling, rng, continued)
        elif strategy == "fully-overlapped":
            _train_fully_overlapped(ik, mover, joints, rng)
        else:
            _train_offline(ik, mover, strategy, sampling, rng)
    finally:
        mover.close()
    ik.movements_ = getattr(ik, "movements_", 0) + mover.spent if continued else mover.spent
    return ik


def _continues(ik, strategy: str, sampling: str) -> bool:
    """On-line strategies called again on a fitted learner continue from its state."""
    if strategy == "fully-overlapped":
        return hasattr(ik, "_records")
    return strategy == "standard" and sampling == "random" and hasattr(ik, "model_")


def _train_standard(ik: DirectIK, mover: _Mover, sampling: str, rng, continued: bool) -> None:
    workspace = mover.robot.workspace
    if continued:
        while mover.spent < mover.budget:
            q = workspace.sample(min(_CHUNK, mover.budget - mover.spent), rng)
            ik.partial_fit(mover.move(q).to_array(), q)
        return
    if sampling == "grid":
        n = int(np.floor(mover.budget ** (1 / 6) + 1e-9))
        q = _grid(workspace.low, workspace.high, n)
    else:
        q = workspace.sample(mover.budget, rng)
    pose = mover.move(q)
    ik.fit(pose.to_array(), q)


def _references(ik: DecomposedIK, workspace) -> tuple[NDArray, NDArray]:
    theta0 = workspace.center[:3] if ik.theta0 is None else np.asarray(ik.theta0, dtype=np.float64)
    nu_ref = workspace.center[3:] if ik.nu_ref is None else np.asarray(ik.nu_ref, dtype=np.float64)
    return theta0, nu_ref


def _offset(ik: DecomposedIK, robot, pose: Pose) -> NDArray:
    """t from the configured source; ``pose`` holds phase 1's observations, all at theta_0.

    Estimated: the phase starts with the paper's three observations (nu_3, then nu_2 stepped
    alone), which determine the cross-point; when the phase has more movements, all at theta_0,
    one least-squares fit over all of them gives the same point without noise and averages
    sensor noise with it.
    """
    if ik.cross_point == "nominal":
        return nominal_offset(ik.nominal_geometry or robot.nominal_geometry)
    if ik.cross_point == "sensed":
        return offset_from_sensed(pose.position, pose.rotation, pose.cross_point)
    if len(pose) == 3:
        return offset_from_three_observations(pose.position, pose.rotation)[0]
    return offset_from_fixed_arm(pose.position, pose.rotation)[0]


def _tau_inputs(ik: DecomposedIK, pose: Pose, offset: NDArray) -> NDArray:
    if ik.cross_point == "sensed":
        return pose.cross_point
    return pose.position - pose.rotation @ offset


def _train_offline(ik: DecomposedIK, mover: _Mover, strategy: str, sampling: str, rng) -> None:
    robot = mover.robot
    workspace = robot.workspace
    theta0, nu_ref = _references(ik, workspace)
    nu_low, nu_high = workspace.low[3:], workspace.high[3:]
    theta_low, theta_high = workspace.low[:3], workspace.high[:3]
    estimated = ik.cross_point == "estimated"
    budget = mover.budget
    if sampling == "grid":
        n = int(np.floor((budget / 2) ** (1 / 3) + 1e-9))
        nu_grid, theta_grid = _grid(nu_low, nu_high, n), _grid(theta_low, theta_high, n)
        # Grid nodes (0,0,0), (0,0,1), (0,1,1) step nu_3 alone, then nu_2 alone: the cross-point steps.
        nu_grid = np.vstack([nu_grid[[0, 1, n + 1]], np.delete(nu_grid, [0, 1, n + 1], axis=0)])
        nu_prime = nu_grid[np.argmin(np.linalg.norm((nu_grid - nu_ref) / workspace.half_width[3:], axis=1))]
        phase_nu, phase_theta, phase_tau = nu_grid, theta_grid, np.empty((0, 6))
    else:
        steps = _cross_point_steps(nu_ref, workspace) if estimated else nu_ref[None]
        shares = 3 if strategy == "independent" else 2
        n_nu = max(len(steps), budget // shares)
        n_tau = (budget - n_nu) // 2 if strategy == "independent" else 0
        n_theta = budget - n_nu - n_tau
        phase_nu = np.vstack([steps, rng.uniform(nu_low, nu_high, size=(max(n_nu - len(steps), 0), 3))])[:n_nu]
        phase_theta = rng.uniform(theta_low, theta_high, size=(n_theta, 3))
        phase_tau = workspace.sample(n_tau, rng)
        nu_prime = nu_ref
    # Phase 1: nu moves at theta_0. Its movement (theta_0, nu') is Omega_0's reference.
    q_nu = _with(theta0, phase_nu)
    pose_nu = mover.move(q_nu)
    offset = _offset(ik, robot, pose_nu)
    reference_row = int(np.argmin(np.linalg.norm(phase_nu - nu_prime, axis=1)))
    omega_ref = pose_nu.rotation[reference_row]
    # Phase 2: theta moves at nu'.
    q_theta = _with(phase_theta, nu_prime)
    pose_theta = mover.move(q_theta)
    omega0_labels = omega_ref @ np.swapaxes(pose_theta.rotation, 1, 2)

    def record(q, pose, labels=None, **roles):
        if labels is None:  # at theta_0 Omega_0 is I; for tau-only records it is never used
            labels = np.broadcast_to(np.eye(3), (len(q), 3, 3))
        return ik._new_records(q, pose.rotation, _tau_inputs(ik, pose, offset), labels, **roles)

    parts = [
        record(q_nu, pose_nu, known=True, tau=False, omega0=False, nu=True),
        record(
            q_theta,
            pose_theta,
            omega0_labels,
            known=True,
            tau=strategy == "partially-overlapped",
            omega0=True,
            nu=False,
        ),
    ]
    if len(phase_tau):
        parts.append(record(phase_tau, mover.move(phase_tau), known=False, tau=True, omega0=False, nu=False))
    records = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    ik._fit_records(records, tool_offset=offset, theta0=theta0, nu_ref=nu_prime)
    # Omega_0's labels all hang on one observation, Omega(theta_0, nu'); phi_0^-1, fitted on every
    # phase-1 movement, estimates it too. A memory-based learner gives back the observation itself;
    # a smooth one averages the sensor noise out of it, so relabel with its estimate.
    estimate = project_to_so3(ik.phi0_inverse_.predict(nu_prime[None]))[0]
    if not np.allclose(estimate, omega_ref, rtol=0, atol=1e-12):
        phase2 = np.flatnonzero(records["omega0"])
        records["labels"][phase2] = estimate @ np.swapaxes(records["rotation"][phase2], 1, 2)
        ik._fit_records(records, tool_offset=offset, theta0=theta0, nu_ref=nu_prime)


def _train_fully_overlapped(ik: DecomposedIK, mover: _Mover, joints, rng) -> None:
    robot = mover.robot
    workspace = robot.workspace
    source = None if joints is None else robot.robot.check_joints(joints, "joints")
    taken = 0

    def take(size: int) -> NDArray:
        """The next configurations: the task's, or random ones in the workspace."""
        nonlocal taken
        if source is None:
            return workspace.sample(size, rng)
        batch = source[taken : taken + size]
        taken += len(batch)
        return batch

    if not hasattr(ik, "_records"):
        theta0, nu_ref = _references(ik, workspace)
        steps = (
            _with(theta0, _cross_point_steps(nu_ref, workspace)) if ik.cross_point == "estimated" else np.empty((0, 6))
        )
        q = np.vstack([steps, take(min(_CHUNK, mover.budget - len(steps)))])
        pose = mover.move(q)
        offset = None
        if ik.cross_point == "estimated":
            offset = offset_from_three_observations(pose.position[:3], pose.rotation[:3])[0]
        ik._fit(pose.to_array(), q, pose.cross_point, tool_offset=offset, theta0=theta0, nu_ref=nu_ref)
    while mover.spent < mover.budget:
        batch = take(min(_CHUNK, mover.budget - mover.spent))
        if not len(batch):
            break
        pose = mover.move(batch)
        ik.partial_fit(pose.to_array(), batch, pose.cross_point)
