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
- ``"standard"``: random movements of all six joints for ``DirectIK``; called again on a fitted
  learner (random sampling), it continues on-line like the fully overlapped strategy.

``sampling="grid"`` puts the movements on regular grids instead: two 3-D grids of n^3 nodes
for the partially overlapped strategy, one 6-D grid of n^6 for the standard one, n as large as
the budget allows. Adding a strategy is adding a class here and an entry in ``STRATEGIES``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from decomposition.decomposed import DecomposedIK
from decomposition.direct import DirectIK
from decomposition.records import ROLES
from ik_env import Workspace

__all__ = ["CHUNK", "SAMPLINGS", "STRATEGIES", "Stage", "Strategy"]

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
    learner: ClassVar[type]
    samplings: ClassVar[tuple[str, ...]] = ("random",)
    takes_joints: ClassVar[bool] = False

    def minimum(self, cross_point: str, sampling: str) -> int:
        """The smallest budget the strategy can run on, fresh."""
        raise NotImplementedError

    def continues(self, fitted: bool, sampling: str) -> bool:
        """Whether, called on a fitted learner, the strategy continues from its state (on-line)."""
        return False

    def stages(
        self,
        ik: Any,
        workspace: Workspace,
        budget: int,
        *,
        sampling: str,
        joints: NDArray[np.float64] | None,
        rng: np.random.Generator,
        continued: bool,
    ) -> Iterator[Stage]:
        """The movements to make, at most ``budget`` in all, drawn from ``rng`` as they are needed."""
        raise NotImplementedError


class _Offline(Strategy):
    """Phase 1 moves nu at theta_0; phase 2 moves theta at nu'; the independent strategy adds tau's."""

    three_phases: ClassVar[bool]

    def minimum(self, cross_point: str, sampling: str) -> int:
        if sampling == "grid":
            return 16  # 2 * 2^3
        return (3 if cross_point == "estimated" else 1) + (2 if self.three_phases else 1)

    def stages(
        self,
        ik: Any,
        workspace: Workspace,
        budget: int,
        *,
        sampling: str,
        joints: NDArray[np.float64] | None,
        rng: np.random.Generator,
        continued: bool,
    ) -> Iterator[Stage]:
        theta0, nu_ref = ik.references(workspace.center)
        low, high = workspace.low, workspace.high
        if sampling == "grid":
            n = int(np.floor((budget / 2) ** (1 / 3) + 1e-9))
            nu_grid, theta_grid = _grid(low[3:], high[3:], n), _grid(low[:3], high[:3], n)
            # Grid nodes (0,0,0), (0,0,1), (0,1,1) step nu_3 alone, then nu_2 alone: the cross-point steps.
            nu_grid = np.vstack([nu_grid[[0, 1, n + 1]], np.delete(nu_grid, [0, 1, n + 1], axis=0)])
            nu_prime = nu_grid[np.argmin(np.linalg.norm((nu_grid - nu_ref) / workspace.half_width[3:], axis=1))]
            phase_nu, phase_theta, phase_tau = nu_grid, theta_grid, np.empty((0, 6))
        else:
            estimated = ik.cross_point == "estimated"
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
    learner = DecomposedIK
    three_phases = True


class PartiallyOverlapped(_Offline):
    name = "partially-overlapped"
    learner = DecomposedIK
    samplings: ClassVar[tuple[str, ...]] = ("random", "grid")
    three_phases = False


class FullyOverlapped(Strategy):
    """Arbitrary movements teach every component; the first chunk starts with the cross-point steps."""

    name = "fully-overlapped"
    learner = DecomposedIK
    takes_joints = True

    def minimum(self, cross_point: str, sampling: str) -> int:
        return (3 if cross_point == "estimated" else 1) + 1

    def continues(self, fitted: bool, sampling: str) -> bool:
        return fitted

    def stages(
        self,
        ik: Any,
        workspace: Workspace,
        budget: int,
        *,
        sampling: str,
        joints: NDArray[np.float64] | None,
        rng: np.random.Generator,
        continued: bool,
    ) -> Iterator[Stage]:
        taken = 0

        def take(size: int) -> NDArray[np.float64]:
            """The next configurations: the task's, or random ones in the workspace."""
            nonlocal taken
            if joints is None:
                return workspace.sample(size, rng)
            batch = joints[taken : taken + size]
            taken += len(batch)
            return batch

        spent = 0
        if not continued:
            theta0, nu_ref = ik.references(workspace.center)
            steps = np.empty((0, 6))
            if ik.cross_point == "estimated":
                steps = _with(theta0, _cross_point_steps(nu_ref, workspace))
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
    learner = DirectIK
    samplings: ClassVar[tuple[str, ...]] = ("random", "grid")

    def minimum(self, cross_point: str, sampling: str) -> int:
        return 64 if sampling == "grid" else 1  # 2^6

    def continues(self, fitted: bool, sampling: str) -> bool:
        return fitted and sampling == "random"

    def stages(
        self,
        ik: Any,
        workspace: Workspace,
        budget: int,
        *,
        sampling: str,
        joints: NDArray[np.float64] | None,
        rng: np.random.Generator,
        continued: bool,
    ) -> Iterator[Stage]:
        if continued:
            spent = 0
            while spent < budget:
                batch = workspace.sample(min(CHUNK, budget - spent), rng)
                yield Stage(batch, then="partial_fit")
                spent += len(batch)
            return
        if sampling == "grid":
            n = int(np.floor(budget ** (1 / 6) + 1e-9))
            q = _grid(workspace.low, workspace.high, n)
        else:
            q = workspace.sample(budget, rng)
        yield Stage(q, then="fit")


STRATEGIES: dict[str, Strategy] = {
    strategy.name: strategy for strategy in (Independent(), PartiallyOverlapped(), FullyOverlapped(), Standard())
}
"""The strategies by name."""
