"""Provenance names the CPU and its kernel dispatch: a seeded run repeats bit for bit only there."""

from __future__ import annotations

import pytest
import torch

from reachbench.core.provenance import KERNEL_DISPATCH_VARIABLES, cpu, provenance


def test_provenance_names_the_cpu_and_the_instruction_set_torch_uses() -> None:
    record = provenance()["cpu"]
    assert isinstance(record, dict)
    assert record["model"] and record["model"] != "unknown"
    assert record["torch_capability"] == str(torch.backends.cpu.get_cpu_capability())


def test_only_the_dispatch_variables_that_are_set_are_recorded(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in KERNEL_DISPATCH_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    assert cpu()["dispatch_variables"] == {}
    monkeypatch.setenv("MKL_ENABLE_INSTRUCTIONS", "AVX2")
    monkeypatch.setenv("UNRELATED_VARIABLE", "1")
    assert cpu()["dispatch_variables"] == {"MKL_ENABLE_INSTRUCTIONS": "AVX2"}
