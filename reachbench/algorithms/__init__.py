"""Built-in algorithms. Each registers through the `reachbench.algorithms` entry points."""
