"""Named changes of the robot's geometry, shared by the ``relearn`` and ``exact`` experiments.

``relearn`` applies one mid-run, ``exact`` from the first movement (its learner starts from
scratch), so that both measure relearning after the same changes.
"""

from __future__ import annotations

from ik_env import Perturbation

__all__ = ["PERTURBATIONS"]

PERTURBATIONS = {
    "encoder shift": Perturbation(joint_offset=[0.04, 0.05, -0.04, 0.03, 0.0, 0.0]),
    "link length": Perturbation(a=[0.0, 0.03, 0.0, 0.0, 0.0, 0.0], d=[0.0, 0.0, 0.0, -0.02, 0.0, 0.0]),
    "bent gripper": Perturbation(tool_translation=[0.02, 0.0, 0.03], tool_rotation=[0.0, 0.12, 0.0]),
    "last links": Perturbation(alpha=[0.0, 0.0, 0.0, 0.0, 0.06, 0.0], d=[0.0, 0.0, 0.0, 0.0, 0.0, 0.03]),
}
