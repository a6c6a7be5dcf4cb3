"""Verdicts and intervals do not depend on which suites a report renders with them."""

import hashlib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from harness.reports import render

from harness.reports.report import build_sections
from harness.reports.synthetic import episode, evaluation, write_log
from harness.store import ResultStore
from harness.suite import Suite, load_suite

PAPER = Path(__file__).resolve().parent.parent / "suites" / "paper"


def _noise(run_id: str) -> np.random.Generator:
    return np.random.default_rng(int(hashlib.sha256(run_id.encode()).hexdigest()[:8], 16))


def write_synthetic_suite(suite: Suite, store: ResultStore) -> None:
    """Every run of `suite` gets a short, noisy log: success rising at a run-specific rate."""
    for run in suite.runs:
        if store.status(run.run_id) == "done":
            continue
        rng = _noise(run.run_id)
        rate = rng.uniform(0.2, 1.0)
        successes = np.clip(rate * np.linspace(0, 1, 5) + rng.normal(0, 0.05, 5), 0, 1)
        evaluations = [evaluation(200 * i, 4 * i, float(s), mean_return=-40 * (1 - s), reached=min(1.0, s + 0.1))
                       for i, s in enumerate(successes)]
        episodes = [episode(i, "td3" if i % 2 else "mpc", -50 + 40 * rate * i / 16 + rng.normal(0, 2), bool(rng.random() < rate))
                    for i in range(16)]
        write_log(store.root, run.config, episodes, evaluations)


def _claims(sections, suite_name):
    section = next(s for s in sections if s.suite.name == suite_name)
    results = [c for f in section.figures for c in f.claims] + section.other_claims
    return {c.claim.id: [(k.verdict, k.reason, k.probability_of_improvement, k.difference, k.mean, k.ratio) for k in c.checks]
            for c in results}


def _skip_image_files(monkeypatch):
    """Numbers are drawn before a figure is saved; writing PNG and PDF is most of a report's
    time and has no bearing on them, so these tests do not write the files."""

    def save(fig, out_dir, name, formats=("png", "pdf")):
        plt.close(fig)
        return [out_dir / f"{name}.{suffix}" for suffix in formats]

    monkeypatch.setattr(render, "_save", save)


def test_fig6_verdicts_are_the_same_alone_and_in_the_full_report(tmp_path, monkeypatch):
    _skip_image_files(monkeypatch)
    suites = [load_suite(path) for path in sorted(PAPER.glob("*.yaml"))]
    store = ResultStore(tmp_path / "results")
    for suite in suites:
        write_synthetic_suite(suite, store)
    fig6 = next(s for s in suites if s.name == "fig6")
    alone = _claims(build_sections([fig6], store, tmp_path / "alone"), "fig6")
    # The others first and in reverse: with one shared generator they would shift fig6's draws.
    others = [s for s in suites if s.name != "fig6"][::-1]
    together = _claims(build_sections(others + [fig6], store, tmp_path / "all"), "fig6")
    assert alone == together
    # The comparison is not vacuous: fig6's checks have intervals from several seeds.
    intervals = [check[2] for checks in alone.values() for check in checks if check[2] is not None]
    assert len(intervals) >= 4 and any(i.low < i.high for i in intervals)
