"""The data layer: shapes, samples, scans, metrics and the geometry under them.

Nothing here imports a layer above (the planners, the robots, the simulation, the evaluation
or the command line); ``tests/test_layers.py`` walks the imports.
"""
