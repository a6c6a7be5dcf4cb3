"""reachbench's engine: env specs, run protocol, run logs, registry and CLI."""
