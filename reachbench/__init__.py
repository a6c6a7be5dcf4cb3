"""reachbench's engine: env specs, run protocol, run logs, registry and CLI.

Importing it registers every env variant under gymnasium's `reachbench/` namespace (see
`reachbench.envs.gym_ids`), so `gym.make("reachbench/FetchReach-v0")` works after
`import reachbench`, as tools that take a `--gym-packages` list expect.
"""

from reachbench.envs.gym_ids import register_all as _register_gym_ids

_register_gym_ids()
