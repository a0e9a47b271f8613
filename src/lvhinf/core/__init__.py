"""Pure numerics on ndarrays: SI units, no I/O, no stateful classes.

Modules here import only the standard library, NumPy, SciPy and the two
dependency-free base modules :mod:`lvhinf.errors` and :mod:`lvhinf._validate`
(a test enforces it).
"""
