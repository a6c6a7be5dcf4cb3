"""Pictures in the report: the lowest seed of each curve, rendered from a real short oracle
run and embedded in the HTML as an animated GIF; a log without evaluation paths gets a line
saying why it has none; `--no-pictures` leaves them out."""

import base64
import html
import io
import re

import pytest
import yaml
from PIL import Image

from reachbench.cli.main import main
from reachbench.core.suite import load_suite
from reachbench.execution.single_run import execute_run
from reachbench.reports.pictures import animation_stride
from reachbench.store.results_dir import ResultStore
from reachbench.testing.synthetic_logs import evaluation, write_log

HORIZON, GOALS = 10, 2


@pytest.mark.slow
@pytest.mark.render
def test_the_report_embeds_an_animation_of_the_lowest_seed_and_says_why_others_have_none(tmp_path):
    path = tmp_path / "pictures.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "pictures",
                "seeds": [0, 1],
                "budget": {"steps": 2 * HORIZON},
                "evaluation": {"every": 0, "episodes": GOALS},
                "env": {"horizon": HORIZON},
                "algorithms": [{"name": "oracle"}, {"name": "random"}],
                "figures": [
                    {
                        "id": "succ",
                        "title": "Success",
                        "x": "steps",
                        "y": "eval_success",
                        "panels": [
                            {
                                "curves": [
                                    {"label": "oracle", "select": {"algorithm": "oracle"}},
                                    {"label": "random", "select": {"algorithm": "random"}},
                                ]
                            }
                        ],
                    },
                    # The same oracle run again: the page carries its animation once and links to it.
                    {
                        "id": "ret",
                        "title": "Return",
                        "panels": [{"curves": [{"label": "oracle", "select": {"algorithm": "oracle"}}]}],
                    },
                ],
            }
        )
    )
    suite = load_suite(path)
    store = ResultStore(tmp_path / "results")
    oracle = next(r for r in suite.runs if r.label == "oracle" and r.config.seed == 0)
    execute_run(oracle.config, store.root)  # seed 1 stays missing: the lowest seed found is drawn
    synthetic = next(r for r in suite.runs if r.label == "random" and r.config.seed == 1)  # random's only log
    old_log = write_log(store.root, synthetic.config, [], [evaluation(0, 0, 0.0), evaluation(20, 2, 0.0)])

    out = tmp_path / "report"
    assert main(["report", str(path), "--results", str(store.root), "--out", str(out)]) == 0
    page = (out / "index.html").read_text()
    animations = [s for s in re.findall(r"src='([^']*)'", page) if s.startswith("data:image/gif")]
    assert len(animations) == 1
    embedded = base64.b64decode(animations[0].split(",", 1)[1])
    assert embedded == (out / "pictures" / f"{oracle.run_id}.gif").read_bytes()
    with Image.open(io.BytesIO(embedded)) as gif:
        assert gif.format == "GIF" and gif.n_frames == GOALS * len(range(0, HORIZON + 1, 2))
        assert gif.size == (200, 150)
    assert page.count(f"id='pic-{oracle.run_id}'") == 1 and page.count(f"href='#pic-{oracle.run_id}'") == 1
    assert f"oracle: seed 0 ({oracle.run_id})" in page and f"reached {GOALS} of {GOALS}" in page
    reason = f"no pictures for this run ({old_log}: has no /evaluation_episodes"
    assert html.escape(reason) in page
    markdown = (out / "index.md").read_text()
    assert f"](pictures/{oracle.run_id}.gif) ([filmstrip](pictures/{oracle.run_id}.filmstrip.png))" in markdown
    assert (out / "pictures" / f"{oracle.run_id}.filmstrip.png").stat().st_size > 1000
    assert reason in markdown

    plain = tmp_path / "plain"
    assert main(["report", str(path), "--results", str(store.root), "--out", str(plain), "--no-pictures"]) == 0
    assert "data:image/gif" not in (plain / "index.html").read_text() and not (plain / "pictures").exists()
    assert "no pictures" not in (plain / "index.md").read_text()


def test_animations_keep_about_25_frames_per_episode_whatever_the_horizon():
    assert animation_stride([]) == animation_stride([10]) == animation_stride([50]) == 2
    assert animation_stride([100]) == 4 and animation_stride([50, 100, 20]) == 4 and animation_stride([101]) == 5
