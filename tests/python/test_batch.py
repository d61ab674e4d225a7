"""itasc.batch: as `itasc batch`, and independent of the number of jobs."""
import json
import subprocess

import pytest

import itasc


def without_timing(runs):
    """The runs without their wall-clock step times (the only field that may differ)."""
    return [{k: v for k, v in r.items() if k != "step_time"} for r in runs]


@pytest.fixture(scope="module")
def task(source):
    return itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))


def test_jobs_do_not_change_results(task):
    one = itasc.batch(task, runs=4, seed=11, jobs=1, duration=1.5)
    two = itasc.batch(task, runs=4, seed=11, jobs=2, duration=1.5)
    assert [r["run"] for r in one] == [0, 1, 2, 3]
    assert [r["seed"] for r in one] == [11, 12, 13, 14]
    assert without_timing(one) == without_timing(two)
    # Different seeds draw different initial estimates.
    assert one[0]["estimation"] != one[1]["estimation"]


def test_equals_itasc_batch(task, cli, source, tmp_path):
    subprocess.run([cli, "batch", str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"), "--runs", "2", "--seed", "5",
                    "--duration", "1", "--jobs", "2", "--out", str(tmp_path)], check=True, capture_output=True)
    ref = [json.loads(l) for l in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert without_timing(itasc.batch(task, runs=2, seed=5, jobs=2, duration=1.0)) == without_timing(ref)


def test_bad_options(task):
    with pytest.raises(itasc.ConfigError, match="--runs must be at least 1"):
        itasc.batch(task, runs=0)
    with pytest.raises(itasc.ConfigError, match="prior-scale"):
        itasc.batch(task, runs=1, prior_scale=-1.0)
