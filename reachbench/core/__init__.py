"""The foundation: errors, the algorithm contract and base class, run configs and their ids,
the run protocol, input validation, the algorithm registry and suite files.

Imports only `reachbench.envs` below it.
"""
