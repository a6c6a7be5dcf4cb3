"""Figure and claim declarations, written next to their suite (`figures:` and `claims:`).

They are validated against the suite's expanded runs when loaded: a curve or a claim
whose selection matches no run is an error naming the file and the key path.
"""

from __future__ import annotations

import re
from typing import Any, Literal, get_args

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictInt,
    StrictStr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from reachbench.core.errors import ReachbenchError
from reachbench.core.suite import SELECTABLE, Suite, SuiteRun, matches
from reachbench.core.validation import validate
from reachbench.reports.metrics import MetricSpec, higher_is_better

# A value, or `{any: [values]}` for one of several.
Selection = dict[str, str | int | float | bool | list[Any] | dict[str, list[Any]]]


class CurveSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    label: str
    select: Selection = Field(min_length=1)
    actor: str | None = Field(default=None, description="episode curves: only this actor's episodes")


class PanelSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    title: str = ""
    curves: list[CurveSpec] = Field(min_length=1)


CurveY = Literal["return", "success", "eval_success", "eval_return", "eval_reached"]
SWEEP_PREFIX = "params."


class FigureSpec(BaseModel):
    """A curve figure (`x: episodes|steps`, `y` a curve quantity) or a sweep figure
    (`x: params.<name>`, `y` a per-run metric: the mean over seeds at each value of the param)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    title: str
    caption: str = ""
    x: str = Field(
        default="episodes",
        pattern=r"^(episodes|steps|params\.[A-Za-z0-9_]+)$",
        description="training episodes (as the paper), real env steps, or params.<name>: a sweep figure",
    )
    y: CurveY | MetricSpec = Field(
        default="return",
        description=(
            "curve figures: return | success (training episodes) | eval_success | eval_return | eval_reached "
            "(evaluation reachability, section 4.3.4); sweep figures: a per-run metric, by name or as a dict"
        ),
    )
    xscale: Literal["linear", "log"] = "linear"
    smooth: int = Field(default=1, ge=1, description="moving-average window over episodes")
    panels: list[PanelSpec] = Field(min_length=1)

    @field_validator("y", mode="before")
    @classmethod
    def _y_by_kind(cls, value: Any, info: ValidationInfo) -> Any:
        """A sweep figure names its metric by name or dict; a curve figure names a curve quantity."""
        sweep = str(info.data.get("x", "")).startswith(SWEEP_PREFIX)
        if sweep:
            raw = {"name": value} if isinstance(value, str) else value
            # Validated here, so an error names the metric's key rather than every union member.
            try:
                return MetricSpec.model_validate(raw)
            except ValidationError as error:
                problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'metric'}: {e['msg']}" for e in error.errors())
                raise ValueError(f"a sweep figure's y is a per-run metric ({problems})") from None
        if value not in get_args(CurveY):
            raise ValueError(
                f"{value!r} is not a curve quantity (allowed: {', '.join(get_args(CurveY))}; "
                "a per-run metric needs a sweep figure, x: params.<name>)"
            )
        return value

    @model_validator(mode="after")
    def _y_fits_x(self) -> FigureSpec:
        if self.sweep_param is None and isinstance(self.y, MetricSpec):
            raise ValueError(
                "y: a metric belongs to a sweep figure (x: params.<name>); curve figures take return, success, eval_success, eval_return or eval_reached"
            )
        if self.sweep_param is not None:
            if not isinstance(self.y, MetricSpec):
                raise ValueError("y: a sweep figure's y is a per-run metric")
            if not self.y.per_run:
                raise ValueError(f"y: {self.y.name} is not a metric of one run")
        return self

    @property
    def sweep_param(self) -> str | None:
        """The swept param's name for a sweep figure, else None."""
        return self.x[len(SWEEP_PREFIX) :] if self.x.startswith(SWEEP_PREFIX) else None

    @property
    def metric(self) -> MetricSpec:
        assert isinstance(self.y, MetricSpec), "only sweep figures have a metric"
        return self.y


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
    relation: Literal["better", "not_worse", "ratio"] = Field(
        default="better",
        description=(
            "better: the oriented mean difference (larger is better) above the margin; not_worse: "
            "above -margin (non-inferiority); ratio: mean(better) at most `max_ratio` x mean(worse) "
            "(lower-is-better metrics: 'much faster' is max_ratio 0.667) or at least `min_ratio` x it "
            "(higher-is-better metrics), tested as the difference r x worse - better. Each is a "
            "one-sided exact test, paired by seed when both sides have the same seeds"
        ),
    )
    margin: float = Field(default=0.0, ge=0, description="better / not_worse: in the metric's units, scaled by margin_scale")
    margin_scale: Literal["absolute", "horizon", "worse_mean"] = Field(
        default="absolute",
        description=(
            "absolute: margin in the metric's units; horizon: margin x the runs' episode length (a sparse "
            "return ranges from -horizon to 0, so margin is a fraction of that whole range); worse_mean: "
            "margin x |mean of the worse side| (a relative margin: FetchReach returns are best at 0, so for a "
            "dense return, which has no fixed floor, it is a fraction of the reference's distance from the best)"
        ),
    )
    max_ratio: float | None = Field(default=None, gt=0, description="ratio: mean(better) <= max_ratio x mean(worse)")
    min_ratio: float | None = Field(default=None, gt=0, description="ratio: mean(better) >= min_ratio x mean(worse)")
    select: Selection | None = None
    at_least: float | None = None
    at_most: float | None = None
    primary: bool = Field(
        default=False,
        description=(
            "the claim's pre-registered primary endpoint: only primary checks decide the verdict (several "
            "primary checks are one endpoint, all must hold: an intersection-union test); the others are "
            "secondary evidence, printed. A claim that flags none has all its checks primary"
        ),
    )

    _metric = field_validator("metric", "worse_metric", mode="before")(classmethod(lambda cls, v: _metric_from_name(v)))

    @model_validator(mode="after")
    def _one_form(self) -> CheckSpec:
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
        if threshold and (self.relation != "better" or self.margin or self.margin_scale != "absolute"):
            raise ValueError("relation, margin and margin_scale belong to a comparison")
        ratios = (self.max_ratio, self.min_ratio)
        if self.relation != "ratio" and ratios != (None, None):
            raise ValueError("max_ratio and min_ratio need relation: ratio")
        if self.relation == "ratio":
            self._check_ratio()
        return self

    def _check_ratio(self) -> None:
        if (self.max_ratio is None) == (self.min_ratio is None):
            raise ValueError("relation ratio needs exactly one of max_ratio, min_ratio")
        if self.margin or self.margin_scale != "absolute":
            raise ValueError("relation ratio takes max_ratio or min_ratio, not margin")
        lower_is_better = not higher_is_better(self.metric)
        if lower_is_better and self.max_ratio is None:
            raise ValueError(f"{self.metric.name} is lower-is-better: its ratio bound is max_ratio")
        if not lower_is_better and self.min_ratio is None:
            raise ValueError(f"{self.metric.name} is higher-is-better: its ratio bound is min_ratio")

    def selections(self) -> dict[str, Selection]:
        pairs = {"better": self.better, "worse": self.worse, "select": self.select}
        return {key: value for key, value in pairs.items() if value is not None}


