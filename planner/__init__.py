"""Planners: turn a target cloud and part clouds into part poses.

>>> from planner import load_planner
>>> plan = load_planner("oracle").plan(target, parts, target_labels=labels)
"""

from planner.plan import Plan, Planner, check_inputs
from planner.registry import available_planners, load_planner, register_planner

__all__ = [
    "Plan",
    "Planner",
    "available_planners",
    "check_inputs",
    "load_planner",
    "register_planner",
]
