import io
import queue
import re

import pytest
import yaml

from reachbench.core.suite import load_suite
from reachbench.execution.executors import LocalProcessExecutor
from reachbench.execution.progress import StepReporter, SuiteProgress, drain
from reachbench.execution.suite_runner import run_suites
from reachbench.runlog.reader import read_run
from reachbench.store.results_dir import ResultStore


def test_total_reports_and_the_remainder_of_runs_that_end_short():
    progress = SuiteProgress({"a": 100, "b": 200, "c": 50})
    assert progress.total == 350 and progress.done == 0
    assert progress.report("a", 30) == 30 and progress.report("a", 80) == 50  # reports are cumulative
    assert progress.report("b", 10) == 10
    assert progress.done == 90 and progress.reports == 3
    assert progress.end("a", ok=True) == 20  # an episode budget ended it at 80 of 100: the rest at once
    assert progress.report("a", 100) == 0  # a report after the end counts nothing
    assert progress.end("b", ok=False) == 190  # a failed run: the rest of its bound
    assert progress.end("c", ok=True) == 50  # ended with no report at all (Ray)
    assert progress.done == progress.total == 350
    assert progress.end("c", ok=True) == 0 and progress.done == 350
    assert (progress.finished, progress.failed) == (2, 1)
    assert progress.reports_of("a") == 3 and progress.reports_of("c") == 0
    assert progress.postfix() == "runs=3/3 done=2 failed=1"


def test_a_rerun_after_a_worker_died_is_not_counted_twice_and_reports_are_capped():
    progress = SuiteProgress({"a": 100})
    assert progress.report("a", 60) == 60
    # The worker died; the run starts over elsewhere and reports from zero again.
    assert progress.report("a", 20) == 0 and progress.report("a", 60) == 0
    assert progress.report("a", 70) == 10
    assert progress.report("a", 500) == 30 and progress.done == 100  # never past the run's bound
    assert progress.end("a", ok=True) == 0


def test_the_cost_model_estimate_packs_the_steps_left_onto_the_workers():
    progress = SuiteProgress({"a": 1000, "b": 1000, "c": 2000}, {"a": 0.01, "b": 0.01, "c": 0.01}, workers=2)
    assert progress.model_seconds_left() == (20.0, True)  # c alone on one worker; a and b on the other
    progress.report("c", 1500)
    assert progress.model_seconds_left() == (15.0, True)  # a | b, then c's last 5 s beside one of them
    progress.end("a", ok=True)
    assert progress.model_seconds_left() == (10.0, True)
    assert progress.postfix() == "runs=1/3 done=1 failed=0 est=0:00:10"
    uncalibrated = SuiteProgress({"a": 3600 * 100, "b": 10}, {"a": 0.01}, workers=1)
    assert uncalibrated.postfix() == "runs=0/2 done=0 failed=0 est=1:00:00+"  # b is not counted
    assert SuiteProgress({"a": 10}, {"a": 0.5}).model_seconds_left() is None  # no workers known (Ray)
    assert SuiteProgress({"a": 10}, workers=2).postfix() == "runs=0/1 done=0 failed=0"


class _ListQueue:
    def __init__(self) -> None:
        self.items: list[tuple[str, int]] = []

    def put(self, item: tuple[str, int]) -> None:
        self.items.append(item)


def test_the_reporter_sends_the_first_step_then_batches_until_the_flush():
    sent = _ListQueue()
    reporter = StepReporter(sent, "a", interval=3600.0)
    for step in range(1, 101):
        reporter(step)
    assert sent.items == [("a", 1)]  # one put for 99 steps within the interval
    reporter.flush()
    reporter.flush()  # nothing new: nothing sent
    assert sent.items == [("a", 1), ("a", 100)]
    every_step = StepReporter(sent, "b", interval=0.0)
    for step in range(1, 4):
        every_step(step)
    assert sent.items[2:] == [("b", 1), ("b", 2), ("b", 3)]