PAPER_CLAIM_ID = re.compile(r"^C(\d+)(.*)$")
#: A claim of the paper's own results: `C<number>` with no suffix (CLAIMS.md); a suffixed id
#: (C11b, C13s) is one of the project's readings of it.
PAPER_RESULT_ID = re.compile(r"^C\d+$")

Family = Literal["paper", "proposals", "project", "extension"]
#: The families in the order reports print them, with their headings. Holm's correction
#: runs within each family, never across.
FAMILIES: dict[str, str] = {
    "paper": "The paper's results",
    "proposals": "The paper's proposals (Alg. 3, never run in the paper)",
    "project": "The project's own claims (beyond the paper)",
    "extension": "The extending suite's claims (its own rows against the extended suite's)",
}


class ClaimSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str
    section: str
    text: str
    figure: str | None = Field(default=None, description="id of the figure the claim is about")
    checks: list[CheckSpec] = Field(min_length=1, description="all must hold")
    setup_differences: list[str] = Field(
        default_factory=list,
        description="what differs from the paper's setup and could change this claim's outcome; "
        "a verdict that is not `holds` names them (reachbench.reports.diagnosis)",
    )
    caveats: list[str] = Field(
        default_factory=list,
        description="what the checks cannot tell apart, whatever the verdict (e.g. a comparison the "
        "paper's own setup tilts); the report prints them beside the claim",
    )
    family: Family | None = Field(
        default=None,
        description=(
            "the multiplicity family (Holm's correction runs within it): paper (the paper's results), "
            "proposals (what the paper proposed and never ran), project (the project's own claims and "
            "readings), extension (the claims of a suite that extends another, and only those: "
            "reachbench.core.suite_extends). Default: paper for an id C<number>, project for any other"
        ),
    )
    rationale: str = Field(
        default="",
        description="why the primary endpoint is the most faithful reading of the paper's sentence and figure",
    )

    @property
    def family_name(self) -> Family:
        if self.family is not None:
            return self.family
        return "paper" if PAPER_RESULT_ID.match(self.id) else "project"

    @property
    def is_paper(self) -> bool:
        """Whether the claim is one of the paper's (its results or its proposals) and not one of
        the project's own (baselines, the PyBullet port, variants beyond the paper, readings)."""
        return self.family_name in ("paper", "proposals")

    def primary_checks(self) -> list[int]:
        """Indices of the checks that decide the verdict."""
        flagged = [k for k, check in enumerate(self.checks) if check.primary]
        return flagged or list(range(len(self.checks)))


