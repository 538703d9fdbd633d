"""The simulation layer: the MuJoCo scene, the spawning of parts and ``GPATAssembly-v0``.

Above the data layer and :mod:`robots`; below the evaluation and the command line.
"""
