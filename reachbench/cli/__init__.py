"""The `reachbench` command: the top layer, one module per group of subcommands."""
