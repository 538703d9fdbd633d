"""Assembly order: which part to place first.

Bottom-up by the lowest point of each part at its goal (a part never goes under one placed
before it), ties (within ``layer`` metres) broken far-to-near from the robot base, so the arm
does not reach over parts it has just placed (:func:`assembly_order`). Then the fingers:
:func:`placing_sequence` moves a part ahead when a part placed before it would leave it no
grasp whose fingers clear the assembly (a shelf goes in before the second side panel, the legs
of a table before its top), counting how many placed parts the best grasp of each would meet;
where that leaves a choice, a part the others' hands would pass near on their way down waits
for them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

TABLE = -1  # the blocker standing for the table (always there)


def assembly_order(
    lowest_points: np.ndarray, goal_positions: np.ndarray, robot_base: np.ndarray,
    layer: float = 0.01,
) -> list[int]:  # fmt: skip
    """Indices of the parts in placing order.

    ``lowest_points`` (N,) world z of each part's lowest vertex at its goal; ``goal_positions``
    (N, 3) its goal position; ``robot_base`` (2,) the base's xy. Layers are ``layer`` thick
    from the lowest part's lowest point up, so parts resting on the table share the first.
    """
    lowest_points = np.asarray(lowest_points, dtype=float)
    base = lowest_points.min() if lowest_points.size else 0.0  # layers start at the lowest part
    layers = np.floor((lowest_points - base) / layer)
    distance = np.linalg.norm(np.asarray(goal_positions)[:, :2] - np.asarray(robot_base), axis=1)
    return [int(k) for k in np.lexsort((-distance, layers))]


def placing_sequence(
    bottom_up: list[int],
    blockers: Mapping[int, list[frozenset[int]]],
    near: Mapping[int, list[frozenset[int]]] | None = None,
) -> list[int]:
    """The order to place parts in, from the bottom-up order and what blocks each grasp.

    ``blockers[k]`` lists, for each grasp option of part ``k``, the parts (and ``TABLE``)
    its fingers would run into at the place, or the hand on its way down to it, if those were
    already there; options the table blocks count only when all of a part's options are (the
    order cannot help those). A part's
    *cost* given the parts placed so far is the fewest placed parts any of its options runs
    into. Each step places the part whose placing adds least to the other remaining parts'
    costs, then the one of least cost itself, then the first in bottom-up order: without
    blockers the order stays bottom-up, a part that would block every grasp of another waits
    for it (a shelf goes in before the second side panel, table legs before the top), and a
    part that is blocked anyway does not let a worse blocker in ahead of it. A part without
    options never blocks the sequence.

    ``near[k]``, given, lists for the same options the parts its hand would pass nearer than
    a clearance on its way down (:func:`robots.executor.descent_touched`): the same two costs
    counted on them break the ties the blockers leave, before the bottom-up order.
    """
    usable = {  # the table does not depend on the order: options it blocks are a last resort
        k: [b for b in options if TABLE not in b] or [b - {TABLE} for b in options]
        for k, options in blockers.items()
    }

    def cost(part: int, done: set[int], sets: Mapping[int, list[frozenset[int]]] = usable) -> int:
        return min((len(blocked & done) for blocked in sets.get(part) or []), default=0)

    passes = near or {}
    placed: set[int] = set()
    remaining, order = list(bottom_up), []
    while remaining:

        def key(k: int) -> tuple[int, int, int, int, int]:
            added = sum(cost(r, placed | {k}) - cost(r, placed) for r in remaining if r != k)
            close = sum(cost(r, placed | {k}, passes) - cost(r, placed, passes)
                        for r in remaining if r != k)  # fmt: skip
            return added, cost(k, placed), close, cost(k, placed, passes), remaining.index(k)

        choice = min(remaining, key=key)
        order.append(choice)
        placed.add(choice)
        remaining.remove(choice)
    return order
