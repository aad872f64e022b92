"""The paper's decomposition of the inverse kinematics into 3-input component learners.

::

    from sklearn.neighbors import KNeighborsRegressor
    from decomposition import DecomposedIK, DirectIK, train, evaluate

    ik = DecomposedIK(KNeighborsRegressor(n_neighbors=1))
    train(ik, env, strategy="partially-overlapped", movements=400, random_state=0)
    print(evaluate(ik, env, n_queries=200, random_state=1))

``train`` runs a strategy (``strategies``): it moves the robot by the strategy's stages and
hands the observed ``Records`` to the estimator's ``fit_records`` / ``partial_fit_records``.
"""

from importlib.metadata import version as _version

from decomposition._base import orientation_features
from decomposition._component import clone_regressor
from decomposition.cross_point import (
    nominal_offset,
    offset_from_fixed_arm,
    offset_from_samples,
    offset_from_sensed,
    offset_from_three_observations,
)
from decomposition.decomposed import DecomposedIK
from decomposition.direct import DirectIK
from decomposition.evaluation import Evaluation, check_omega0, evaluate
from decomposition.labels import relabel
from decomposition.offset_wrist import OffsetWristIK
from decomposition.protocols import DecompositionLearner, RecordLearner
from decomposition.records import Memory, Records
from decomposition.residual import NominalComponent, Residual
from decomposition.residual_prior import PriorComponent
from decomposition.scoring import pose_error_scorer
from decomposition.self_check import SelfCheckError, SelfCheckWarning, pose_misfit
from decomposition.solutions import PoseSolutions, Solutions
from decomposition.strategies import SAMPLINGS, STRATEGIES, Plan, Stage, Strategy
from decomposition.training import minimum_movements, train
from decomposition.training_range import TrainingRange
from decomposition.wrist import WristOffsetWarning, wrist_residual, wrist_warning

__version__ = _version("puma-ik-decomposition")

__all__ = [
    "SAMPLINGS",
    "STRATEGIES",
    "DecomposedIK",
    "DecompositionLearner",
    "DirectIK",
    "Evaluation",
    "Memory",
    "NominalComponent",
    "OffsetWristIK",
    "Plan",
    "PoseSolutions",
    "PriorComponent",
    "RecordLearner",
    "Records",
    "Residual",
    "SelfCheckError",
    "SelfCheckWarning",
    "Solutions",
    "Stage",
    "Strategy",
    "TrainingRange",
    "WristOffsetWarning",
    "check_omega0",
    "clone_regressor",
    "evaluate",
    "minimum_movements",
    "nominal_offset",
    "offset_from_fixed_arm",
    "offset_from_samples",
    "offset_from_sensed",
    "offset_from_three_observations",
    "orientation_features",
    "pose_error_scorer",
    "pose_misfit",
    "relabel",
    "train",
    "wrist_residual",
    "wrist_warning",
]
