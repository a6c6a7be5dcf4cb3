"""One tie-break rule for every sampling planner: with a sparse cost, when no sampled
sequence reaches the goal every primary cost ties, and the choice among the tied sequences
is arbitrary (random shooting executes whichever comes first; MPPI's weights go uniform and
the nominal sequence averages to about zero, so a zero prior stalls).

`tie_break="distance"` lets the summed predicted distance to the goal decide *only among
the sequences whose primary cost equals the minimum*; everything else is left as it was:

- random shooting takes the lexicographic minimum of (primary cost, distance);
- MPPI keeps its weights exp(-(S - min S) / lambda) and only redistributes the tied
  sequences' share among themselves, in proportion to exp(-d / lambda), where d is their
  distance rescaled to [0, 1] over the tied set (0 for the nearest). Every other ratio of
  weights is what it was, so the distance decides nothing else; as lambda -> 0 the update
  tends to the sequence random shooting picks, so both planners apply one rule. The
  rescaling makes it independent of the distance's units and of the horizon.

With `"none"` the planners compute exactly what they computed before the option existed.
Ties are exact equality: sparse costs are sums of 0/1 steps, exact in float32, and
continuous (dense or shaped) costs practically never tie, so there the rule changes nothing.
"""

from __future__ import annotations

from typing import Literal, get_args

import torch

TieBreak = Literal["none", "distance"]
TIE_BREAKS: tuple[str, ...] = get_args(TieBreak)


def check_tie_break(tie_break: str) -> None:
    if tie_break not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {', '.join(TIE_BREAKS)} (got {tie_break!r})")


def _at_minimum(costs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    minimum = costs.min(dim=1, keepdim=True).values
    return minimum, costs == minimum


def lexicographic_argmin(costs: torch.Tensor, distances: torch.Tensor) -> torch.Tensor:
    """Per row of (B, N): the index of the smallest distance among the smallest costs."""
    _, tied = _at_minimum(costs)
    return torch.where(tied, distances, torch.inf).argmin(dim=1)


def tie_broken_weights(costs: torch.Tensor, distances: torch.Tensor, temperature: float) -> torch.Tensor:
    """MPPI weights (B, N) summing to 1 per row, with the distance deciding among the
    sequences at the minimum primary cost (see the module docstring)."""
    minimum, tied = _at_minimum(costs)
    nearest = torch.where(tied, distances, torch.inf).min(dim=1, keepdim=True).values
    farthest = torch.where(tied, distances, -torch.inf).max(dim=1, keepdim=True).values
    # One tied sequence: span 0, its rescaled distance 0, its weight the same as without ties.
    span = (farthest - nearest).clamp_min(torch.finfo(distances.dtype).tiny)
    within = torch.where(tied, -(distances - nearest) / span / temperature, -torch.inf)
    # log(share of the tied group among themselves) + log(the group's size): the group's
    # total weight is unchanged, as if each tied sequence kept its exp(0).
    tied_logits = torch.log_softmax(within, dim=1) + torch.log(tied.sum(dim=1, keepdim=True).to(costs.dtype))
    logits = torch.where(tied, tied_logits, -(costs - minimum) / temperature)
    return torch.softmax(logits, dim=1)
