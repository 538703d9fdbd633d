"""Planner names -> factories."""

from __future__ import annotations

import importlib
from typing import Any

from planner.plan import Planner

# name -> "module:factory"; modules are imported only when a planner is loaded
_REGISTRY: dict[str, str] = {
    "oracle": "planner.oracle:OraclePlanner",
    "opt": "planner.opt:OptPlanner",
    "icp": "planner.icp_planner:ICPPlanner",
    "gpat": "planner.gpat.planner:gpat_planner",
    "tf": "planner.gpat.planner:tf_planner",
    "reg": "planner.gpat.planner:reg_planner",
}


def available_planners() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def register_planner(name: str, target: str) -> None:
    """Register ``name`` as ``"module:factory"`` (a class or function returning a Planner)."""
    if ":" not in target:
        raise ValueError(f"planner target must look like 'module:factory', got {target!r}")
    _REGISTRY[name] = target


def load_planner(name: str, **options: Any) -> Planner:
    """A planner by name, with its options (e.g. ``load_planner("opt", max_evals=500)``)."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown planner {name!r}; available: {', '.join(_REGISTRY)}")
    module_name, factory = _REGISTRY[name].split(":")
    planner = getattr(importlib.import_module(module_name), factory)(**options)
    return planner
