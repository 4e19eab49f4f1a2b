"""`swarmscale bench train`: both loops run the same settings; the ratios are what they say."""

import pytest

from swarmscale import bench_train


@pytest.mark.slow
def test_bench_train_reports_consistent_figures(tmp_path):
    cfg = tmp_path / "short.yaml"
    cfg.write_text("env: {max_steps: 10}\ntrain: {compile: false, num_envs: 2}\n")
    res = bench_train.run(episodes=4, reference_episodes=2, config=[str(cfg)])
    fast, ref = res["swarmscale"], res["reference"]
    assert fast["env_steps"] == 4 * 10 and ref["env_steps"] == 2 * 10
    # one gradient step per collected transition once a batch (32) is stored: the second
    # 2-episode batch holds >= 32 transitions from its 6th step on -> 5 steps x 2 = 10
    assert fast["grad_steps"] == 10
    assert ref["grad_steps"] == 0  # 20 transitions never fill a batch
    assert res["speedup"] == pytest.approx(fast["episodes_per_s"] / ref["episodes_per_s"])
    per_ep = {k: res[k]["train_cpu_seconds"] / res[k]["episodes"]
              for k in ("swarmscale", "reference")}
    assert res["cpu_speedup"] == pytest.approx(per_ep["reference"] / per_ep["swarmscale"])
    assert 0 < fast["peak_rss_mb"] < 4096 and 0 < ref["peak_rss_mb"] < 4096


def test_bench_train_rejects_bad_episode_counts(capsys):
    with pytest.raises(SystemExit):
        bench_train.main(["--episodes", "0"])
    assert "--episodes: must be >= 1" in capsys.readouterr().err
