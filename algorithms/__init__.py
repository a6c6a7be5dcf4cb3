"""The old name of `reachbench.algorithms` and the reusable components, kept for one release
(see `reachbench.legacy_names`)."""

from reachbench.legacy_names import alias_old_package

alias_old_package(__name__)
