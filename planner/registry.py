"""Planner names -> factories."""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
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
    return check_planner_options(name, options)(**options)


def check_planner_options(name: str, options: dict[str, Any]) -> Callable[..., Planner]:
    """The factory of planner ``name``, once ``options`` are all names it takes; a ValueError
    naming the planner's options otherwise (checked without building the planner)."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown planner {name!r}; available: {', '.join(_REGISTRY)}")
    module_name, factory_name = _REGISTRY[name].split(":")
    factory = getattr(importlib.import_module(module_name), factory_name)
    accepted = _option_names(factory)
    unknown = sorted(set(options) - accepted) if accepted is not None else []
    if unknown:
        raise ValueError(f"planner {name!r} has no option {', '.join(map(repr, unknown))}; "
                         f"its options: {', '.join(sorted(accepted or ())) or 'none'}")  # fmt: skip
    return factory


def _option_names(factory: Any) -> set[str] | None:
    """The keyword options ``factory`` takes; None when it takes any (``**kwargs``)."""
    parameters = inspect.signature(factory).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
        return None
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return {p.name for p in parameters if p.kind in keyword}
