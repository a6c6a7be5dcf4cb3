"""Verdicts do not depend on which suites a report renders with them, except through Holm's
correction within their family, nor on any random generator."""

import hashlib
from collections import defaultdict
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from reachbench.core.suite import Suite, load_suite
from reachbench.reports import plots
from reachbench.reports import report as report_module
from reachbench.reports.claims import ALPHA
from reachbench.reports.inference import holm
from reachbench.reports.report import build_sections
from reachbench.reports.sections import all_claims
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import episode, evaluation, write_log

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
        evaluations = [
            evaluation(200 * i, 4 * i, float(s), mean_return=-40 * (1 - s), reached=min(1.0, s + 0.1))
            for i, s in enumerate(successes)
        ]
        episodes = [
            episode(i, "td3" if i % 2 else "mpc", -50 + 40 * rate * i / 16 + rng.normal(0, 2), bool(rng.random() < rate))
            for i in range(16)
        ]
        write_log(store.root, run.config, episodes, evaluations)


def _unadjusted(sections, suite_name):
    """Per claim of the suite: its own p-values and every check's result, as numbers and text
    (compare their reprs: exact for floats, and NaN equal to NaN)."""
    section = next(s for s in sections if s.suite.name == suite_name)
    results = [c for f in section.figures for c in f.claims] + section.other_claims
    return {
        c.claim.id: (
            c.p_holds,
            c.p_fails,
            c.missing_runs,
            [
                (k.verdict, k.reason, k.p_holds, k.p_fails, k.effect, k.spread, k.estimate, k.differences.tolist())
                for k in c.checks
            ],
        )
        for c in results
    }


def _adjusted(sections, suite_name):
    section = next(s for s in sections if s.suite.name == suite_name)
    results = [c for f in section.figures for c in f.claims] + section.other_claims
    return {c.claim.id: (c.verdict, c.adjusted_p_holds, c.adjusted_p_fails, c.family_size) for c in results}


def _assert_holm_within_families(sections):
    """Each claim's adjusted p-values are Holm's over the rendered claims of its family, and its
    verdict follows from them: what the family adds is all that differs."""
    families = defaultdict(list)
    for result in all_claims(sections):
        families[result.claim.family_name].append(result)
    for members in families.values():
        holds = holm({c.claim.id: c.p_holds for c in members})
        fails = holm({c.claim.id: c.p_fails for c in members})
        for c in members:
            assert (c.adjusted_p_holds, c.adjusted_p_fails, c.family_size) == (holds[c.claim.id], fails[c.claim.id], len(members))
            expected = (
                "fails"
                if fails[c.claim.id] <= ALPHA
                else "holds"
                if holds[c.claim.id] <= ALPHA and not c.missing_runs
                else "inconclusive"
            )
            assert c.verdict == expected


def _skip_image_files(monkeypatch):
    """Numbers are drawn before a figure is saved; writing PNG and PDF is most of a report's
    time and has no bearing on them, so these tests do not write the files."""

    def save(fig, out_dir, name, formats=("png", "pdf")):
        plt.close(fig)
        return [out_dir / f"{name}.{suffix}" for suffix in formats]

    monkeypatch.setattr(plots, "_save", save)


@pytest.mark.slow
def test_fig6_verdicts_are_the_same_alone_and_in_the_full_report(tmp_path, monkeypatch):
    _skip_image_files(monkeypatch)
    suites = [load_suite(path) for path in sorted(PAPER.glob("*.yaml"))]
    store = ResultStore(tmp_path / "results")
    for suite in suites:
        write_synthetic_suite(suite, store)
    fig6 = next(s for s in suites if s.name == "fig6")
    alone_sections = build_sections([fig6], store, tmp_path / "alone")
    # The others first and in reverse: the order of rendering must not matter either.
    others = [s for s in suites if s.name != "fig6"][::-1]
    together_sections = build_sections(others + [fig6], store, tmp_path / "all")
    alone, together = _unadjusted(alone_sections, "fig6"), _unadjusted(together_sections, "fig6")
    assert repr(alone) == repr(together)
    # The adjusted verdicts differ only through the family: Holm over fig6's own claims of the
    # family alone (C10, C11 in the paper's; C11b in the project's), over every suite's together.
    _assert_holm_within_families(alone_sections)
    _assert_holm_within_families(together_sections)
    sizes_alone = {claim: size for claim, (_, _, _, size) in _adjusted(alone_sections, "fig6").items()}
    sizes_together = {claim: size for claim, (_, _, _, size) in _adjusted(together_sections, "fig6").items()}
    assert sizes_alone == {"C10": 2, "C11": 2, "C11b": 1}
    assert all(sizes_together[claim] > sizes_alone[claim] for claim in sizes_alone)
    # The comparison is not vacuous: fig6's checks have p-values and intervals from several seeds.
    checks = [check for _, _, _, checks in alone.values() for check in checks]
    assert sum(not np.isnan(check[2]) for check in checks) >= 4
    assert any(check[6] is not None and check[6].low < check[6].high for check in checks)


@pytest.mark.slow
def test_verdicts_draw_nothing_at_random(tmp_path, monkeypatch):
    # The figures' bootstrap generators and numpy's global generator seeded otherwise: the
    # claims come out the same, adjusted and not (their curves and tables may differ).
    _skip_image_files(monkeypatch)
    fig6 = load_suite(PAPER / "fig6.yaml")
    store = ResultStore(tmp_path / "results")
    write_synthetic_suite(fig6, store)
    first = build_sections([fig6], store, tmp_path / "first")
    monkeypatch.setattr(report_module, "figure_rng", lambda figure, purpose: np.random.default_rng(12345))
    np.random.seed(7)
    second = build_sections([fig6], store, tmp_path / "second")
    assert repr(_unadjusted(first, "fig6")) == repr(_unadjusted(second, "fig6"))
    assert repr(_adjusted(first, "fig6")) == repr(_adjusted(second, "fig6"))