class Declarations(BaseModel):
    model_config = ConfigDict(frozen=True)

    figures: list[FigureSpec]
    claims: list[ClaimSpec]


def _require_match(suite: Suite, selection: Selection, where: str) -> None:
    """`where`: the file and key of the selection."""
    # A profile's `exclude` may drop a selection's runs; the selection is still no typo.
    selectors = [run.selectors() for run in suite.runs + suite.excluded]
    if not any(matches(s, selection) for s in selectors):
        unknown = [key for key in selection if not any(key in s for s in selectors)]
        hint = f"; unknown key(s) {', '.join(unknown)} (selectable: {SELECTABLE})" if unknown else ""
        raise ReachbenchError(f"{where}: selection {dict(selection)} matches no run of the suite{hint}")


def _selected(suite: Suite, selection: Selection) -> list[SuiteRun]:
    return [run for run in suite.runs + suite.excluded if matches(run.selectors(), selection)]


def _require_axis(suite: Suite, selection: Selection, param: str, where: str) -> None:
    """A sweep's selection must take its runs at two or more values of `params.<param>`."""
    runs = _selected(suite, selection)
    raw = [run.config.params[param] for run in runs if param in run.config.params]
    values = {repr(v) for v in raw}
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in raw):
        raise ReachbenchError(
            f"{where}: 'params.{param}' takes non-numeric values ({', '.join(sorted(values))}) "
            f"in the runs selected by {dict(selection)}; a sweep's param must be a number"
        )
    if len(values) < 2 or any(param not in run.config.params for run in runs):
        found = f"values found: {', '.join(sorted(values))}" if values else "no run has that param"
        raise ReachbenchError(
            f"{where}: 'params.{param}' is not an axis of the runs selected by {dict(selection)} "
            f"({found}); a sweep needs its selection to match runs at two or more values of it"
        )


def _check_sweeps(suite: Suite, check: CheckSpec, where: str) -> None:
    for side, metric in (("better", check.metric), ("worse", check.worse_metric or check.metric), ("select", check.metric)):
        selection = check.selections().get(side)
        if selection is not None and metric.param is not None:
            _require_axis(suite, selection, metric.param, f"{where}.metric.param")
    if check.margin_scale == "horizon":
        horizons = {run.config.env.horizon for s in check.selections().values() for run in _selected(suite, s)}
        if len(horizons) > 1:
            raise ReachbenchError(
                f"{where}.margin_scale: horizon needs one episode length on both sides "
                f"(found {', '.join(map(str, sorted(horizons)))})"
            )


class FigureExtension(BaseModel):
    """An extending suite's curves in a panel of an extended suite's figure."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    extend: str = Field(description="the id of the extended suite's figure")
    panel: StrictInt | StrictStr | None = Field(
        default=None, description="the panel's title or its index from 0 (may be left out when the figure has one panel)"
    )
    curves: list[CurveSpec] = Field(min_length=1)


def _panel_index(figure: FigureSpec, panel: int | str | None, where: str) -> int:
    titles = [p.title for p in figure.panels]
    listed = ", ".join(f"{i}: {t!r}" for i, t in enumerate(titles))
    if panel is None:
        if len(titles) == 1:
            return 0
        raise ReachbenchError(
            f"{where}.panel: figure '{figure.id}' has {len(titles)} panels; name one by title or index ({listed})"
        )
    if isinstance(panel, int):
        if 0 <= panel < len(titles):
            return panel
        raise ReachbenchError(f"{where}.panel: figure '{figure.id}' has no panel {panel} (its panels: {listed})")
    found = [i for i, title in enumerate(titles) if title == panel]
    if len(found) != 1:
        problem = "no panel titled" if not found else "several panels titled"
        raise ReachbenchError(
            f"{where}.panel: figure '{figure.id}' has {problem} {panel!r} (its panels: {listed}); name it by index"
        )
    return found[0]


def _extended_figure(figure: FigureSpec, extension: FigureExtension, where: str) -> FigureSpec:
    """`figure` with the extension's curves after the chosen panel's own."""
    index = _panel_index(figure, extension.panel, where)
    panel = figure.panels[index]
    taken = {curve.label for curve in panel.curves}
    for c, curve in enumerate(extension.curves):
        if curve.label in taken:
            raise ReachbenchError(f"{where}.curves[{c}].label: the panel already has a curve {curve.label!r}")
        taken.add(curve.label)
    panels = list(figure.panels)
    panels[index] = panel.model_copy(update={"curves": [*panel.curves, *extension.curves]})
    return figure.model_copy(update={"panels": panels})


def _check_curves(suite: Suite, figure: FigureSpec, curves: list[tuple[CurveSpec, str, str]]) -> None:
    """`curves`: each curve, where it is written, and where to say a sweep's x does not fit it."""
    for curve, where, axis_where in curves:
        _require_match(suite, curve.select, f"{where}.select")
        if figure.sweep_param is not None:
            _require_axis(suite, curve.select, figure.sweep_param, axis_where)


