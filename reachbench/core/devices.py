"""Where an algorithm's networks run: the `device` param (cpu | cuda | auto) and its resolution.

`cpu` is the default and is invisible in a config's dump, so every run id from before the
param existed is unchanged; `cuda` and `auto` appear in the dump and so make a different
run (GPU floating point differs from the CPU's). `auto` is stored as written and resolved
where the run executes (a Ray worker may have a GPU that the driver lacks).

torch is imported only inside the functions: the CLI and the config layer load without it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, Literal, get_args

from pydantic import Field

from reachbench.core.algorithm import AlgorithmConfig
from reachbench.core.errors import ReachbenchError

if TYPE_CHECKING:
    import torch

Device = Literal["cpu", "cuda", "auto"]
DEVICES: tuple[str, ...] = get_args(Device)
#: The value that is left out of a config's dump (run ids from before `device` existed).
DEFAULT_DEVICE: Device = "cpu"


def unavailable(key: str) -> ReachbenchError:
    return ReachbenchError(f"{key}: 'cuda' asked for but torch.cuda.is_available() is False (allowed: {', '.join(DEVICES)})")


def check_device(device: str, key: str = "params.device") -> None:
    """Raise a `ReachbenchError` naming `key` unless `device` is allowed and usable here."""
    if device not in DEVICES:
        raise ReachbenchError(f"{key}: unknown device {device!r} (allowed: {', '.join(DEVICES)})")
    if device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise unavailable(key)


def resolve(device: str, key: str = "params.device") -> torch.device:
    """The torch device for `device`: `auto` is cuda where available, else cpu."""
    import torch

    check_device(device, key)
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


class DeviceConfig(AlgorithmConfig):
    """The `device` field of every algorithm config that owns a network (mixed in once)."""

    # A cpu config dumps exactly as before `device` existed; cuda/auto are part of the run.
    added_fields: ClassVar[tuple[str, ...]] = ("device",)

    device: Device = Field(
        default=DEFAULT_DEVICE,
        description="where the networks, models and planners run: cpu, cuda, or auto (cuda if available); cpu keeps the run ids of before",
    )
