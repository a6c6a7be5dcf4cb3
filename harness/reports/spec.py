"""Figure and claim declarations, written next to their suite (`figures:` and `claims:`).

They are validated against the suite's expanded runs when loaded: a curve or a claim
whose selection matches no run is an error naming the file and the key path.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from harness.errors import ReachbenchError
from harness.reports.metrics import MetricSpec
from harness.suite import SELECTABLE, Suite, matches
from harness.validation import validate

Selection = dict[str, str | int | float | bool | list[Any]]


class CurveSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    label: str
    select: Selection = Field(min_length=1)
    actor: str | None = Field(default=None, description="episode curves: only this actor's episodes")


class PanelSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    title: str = ""
    curves: list[CurveSpec] = Field(min_length=1)


class FigureSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    title: str
    caption: str = ""
    x: Literal["episodes", "steps"] = Field(default="episodes", description="training episodes (as the paper) or real env steps")
    y: Literal["return", "success", "eval_success", "eval_return"] = "return"
    smooth: int = Field(default=1, ge=1, description="moving-average window over episodes")
    panels: list[PanelSpec] = Field(min_length=1)


def _metric_from_name(value: Any) -> Any:
    return {"name": value} if isinstance(value, str) else value


class CheckSpec(BaseModel):
    """Either a comparison (`better` vs `worse`) or a threshold (`select` vs `at_least`/`at_most`)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    metric: MetricSpec
    worse_metric: MetricSpec | None = Field(
        default=None, description="the metric on the `worse` side when it differs (another actor, say)"
    )
    better: Selection | None = None
    worse: Selection | None = None
    relation: Literal["better", "not_worse"] = Field(default="better", description="not_worse: within `margin`")
    margin: float = Field(default=0.0, ge=0)
    select: Selection | None = None
    at_least: float | None = None
    at_most: float | None = None

    _metric = field_validator("metric", "worse_metric", mode="before")(classmethod(lambda cls, v: _metric_from_name(v)))

    @model_validator(mode="after")
    def _one_form(self) -> "CheckSpec":
        comparison = self.better is not None or self.worse is not None
        threshold = self.select is not None or self.at_least is not None or self.at_most is not None
        if comparison == threshold:
            raise ValueError("give either better + worse (a comparison) or select + at_least/at_most (a threshold)")
        if comparison and (self.better is None or self.worse is None):
            raise ValueError("a comparison needs both better and worse")
        if threshold and self.worse_metric is not None:
            raise ValueError("worse_metric belongs to a comparison")
        if self.worse_metric is not None and self.worse_metric.name != self.metric.name:
            raise ValueError("worse_metric must be the same metric as metric (other parameters only)")
        if threshold and (self.select is None or (self.at_least is None) == (self.at_most is None)):
            raise ValueError("a threshold needs select and exactly one of at_least, at_most")
        return self

    def selections(self) -> dict[str, Selection]:
        pairs = {"better": self.better, "worse": self.worse, "select": self.select}
        return {key: value for key, value in pairs.items() if value is not None}


class ClaimSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str
    section: str
    text: str
    figure: str | None = Field(default=None, description="id of the figure the claim is about")
    checks: list[CheckSpec] = Field(min_length=1, description="all must hold")


class Declarations(BaseModel):
    model_config = ConfigDict(frozen=True)

    figures: list[FigureSpec]
    claims: list[ClaimSpec]


def _require_match(suite: Suite, selection: Selection, where: str) -> None:
    selectors = [run.selectors() for run in suite.runs]
    if not any(matches(s, selection) for s in selectors):
        unknown = [key for key in selection if not any(key in s for s in selectors)]
        hint = f"; unknown key(s) {', '.join(unknown)} (selectable: {SELECTABLE})" if unknown else ""
        raise ReachbenchError(f"{suite.path}: {where}: selection {dict(selection)} matches no run of the suite{hint}")


def load_declarations(suite: Suite) -> Declarations:
    """Validate the suite's `figures:` and `claims:` and check every selection matches runs."""
    figures = [validate(FigureSpec, raw, f"{suite.path}: figures[{i}]") for i, raw in enumerate(suite.file.figures)]
    claims = [validate(ClaimSpec, raw, f"{suite.path}: claims[{i}]") for i, raw in enumerate(suite.file.claims)]
    figure_ids = [f.id for f in figures]
    for i, figure in enumerate(figures):
        for p, panel in enumerate(figure.panels):
            for c, curve in enumerate(panel.curves):
                _require_match(suite, curve.select, f"figures[{i}].panels[{p}].curves[{c}].select")
    for i, claim in enumerate(claims):
        if claim.figure is not None and claim.figure not in figure_ids:
            raise ReachbenchError(
                f"{suite.path}: claims[{i}].figure: no figure '{claim.figure}' (declared: {', '.join(figure_ids) or 'none'})"
            )
        for k, check in enumerate(claim.checks):
            for key, selection in check.selections().items():
                _require_match(suite, selection, f"claims[{i}].checks[{k}].{key}")
    return Declarations(figures=figures, claims=claims)
