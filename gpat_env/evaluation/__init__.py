"""The evaluation layer: planning and executed benchmarks, rollouts and their results.

Above the planners and the simulation; only the command line is above it.
"""