def _check_claim(suite: Suite, claim: ClaimSpec, figure_ids: list[str], where: str) -> None:
    if claim.figure is not None and claim.figure not in figure_ids:
        raise ReachbenchError(f"{where}.figure: no figure '{claim.figure}' (declared: {', '.join(figure_ids) or 'none'})")
    for k, check in enumerate(claim.checks):
        for key, selection in check.selections().items():
            _require_match(suite, selection, f"{where}.checks[{k}].{key}")
        _check_sweeps(suite, check, f"{where}.checks[{k}]")


def _check_new_rows_stay_out(suite: Suite, base: Suite, inherited: Declarations) -> None:
    """An extended suite's curves and claims read its runs alone, in the extending suite too."""
    own = {run.run_id for run in base.runs + base.excluded}
    selections = [
        (curve.select, f"figure '{figure.id}', curve {curve.label!r}")
        for figure in inherited.figures
        for panel in figure.panels
        for curve in panel.curves
    ] + [
        (selection, f"claim {claim.id}, checks[{k}].{side}")
        for claim in inherited.claims
        for k, check in enumerate(claim.checks)
        for side, selection in check.selections().items()
    ]
    for selection, what in selections:
        joining = sorted({run.label for run in _selected(suite, selection) if run.run_id not in own})
        if joining:
            raise ReachbenchError(
                f"{suite.path}: the new row(s) {', '.join(joining)} would join the selection {dict(selection)} of "
                f"{base.path}'s {what}; an extending suite's rows must leave the extended suite's figures and claims "
                f"as they are (make the rows differ from that selection: another algorithm, params or env)"
            )


def _add_unique(kind: str, name: str, where: str, seen: dict[tuple[str, str], str]) -> None:
    first = seen.setdefault((kind, name), where)
    if first != where:
        raise ReachbenchError(f"{where}: {kind} id {name!r} is also declared at {first}; ids must differ")


def load_declarations(suite: Suite) -> Declarations:
    """Validate the suite's `figures:` and `claims:` and check every selection matches runs;
    an extending suite's come after the extended suites' (its curves inside their figures)."""
    figures: list[FigureSpec] = []
    claims: list[ClaimSpec] = []
    seen: dict[tuple[str, str], str] = {}
    for base in suite.extends:
        inherited = load_declarations(base)
        _check_new_rows_stay_out(suite, base, inherited)
        for figure in inherited.figures:
            _add_unique("figure", figure.id, f"{base.path}: figure {figure.id!r}", seen)
        for claim in inherited.claims:
            _add_unique("claim", claim.id, f"{base.path}: claim {claim.id!r}", seen)
        figures += inherited.figures
        claims += inherited.claims
    for i, raw in enumerate(suite.file.figures):
        where = f"{suite.path}: figures[{i}]"
        if "extend" in raw:
            extension = validate(FigureExtension, raw, where)
            index = next((n for n, f in enumerate(figures) if f.id == extension.extend), None)
            if index is None or not suite.extends:
                declared = ", ".join(f.id for f in figures) if suite.extends else "none: this suite extends no suite"
                raise ReachbenchError(f"{where}.extend: no extended figure '{extension.extend}' (declared: {declared})")
            figures[index] = _extended_figure(figures[index], extension, where)
            _check_curves(
                suite,
                figures[index],
                [
                    (c, f"{where}.curves[{k}]", f"{where}.curves[{k}] (figure '{extension.extend}' is a sweep over its x)")
                    for k, c in enumerate(extension.curves)
                ],
            )
            continue
        figure = validate(FigureSpec, raw, where)
        _add_unique("figure", figure.id, where, seen)
        _check_curves(
            suite,
            figure,
            [
                (curve, f"{where}.panels[{p}].curves[{c}]", f"{where}.x (panels[{p}].curves[{c}])")
                for p, panel in enumerate(figure.panels)
                for c, curve in enumerate(panel.curves)
            ],
        )
        figures.append(figure)
    figure_ids = [f.id for f in figures]
    for i, raw in enumerate(suite.file.claims):
        where = f"{suite.path}: claims[{i}]"
        claim = validate(ClaimSpec, raw, where)
        if claim.family == "extension" and not suite.extends:
            raise ReachbenchError(
                f"{where}.family: 'extension' is the family of an extending suite's claims, and this suite extends none"
            )
        _add_unique("claim", claim.id, where, seen)
        _check_claim(suite, claim, figure_ids, where)
        claims.append(claim)
    return Declarations(figures=figures, claims=claims)
