"""Cost of a movement with the non-geometric errors on, and the PUMA's deflections under payload.

Run: ``python benchmarks/bench_nongeometric.py [--movements N]``.

Times ``move`` one row at a time and batched (best of 5, ``paper-psom``) for: no errors,
compliance (two inverse-dynamics calls per movement), periodic errors, thermal growth, and all
of them; then prints the deflection of the PUMA at the ``paper-psom`` centre with 0, 2 and 5 kg
at the flange for a stiffness of 1e5 N m/rad on joints 1-3 and 2e4 N m/rad on the wrist, and how
far the cross-point then moves with the wrist joints alone (30 arm configurations of ``paper-psom``,
20 wrist configurations each: the mean and the largest of each configuration's largest move). The
decomposition takes the cross-point as a function of the arm joints only; a payload's torque on
joints 2 and 3 depends on the wrist too, which is by how much that stops holding.
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import best_seconds

from ik_env import PUMA560, Perturbation, SimulatedRobot, cross_point, make_workspace

COMPLIANCE = np.array([1e-5, 1e-5, 1e-5, 5e-5, 5e-5, 5e-5])  # rad/(N m)
KINDS = {
    "none": Perturbation(),
    "compliance": Perturbation(joint_compliance=COMPLIANCE, payload=2.0),
    "periodic": Perturbation(periodic_amplitude=np.full((6, 2), 5e-5), periodic_phase=np.full((6, 2), 0.3)),
    "thermal": Perturbation(thermal_growth=1e-4, thermal_time_constant=1000.0),
}
KINDS["all"] = KINDS["compliance"] + KINDS["periodic"] + KINDS["thermal"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--movements", type=int, default=5000)
    args = parser.parse_args()
    q = make_workspace("paper-psom", PUMA560).sample(args.movements, np.random.default_rng(0))
    base = {}
    print("kind        one row (us)  ratio  batched (us)  ratio")
    for kind, perturbation in KINDS.items():
        robot = SimulatedRobot(workspace="paper-psom", perturbations=[(0, perturbation)])
        single = best_seconds(lambda r=robot: [r.move(row) for row in q], repeats=5) / len(q) * 1e6
        batched = best_seconds(lambda r=robot: r.move(q), repeats=5) / len(q) * 1e6
        base.setdefault("single", single)
        base.setdefault("batched", batched)
        print(
            f"{kind:11s} {single:12.1f} {single / base['single']:6.2f} {batched:13.1f} {batched / base['batched']:6.2f}"
        )
        robot.close()
    centre = make_workspace("paper-psom", PUMA560).center
    nominal = SimulatedRobot(workspace="paper-psom").true_pose(centre).position[0]
    for payload in (0.0, 2.0, 5.0):
        robot = SimulatedRobot(
            workspace="paper-psom", perturbations=[(0, Perturbation(joint_compliance=COMPLIANCE, payload=payload))]
        )
        deflection = robot.true_joints(centre)[0] - centre
        sag = np.linalg.norm(robot.true_pose(centre).position[0] - nominal) * 1e3
        arcsec = np.round(np.degrees(deflection) * 3600, 2).tolist()
        print(f"payload {payload:.0f} kg: joint deflection {arcsec} arcsec, flange moves {sag:.3f} mm")
        print(f"  cross-point moved by the wrist alone: {_wrist_spread(robot)}")
        robot.close()


def _wrist_spread(robot: SimulatedRobot) -> str:
    """How far the deflected arm's cross-point moves when only the wrist joints change (mm)."""
    rng = np.random.default_rng(0)
    largest = []
    for _ in range(30):
        q = robot.workspace.sample(20, rng)
        q[:, :3] = q[0, :3]  # one arm configuration, 20 wrist configurations
        centres = cross_point(robot.geometry, robot.true_joints(q))
        largest.append(1e3 * np.linalg.norm(centres - centres.mean(axis=0), axis=1).max())
    return f"mean {np.mean(largest):.3f} mm, largest {np.max(largest):.3f} mm"


if __name__ == "__main__":
    main()
