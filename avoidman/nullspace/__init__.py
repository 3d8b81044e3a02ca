"""The null-space layer: pure array functions on Jacobian stacks, batched along leading axes."""

from .assumptions import all_non_singular, part_non_singular, predicted_rank_bands
from .avoidance import (
    AvoidanceStage,
    first_avoidance_matrices,
    next_stage,
    plural_avoidance_matrices,
    projector_rank,
    tolerance_for,
)
from .ellipsoid import (
    Ellipsoid,
    avoidance_ellipsoids,
    ellipsoid_kind,
    ellipsoid_measure,
    unit_ball_volume,
)
from .projector import (
    complement_projector,
    null_space_projector,
    pseudo_inverse,
    range_projector,
)
from .rank import (
    DEFAULT_RTOL,
    NEAR_SINGULAR_RATIO,
    check_rtol,
    numerical_rank,
    rank_tolerance,
    velocity_scale,
)
from .realize import Realization, TaskVerdict, realize
from .stopping import stoppable, stoppable_after
from .svd import compact_svd, left_singular_vectors, singular_values

__all__ = [
    "DEFAULT_RTOL",
    "NEAR_SINGULAR_RATIO",
    "AvoidanceStage",
    "Ellipsoid",
    "Realization",
    "TaskVerdict",
    "all_non_singular",
    "avoidance_ellipsoids",
    "check_rtol",
    "compact_svd",
    "complement_projector",
    "ellipsoid_kind",
    "ellipsoid_measure",
    "first_avoidance_matrices",
    "left_singular_vectors",
    "next_stage",
    "null_space_projector",
    "numerical_rank",
    "part_non_singular",
    "plural_avoidance_matrices",
    "predicted_rank_bands",
    "projector_rank",
    "pseudo_inverse",
    "range_projector",
    "rank_tolerance",
    "realize",
    "singular_values",
    "stoppable",
    "stoppable_after",
    "tolerance_for",
    "unit_ball_volume",
    "velocity_scale",
]
