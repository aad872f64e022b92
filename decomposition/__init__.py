"""The paper's decomposition of the inverse kinematics into 3-input component learners.

::

    from sklearn.neighbors import KNeighborsRegressor
    from decomposition import DecomposedIK, DirectIK, train, evaluate

    ik = DecomposedIK(KNeighborsRegressor(n_neighbors=1))
    train(ik, env, strategy="partially-overlapped", movements=400, random_state=0)
    print(evaluate(ik, env, n_queries=200, random_state=1))
"""

from decomposition.cross_point import (
    nominal_offset,
    offset_from_fixed_arm,
    offset_from_samples,
    offset_from_sensed,
    offset_from_three_observations,
)
from decomposition.estimators import DecomposedIK, DirectIK, orientation_features
from decomposition.evaluation import Evaluation, check_omega0, evaluate
from decomposition.strategies import SAMPLINGS, STRATEGIES, minimum_movements, train

__all__ = [
    "SAMPLINGS",
    "STRATEGIES",
    "DecomposedIK",
    "DirectIK",
    "Evaluation",
    "check_omega0",
    "evaluate",
    "minimum_movements",
    "nominal_offset",
    "offset_from_fixed_arm",
    "offset_from_samples",
    "offset_from_sensed",
    "offset_from_three_observations",
    "orientation_features",
    "train",
]