def test_a_reporter_whose_queue_is_gone_goes_quiet_and_never_fails_the_run():
    class Gone:
        puts = 0

        def put(self, item):
            Gone.puts += 1
            raise BrokenPipeError("the manager process is gone")

    reporter = StepReporter(Gone(), "a", interval=0.0)
    for step in range(1, 10):
        reporter(step)
    reporter.flush()
    assert Gone.puts == 1


def test_drain_hands_over_every_waiting_report_without_blocking():
    waiting: queue.Queue = queue.Queue()
    for item in [("a", 5), ("b", 7), ("a", 9)]:
        waiting.put(item)
    seen: list[tuple[str, int]] = []
    assert drain(waiting, lambda run_id, steps: seen.append((run_id, steps))) is True
    assert seen == [("a", 5), ("b", 7), ("a", 9)] and waiting.empty()

    class Dead:
        def get_nowait(self):
            raise EOFError

    assert drain(Dead(), lambda *_: None) is False


def _suite(tmp_path, algorithms, seeds, steps):
    path = tmp_path / "p.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "p",
                "algorithms": algorithms,
                "env": {"horizon": 20},
                "seeds": seeds,
                "budget": {"steps": steps},
                "evaluation": {"every": 0, "episodes": 1},
            }
        )
    )
    return load_suite(path)


def _bar_counts(text: str) -> list[tuple[int, int]]:
    return [(int(n), int(total)) for n, total in re.findall(r"\b(\d+)/(\d+) \[", text)]


@pytest.mark.slow
def test_the_suite_bar_counts_the_real_steps_of_all_runs_as_workers_report_them(tmp_path):
    suite = _suite(tmp_path, [{"name": "oracle"}, {"name": "random"}], seeds=[0, 1], steps=60)
    store = ResultStore(tmp_path / "r")
    out = io.StringIO()
    report = run_suites([suite], store, LocalProcessExecutor(2), out=out)
    progress = report.progress
    assert progress is not None and len(report.finished) == 4
    real_steps = sum(read_run(store.log(run_id)).summary["real_steps"] for run_id in report.finished)
    assert real_steps == 4 * 60
    assert progress.done == progress.total == real_steps
    # Each run reported at its first step, while in flight, and at its end, before its outcome.
    assert all(progress.reports_of(run_id) >= 2 for run_id in report.finished)
    assert progress.reports > len(report.finished)
    text = out.getvalue()
    assert _bar_counts(text)[-1] == (real_steps, real_steps)
    assert "runs=4/4 done=4 failed=0" in text
    assert text.count("done    ") == 4


@pytest.mark.slow
def test_a_worker_killed_mid_run_neither_hangs_the_bar_nor_leaves_it_short(tmp_path):
    suite = _suite(
        tmp_path,
        [{"name": "oracle"}, {"name": "random", "params": {"fail_after_steps": 10, "fail_how": "kill"}}],
        seeds=[0],
        steps=3000,
    )
    store = ResultStore(tmp_path / "r")
    out = io.StringIO()
    report = run_suites([suite], store, LocalProcessExecutor(2), out=out)
    assert len(report.finished) == 1 and len(report.failed) == 1
    assert "worker process died" in (report.failed[0].error or "")
    assert report.progress is not None and report.progress.done == report.progress.total == 2 * 3000
    assert _bar_counts(out.getvalue())[-1] == (6000, 6000)


@pytest.mark.slow
@pytest.mark.parametrize("progress", [True, False])
def test_without_a_bar_no_step_reports_are_sent_and_each_run_still_gets_its_line(tmp_path, progress):
    suite = _suite(tmp_path, [{"name": "oracle"}], seeds=[0], steps=20)
    out = io.StringIO()
    report = run_suites([suite], ResultStore(tmp_path / "r"), LocalProcessExecutor(1), out=out, progress=progress)
    assert report.progress is not None and report.progress.done == 20
    assert (report.progress.reports > 0) is progress
    assert out.getvalue().count("done    ") == 1 and ("20/20 [" in out.getvalue()) is progress
