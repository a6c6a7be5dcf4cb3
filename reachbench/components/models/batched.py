"""Several MLPs of one shape evaluated as one: each layer is a single batched matmul.

TD3's twin critics (and any ensemble) run in one call per layer instead of one per member,
which on a CPU thread saves the per-call overhead that dominates small networks. Built from
ordinary `nn.Sequential` members, it starts from exactly their weights, so a learner that
switches to it keeps its initialisation (and its seeds' draws) unchanged.
"""

from __future__ import annotations

import torch
from torch import nn


class BatchedMLP(nn.Module):
    """M stacked MLPs: input (M, B, in) or (B, in) shared by all, output (M, B, out).

    :param members: `nn.Sequential`s of alternating `nn.Linear` and one activation type,
        all of the same layer sizes
    """

    def __init__(self, members: list[nn.Sequential]) -> None:
        super().__init__()
        linears = [[layer for layer in member if isinstance(layer, nn.Linear)] for member in members]
        activations = {type(layer) for member in members for layer in member if not isinstance(layer, nn.Linear)}
        if len(activations) > 1:
            raise ValueError(f"members mix activations {sorted(a.__name__ for a in activations)}")
        shapes = {tuple(tuple(layer.weight.shape) for layer in member) for member in linears}
        if len(shapes) != 1:
            raise ValueError(f"members have different layer shapes {sorted(shapes)}")
        self.activation = activations.pop()() if activations else nn.Identity()
        # Weights stored (M, in, out), so a layer is baddbmm(bias, x, W).
        self.weights = nn.ParameterList(
            nn.Parameter(torch.stack([member[i].weight.detach().T for member in linears]).contiguous())
            for i in range(len(linears[0]))
        )
        self.biases = nn.ParameterList(
            nn.Parameter(torch.stack([member[i].bias.detach() for member in linears]).unsqueeze(1).contiguous())
            for i in range(len(linears[0]))
        )
        self.members = len(members)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() == 2:
            x = x.expand(self.members, *x.shape)
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases)):
            x = torch.baddbmm(bias, x, weight)
            if i < last:
                x = self.activation(x)
        return x

    def member(self, index: int, x: torch.Tensor) -> torch.Tensor:
        """Member `index` alone on a (B, in) input: (B, out)."""
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases)):
            x = torch.addmm(bias[index], x, weight[index])
            if i < last:
                x = self.activation(x)
        return x
