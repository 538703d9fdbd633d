"""Procedural part-segmented shapes: primitives, parts, and one generator per category."""
