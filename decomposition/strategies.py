"""The learning strategies: which movements to make, and what each teaches.

A strategy (paper Sec. III, Figs. 8-10) is a small object that knows its minimum budget and
yields :class:`Stage` s: joints to command, the roles of the movements, and when to hand what
was observed to the learner. It never touches the robot or the learner itself: ``train``
moves, records and hands over. What a budget of M movements buys:

- ``"independent"``: three phases. phi_0 moves nu at theta_0 (its first movement, (theta_0, nu'),
  is also the reference of Omega_0, and with ``cross_point="estimated"`` its first three are the
  cross-point steps); Omega_0 moves theta with nu held at nu'; tau moves theta and nu at random.
  M is split in thirds.
- ``"partially-overlapped"``: phase 1 moves nu at theta_0 (phi_0, phi_0^-1, the cross-point);
  phase 2 moves theta at nu' and teaches tau and Omega_0 from the same movements. M/2 each.
- ``"fully-overlapped"``: arbitrary movements (random, or the ``joints`` a task visits) teach
  every component at once, on-line; called again, it continues from where it stopped.
- ``"standard"``: random movements of all six joints for ``DirectIK`` (or any other
  ``RecordLearner`` that is not a decomposition); called again on a fitted
  learner (random sampling), it continues on-line like the fully overlapped strategy.

``sampling="grid"`` puts the movements on regular grids instead: two 3-D grids of n^3 nodes
for the partially overlapped strategy, one 6-D grid of n^6 for the standard one, n as large as
the budget allows. Adding a strategy is adding a class here and an entry in ``STRATEGIES``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from decomposition.protocols import DecompositionLearner, RecordLearner
from decomposition.records import ROLES
from ik_env import Workspace

__all__ = ["CHUNK", "SAMPLINGS", "STRATEGIES", "Plan", "Stage", "Strategy"]

SAMPLINGS = ("random", "grid")
CHUNK = 50
"""On-line learning consumes the movements in chunks of this many."""


@dataclass(frozen=True)
class Stage:
    """Movements a strategy asks for, what they teach, and what to do once they are observed.

    Attributes
    ----------
    joints : ndarray, shape (m, 6), rad
        The configurations to command, in order.
    teaches : tuple of str
        The roles of these movements (``decomposition.records.ROLES``).
    held : str or ndarray of str, shape (m,)
        Which joints each movement holds at their reference (``decomposition.records.HELD``).
    then : {"collect", "fit", "partial_fit"}
        Keep the observations for a later stage, fit the learner on everything collected, or
        hand it to the learner on-line.
    reference : ndarray, shape (6,), rad, optional
        (theta_0, nu') the stages used, for ``fit``.
    """

    joints: NDArray[np.float64]
    teaches: tuple[str, ...] = ROLES
    held: str | NDArray[np.str_] = "none"
    then: str = "collect"
    reference: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class Plan:
    """Everything a strategy's stages depend on, fixed by ``train`` before anything moves.

    Attributes
    ----------
    workspace : ik_env.Workspace
        The joint box the movements are drawn from.
    budget : int
        Movements the stages may spend, at most.
    sampling : {"random", "grid"}
    joints : ndarray, shape (m, 6), rad, or None
        On-line strategies: the configurations to visit in order, instead of random ones.
    rng : numpy.random.Generator
    continued : bool
        Whether the learner is fitted and the strategy continues from its state.
    theta0, nu_ref : ndarray, shape (3,), rad
        The references the decomposition holds the arm and the wrist at (the learner's
        ``references``; the workspace centre for other learners).
    cross_point : {"estimated", "sensed", "nominal"}
        How the learner finds the cross-point ("nominal" for learners that need none): with
        "estimated", the decomposition's strategies spend three movements on it.
    """

    workspace: Workspace
    budget: int
    sampling: str
    joints: NDArray[np.float64] | None
    rng: np.random.Generator
    continued: bool
    theta0: NDArray[np.float64]
    nu_ref: NDArray[np.float64]
    cross_point: str


def _grid(low: NDArray[np.float64], high: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(low, high, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(low))


def _with(theta: NDArray[np.float64], nu: NDArray[np.float64]) -> NDArray[np.float64]:
    n = max(len(np.atleast_2d(theta)), len(np.atleast_2d(nu)))
    return np.hstack([np.broadcast_to(theta, (n, 3)), np.broadcast_to(nu, (n, 3))])


def _cross_point_steps(nu_start: NDArray[np.float64], workspace: Workspace) -> NDArray[np.float64]:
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


class Strategy:
    """What every strategy declares: its learner, samplings and minimum budget, and its stages."""

    name: ClassVar[str]
    learner: ClassVar[type] = DecompositionLearner
    """The contract of the learners it trains (``decomposition.protocols``)."""
    trains: ClassVar[str] = "DecomposedIK (a DecompositionLearner)"
    """The learners it trains, in words, for errors."""
    samplings: ClassVar[tuple[str, ...]] = ("random",)
    takes_joints: ClassVar[bool] = False

    def accepts(self, ik: object) -> bool:
        """Whether the strategy trains ``ik`` (it implements ``learner``).

        Parameters
        ----------
        ik : object
            The learner ``train`` was given.

        Returns
        -------
        bool
            False for a learner of the wrong kind (``train`` then names the strategies that take it).
        """
        return isinstance(ik, self.learner)

    def minimum(self, cross_point: str, sampling: str) -> int:
        """The smallest budget the strategy can run on, fresh.

        Parameters
        ----------
        cross_point : {"estimated", "sensed", "nominal"}
            The learner's cross-point source: "estimated" costs the strategies of the
            decomposition three movements at theta_0.
        sampling : {"random", "grid"}
            A grid needs at least two nodes along each of its axes.

        Returns
        -------
        int
            Movements, for a learner that is not fitted yet (a continued one needs one).
        """
        raise NotImplementedError

    def continues(self, fitted: bool, sampling: str) -> bool:
        """Whether, called on a fitted learner, the strategy continues from its state (on-line).

        Parameters
        ----------
        fitted : bool
            Whether the learner is fitted already.
        sampling : {"random", "grid"}

        Returns
        -------
        bool
            True to hand every movement to ``partial_fit_records``; False to start afresh with
            ``fit_records``.
        """
        return False

    def stages(self, plan: Plan) -> Iterator[Stage]:
        """The movements to make, at most ``plan.budget`` in all, drawn from ``plan.rng`` as they are needed.

        Parameters
        ----------
        plan : Plan
            The workspace, budget, sampling, references and cross-point source, fixed by ``train``.

        Yields
        ------
        Stage
            In order: the joints (m, 6) rad to command, what they teach and hold, and whether to
            collect, fit or update once they are observed.
        """
        raise NotImplementedError


class _Offline(Strategy):
    """Phase 1 moves nu at theta_0; phase 2 moves theta at nu'; the independent strategy adds tau's."""

    three_phases: ClassVar[bool]

    def minimum(self, cross_point: str, sampling: str) -> int:
        if sampling == "grid":
            return 16  # 2 * 2^3
        return (3 if cross_point == "estimated" else 1) + (2 if self.three_phases else 1)

    def stages(self, plan: Plan) -> Iterator[Stage]:
        theta0, nu_ref, workspace, budget, rng = plan.theta0, plan.nu_ref, plan.workspace, plan.budget, plan.rng
        low, high = workspace.low, workspace.high
        if plan.sampling == "grid":
            n = int(np.floor((budget / 2) ** (1 / 3) + 1e-9))
            nu_grid, theta_grid = _grid(low[3:], high[3:], n), _grid(low[:3], high[:3], n)
            # Grid nodes (0,0,0), (0,0,1), (0,1,1) step nu_3 alone, then nu_2 alone: the cross-point steps.
            nu_grid = np.vstack([nu_grid[[0, 1, n + 1]], np.delete(nu_grid, [0, 1, n + 1], axis=0)])
            nu_prime = nu_grid[np.argmin(np.linalg.norm((nu_grid - nu_ref) / workspace.half_width[3:], axis=1))]
            phase_nu, phase_theta, phase_tau = nu_grid, theta_grid, np.empty((0, 6))
        else:
            estimated = plan.cross_point == "estimated"
            steps = _cross_point_steps(nu_ref, workspace) if estimated else nu_ref[None]
            n_nu = max(len(steps), budget // (3 if self.three_phases else 2))
            n_tau = (budget - n_nu) // 2 if self.three_phases else 0
            n_theta = budget - n_nu - n_tau
            random_nu = rng.uniform(low[3:], high[3:], size=(max(n_nu - len(steps), 0), 3))
            phase_nu = np.vstack([steps, random_nu])[:n_nu]
            phase_theta = rng.uniform(low[:3], high[:3], size=(n_theta, 3))
            phase_tau = workspace.sample(n_tau, rng)
            nu_prime = nu_ref
        arm_teaches = ("omega0",) if self.three_phases else ("tau", "omega0")
        last = "collect" if len(phase_tau) else "fit"
        reference = np.concatenate([theta0, nu_prime])
        yield Stage(_with(theta0, phase_nu), teaches=("nu",), held="arm")
        yield Stage(_with(phase_theta, nu_prime), teaches=arm_teaches, held="wrist", then=last, reference=reference)
        if len(phase_tau):
            yield Stage(phase_tau, teaches=("tau",), then="fit", reference=reference)


class Independent(_Offline):
    name = "independent"
    three_phases = True


class PartiallyOverlapped(_Offline):
    name = "partially-overlapped"
    samplings: ClassVar[tuple[str, ...]] = ("random", "grid")
    three_phases = False


class FullyOverlapped(Strategy):
    """Arbitrary movements teach every component; the first chunk starts with the cross-point steps."""

    name = "fully-overlapped"
    takes_joints = True

    def minimum(self, cross_point: str, sampling: str) -> int:
        return (3 if cross_point == "estimated" else 1) + 1

    def continues(self, fitted: bool, sampling: str) -> bool:
        return fitted

    def stages(self, plan: Plan) -> Iterator[Stage]:
        taken, budget = 0, plan.budget

        def take(size: int) -> NDArray[np.float64]:
            """The next configurations: the task's, or random ones in the workspace."""
            nonlocal taken
            if plan.joints is None:
                return plan.workspace.sample(size, plan.rng)
            batch = plan.joints[taken : taken + size]
            taken += len(batch)
            return batch

        spent = 0
        if not plan.continued:
            theta0, nu_ref = plan.theta0, plan.nu_ref
            steps = np.empty((0, 6))
            if plan.cross_point == "estimated":
                steps = _with(theta0, _cross_point_steps(nu_ref, plan.workspace))
            first = np.vstack([steps, take(min(CHUNK, budget - len(steps)))])
            held = np.where(np.arange(len(first)) < len(steps), "arm", "none")
            yield Stage(first, held=held, then="fit", reference=np.concatenate([theta0, nu_ref]))
            spent = len(first)
        while spent < budget:
            batch = take(min(CHUNK, budget - spent))
            if not len(batch):
                return
            yield Stage(batch, then="partial_fit")
            spent += len(batch)


class Standard(Strategy):
    """Random (or 6-D grid) movements of all six joints; continued on-line when called again."""

    name = "standard"
    learner = RecordLearner
    trains = "DirectIK, CalibratedIK or another RecordLearner that is not a decomposition"
    samplings: ClassVar[tuple[str, ...]] = ("random", "grid")

    def minimum(self, cross_point: str, sampling: str) -> int:
        return 64 if sampling == "grid" else 1  # 2^6

    def continues(self, fitted: bool, sampling: str) -> bool:
        return fitted and sampling == "random"

    def accepts(self, ik: object) -> bool:
        # A decomposition learns from its own strategies' held movements, not from random ones alone.
        return isinstance(ik, RecordLearner) and not isinstance(ik, DecompositionLearner)

    def stages(self, plan: Plan) -> Iterator[Stage]:
        workspace, budget = plan.workspace, plan.budget
        if plan.continued:
            spent = 0
            while spent < budget:
                batch = workspace.sample(min(CHUNK, budget - spent), plan.rng)
                yield Stage(batch, then="partial_fit")
                spent += len(batch)
            return
        if plan.sampling == "grid":
            n = int(np.floor(budget ** (1 / 6) + 1e-9))
            q = _grid(workspace.low, workspace.high, n)
        else:
            q = workspace.sample(budget, plan.rng)
        yield Stage(q, then="fit")


STRATEGIES: dict[str, Strategy] = {
    strategy.name: strategy for strategy in (Independent(), PartiallyOverlapped(), FullyOverlapped(), Standard())
}
"""The strategies by name."""
