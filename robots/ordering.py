"""Assembly order: which part to place first.

Bottom-up by the lowest point of each part at its goal (a part never goes under one placed
before it), ties (within ``layer`` metres) broken far-to-near from the robot base, so the arm
does not reach over parts it has just placed (:func:`assembly_order`). Then the fingers:
:func:`placing_sequence` moves a part ahead when a part placed before it would leave it no
grasp whose fingers clear the assembly (a shelf goes in before the second side panel).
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
    (N, 3) its goal position; ``robot_base`` (2,) the base's xy.
    """
    lowest_points = np.asarray(lowest_points, dtype=float)
    layers = np.floor((lowest_points - lowest_points.min(initial=0.0)) / layer)
    distance = np.linalg.norm(np.asarray(goal_positions)[:, :2] - np.asarray(robot_base), axis=1)
    return [int(k) for k in np.lexsort((-distance, layers))]


def placing_sequence(
    bottom_up: list[int], blockers: Mapping[int, list[frozenset[int]]]
) -> list[int]:
    """The order to place parts in, from the bottom-up order and what blocks each grasp.

    ``blockers[k]`` lists, for each grasp option of part ``k``, the parts (and ``TABLE``)
    its fingers would run into at the place if those were already there. A part is *open*
    while one of its options has no blocker placed yet; options the table blocks count only
    when all of a part's options are (the order cannot help those). Each step takes
    the first open part in bottom-up order whose placing leaves every other open part open;
    failing that, the first open part; failing that, the next in bottom-up order (it will use
    its best, colliding, grasp). A part without options never blocks the sequence.
    """
    usable = {  # the table does not depend on the order: options it blocks are a last resort
        k: [b for b in options if TABLE not in b] or [b - {TABLE} for b in options]
        for k, options in blockers.items()
    }
    placed: set[int] = set()

    def is_open(part: int, done: set[int]) -> bool:
        options = usable.get(part)
        return not options or any(not (blocked & done) for blocked in options)

    remaining, order = list(bottom_up), []
    while remaining:
        open_now = [k for k in remaining if is_open(k, placed)]
        choice = next(
            (k for k in open_now if all(is_open(r, placed | {k}) for r in open_now if r != k)),
            open_now[0] if open_now else remaining[0],
        )
        order.append(choice)
        placed.add(choice)
        remaining.remove(choice)
    return order
