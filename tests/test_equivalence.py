import numpy as np

from gpat_env.data.equivalence import equivalence_classes, renumber


def test_same_label_and_size_within_ten_percent():
    labels = ["leg", "leg", "leg", "seat", "leg"]
    extents = np.array(
        [
            [0.4, 0.03, 0.03],
            [0.03, 0.4, 0.03],
            [0.42, 0.03, 0.031],
            [0.4, 0.03, 0.03],
            [0.5, 0.03, 0.03],
        ]
    )
    # legs 0-2 agree within 10 % (axis order does not matter); the seat has another label;
    # the last leg is 25 % longer
    np.testing.assert_array_equal(equivalence_classes(labels, extents), [0, 0, 0, 1, 2])


def test_classes_are_transitive_components():
    labels = ["bar"] * 3
    extents = np.array([[1.0, 0.1, 0.1], [1.09, 0.1, 0.1], [1.18, 0.1, 0.1]])
    np.testing.assert_array_equal(equivalence_classes(labels, extents), [0, 0, 0])


def test_renumber_by_first_appearance():
    np.testing.assert_array_equal(renumber(np.array([7, 3, 7, 1])), [0, 1, 0, 2])
