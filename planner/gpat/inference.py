"""GPAT's inference options in one value, checked when it is made (as
:class:`~planner.pose_estimation.PoseEstimatorConfig` is for the pose estimator)."""

from __future__ import annotations

from dataclasses import dataclass

from planner.gpat.quota import check_max_share, check_min_share
from planner.gpat.views import check_views
from planner.islands import check_island_radius
from planner.pose_estimation import PoseEstimatorConfig
from planner.refine import DEFAULT_RELAXATION, check_relaxation, check_steps
from planner.scale import check_rescale

DEFAULT_MIN_SHARE = 0.5  # tokens reserved per part, as a share of its area's (quota.py)
DEFAULT_MAX_SHARE = 6.0  # most tokens per part, as a multiple of its area's share
DEFAULT_ISLAND_RADIUS = 2.0  # points linked within this many point spacings (islands.py)
DEFAULT_REFINE_STEPS = 6  # joint ICP steps of the placed parts on the prefix (refine.py)
DEFAULT_VIEWS = 1  # views (orientation, slots, FPS seed) planned at once, combined (views.py)


@dataclass(frozen=True)
class GPATInference:
    """How a GPAT-family model's output becomes a plan: the token quota of each part
    (``min_share``, ``max_share``), the islands cut from its segment (``island_radius``), the
    views combined (``views``), the joint refinement (``refine_steps``,
    ``refine_relaxation``), the pose estimator's ICP (``icp_iterations``) and the unit
    (``rescale``)."""

    icp_iterations: int = 0
    min_share: float = DEFAULT_MIN_SHARE
    max_share: float = DEFAULT_MAX_SHARE
    island_radius: float = DEFAULT_ISLAND_RADIUS
    refine_steps: int = DEFAULT_REFINE_STEPS
    views: int = DEFAULT_VIEWS
    refine_relaxation: float = DEFAULT_RELAXATION
    rescale: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "min_share", check_min_share(self.min_share))
        object.__setattr__(self, "max_share", check_max_share(float(self.max_share)))
        object.__setattr__(self, "island_radius", check_island_radius(self.island_radius))
        object.__setattr__(self, "refine_steps", check_steps(self.refine_steps, "refine_steps"))
        object.__setattr__(self, "refine_relaxation", check_relaxation(self.refine_relaxation))
        object.__setattr__(self, "views", check_views(self.views))
        object.__setattr__(self, "rescale", check_rescale(self.rescale))
        _ = self.estimator  # its own checks

    @property
    def estimator(self) -> PoseEstimatorConfig:
        return PoseEstimatorConfig(icp_iterations=self.icp_iterations)
