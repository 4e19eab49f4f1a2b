"""`swarmscale bench train`: the three runs use the same settings; the ratios are what they say."""

import pytest

from swarmscale.bench import train as bench_train
from swarmscale.cli import main


@pytest.mark.slow
def test_bench_train_reports_consistent_figures(tmp_path):
    cfg = tmp_path / "short.yaml"
    cfg.write_text("env: {max_steps: 10}\ntrain: {compile: false, num_envs: 2}\n")
    res = bench_train.run(episodes=4, reference_episodes=2, config=[str(cfg)], seeds=3)
    single, stacked, ref = res["single"], res["stacked"], res["reference"]
    assert single["env_steps"] == 4 * 10 and ref["env_steps"] == 2 * 10
    assert stacked["env_steps"] == 3 * 4 * 10 and stacked["seeds"] == 3
    # one gradient step per collected transition once a batch (32) is stored: the second
    # 2-episode batch holds >= 32 transitions from its 6th step on -> 5 steps x 2 = 10
    assert single["grad_steps"] == 10 and stacked["grad_steps"] == 3 * 10
    assert ref["grad_steps"] == 0  # 20 transitions never fill a batch
    assert res["speedup"] == pytest.approx(
        single["seed_episodes_per_s"] / ref["seed_episodes_per_s"])
    assert res["stacking"] == pytest.approx(
        stacked["seed_episodes_per_s"] / single["seed_episodes_per_s"])
    per_ep = {k: res[k]["train_cpu_seconds"] / (res[k]["seeds"] * res[k]["episodes"])
              for k in ("single", "stacked", "reference")}
    assert res["cpu_speedup"] == pytest.approx(per_ep["reference"] / per_ep["single"])
    assert res["cpu_stacking"] == pytest.approx(per_ep["single"] / per_ep["stacked"])
    assert res["stacked_peak_rss_mb"] == stacked["peak_rss_mb"]
    for r in (single, stacked, ref):
        assert 0 < r["peak_rss_mb"] < 4096
    assert len(res["load"]["before"]) == 3


def test_bench_train_rejects_bad_counts(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "train", "--episodes", "0"])
    assert "--episodes: must be >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["bench", "train", "--seeds", "0"])
    assert "--seeds: must be >= 1" in capsys.readouterr().err
