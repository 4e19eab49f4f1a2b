"""Cost microbenchmarks: formulas, counters, fit, and a tiny grid end to end."""

import math

import numpy as np
import pandas as pd
import pytest
import torch

from swarmscale.aggregate import aggregate_bench
from swarmscale.bench import cost as bench
from swarmscale.bench import cost_fit
from swarmscale.cli import main
from swarmscale.config import ConfigError, ModelConfig
from swarmscale.policy.execute import DecentralisedPolicy, centralised_q
from swarmscale.policy.graph import knn_neighbours, neighbours_to_edge_index
from swarmscale.policy.model import GraphQNetwork
from swarmscale.tables import read_metadata

TINY = dict(
    n_agents=(10, 20), hidden=(8,), k=(1, 2), layers=(1,), base_n_agents=10,
    decentralised_n=(10, 20), max_agents_timed=4, min_run_time=0.002, min_repeats=2,
    warmup=0, rounds=1, batch_agents=16, devices=("cpu",),
)


def test_message_formula_by_hand():
    # N = 5, k = 2, K = 2, d = 8: 2 rounds x 2 neighbours = 4 messages of 8 float32.
    assert bench.message_formula(2, 8, 2) == (4, 4 * 8 * 4)
    assert bench.message_formula(5, 32, 1) == (5, 640)  # paper point


@pytest.mark.parametrize("aggregator", ["gat", "gcn", "mean", "none"])
def test_counted_messages_against_formulas(aggregator):
    torch.manual_seed(0)
    net = GraphQNetwork(ModelConfig(aggregator=aggregator, hidden=8, layers=2, k=2))
    policy = DecentralisedPolicy(net)
    policy.act(torch.randn(1, 5, 6), k=2)
    messages, payload = bench.message_formula(2, 8, 2)
    if aggregator == "none":
        assert policy.messages_per_agent == 0 and policy.bytes_per_agent == 0
        return
    assert policy.messages_per_agent == messages == 4
    # Counted payload: round 1 carries the 6 observation floats, round 2 d = 8 floats
    # (+ 1 degree float per message for GCN): 2 * 4 * (6 + 8) = 112 bytes vs formula 128.
    by_hand = {"gat": 112, "mean": 112, "gcn": 2 * 4 * (7 + 9)}[aggregator]
    assert policy.bytes_per_agent == by_hand
    assert bench.counted_bytes_formula(2, 8, 2, aggregator=aggregator) == by_hand
    assert payload == 128


def test_theory_cost_by_hand():
    # |V| = 3, |E| = 6, d = 2, K = 2: 2 * (3 * 4 + 6 * 2) = 48.
    assert bench.theory_cost(3, 6, 2, 2) == 48.0
    assert bench.theory_cost(1000, 5000, 32, 1) == 1000 * 1024 + 5000 * 32


def test_fit_recovers_a_and_b_exactly():
    x = np.array([1.0, 10.0, 100.0, 1e4, 1e6])
    fit = cost_fit.fit_linear(x, 3e-9 * x + 2e-4)
    assert fit.a == pytest.approx(3e-9, rel=1e-9)
    assert fit.b == pytest.approx(2e-4, rel=1e-9)
    assert fit.r2 == pytest.approx(1.0)
    noisy = cost_fit.fit_linear([0, 1, 2, 3], [0, 1, 0, 1])
    assert noisy.r2 == pytest.approx(0.2) and noisy.a == pytest.approx(0.2)
    with pytest.raises(ValueError):
        cost_fit.fit_linear([1.0], [2.0])


def test_grid_is_one_factor_at_a_time_around_the_model():
    cfg = bench.BenchConfig(**TINY)
    points = bench.grid(cfg, ModelConfig(hidden=8, k=2, layers=1))
    assert [(p.sweep, p.key) for p in points] == [
        ("n", (10, 8, 2, 1)), ("n", (20, 8, 2, 1)), ("d", (10, 8, 2, 1)),
        ("k", (10, 8, 1, 1)), ("k", (10, 8, 2, 1)), ("K", (10, 8, 2, 1)),
    ]


def test_bench_config_rejects_bad_keys():
    with pytest.raises(ConfigError, match="repeatz"):
        bench.BenchConfig.from_dict({"repeatz": 3})
    with pytest.raises(ConfigError, match="bench.hidden"):
        bench.BenchConfig.from_dict({"hidden": []})
    with pytest.raises(ConfigError, match="bench.devices"):
        bench.BenchConfig.from_dict({"devices": ["tpu"]})
    assert bench.BenchConfig.from_dict(None) == bench.BenchConfig()


def test_benchmark_graph_is_the_knn_graph():
    pos, nbr = bench.benchmark_graph(40, 5, seed=3)
    assert pos.shape == (40, 2) and nbr.shape == (40, 5) and nbr.dtype == torch.int64
    assert torch.equal(nbr, knn_neighbours(pos.unsqueeze(0), 5)[0])
    assert bench.benchmark_graph(3, 5, seed=0)[1].shape == (3, 2)  # kk = N - 1


@pytest.mark.parametrize("aggregator", ["gat", "gcn", "sage"])
def test_ego_steps_pick_the_centralised_actions(aggregator):
    torch.manual_seed(2)
    net = GraphQNetwork(ModelConfig(aggregator=aggregator, hidden=8, layers=2, k=3)).eval()
    pos, nbr = bench.benchmark_graph(12, 3, seed=1)
    obs = torch.randn(1, 12, 6)
    obs[0, :, :2] = pos
    edge_index = neighbours_to_edge_index(nbr.unsqueeze(0))
    with torch.inference_mode():
        hs = bench._layer_inputs(net, obs[0], edge_index)
        step = bench.ego_step_fn(DecentralisedPolicy(net), hs, nbr, range(12))
        got = torch.cat([step().view(1) for _ in range(12)])
        many = torch.tensor([3, 3, 0, 11, 5])
        batched = bench.ego_batch_fn(DecentralisedPolicy(net), hs, nbr, many)()
    want = centralised_q(net, obs, 3)[0].argmax(-1)
    assert torch.equal(got, want)
    assert torch.equal(batched[0], want[many])


@pytest.fixture(scope="module")
def tiny_table():
    model = ModelConfig(hidden=8, k=2, layers=1)
    return bench.run_cost_bench(bench.BenchConfig(**TINY), model, threads=1)


def test_tiny_grid_table(tiny_table):
    df = tiny_table
    assert list(df.columns) == list(bench.COLUMNS)
    assert set(df.path) == {"centralised", "decentralised"}
    assert set(df.method) == {"batched", "swarm", "act", "ego", "ego_batch"}
    assert set(df.sweep) == {"n", "d", "k", "K"}
    assert (df.device == "cpu").all() and (df.threads == 1).all()
    assert (df.median_s > 0).all() and (df.iqr_s >= 0).all() and (df.n_repeats >= 1).all()
    # 6 grid rows per method (act: every N here is in decentralised_n).
    assert df.groupby("method").size().to_dict() == {
        "act": 6, "batched": 6, "ego": 6, "ego_batch": 6, "swarm": 6}
    whole = df[~df.method.isin(["ego", "ego_batch"])]
    assert (whole.agents_timed == whole.n_agents).all()
    assert (df[df.method == "ego"].agents_timed == 1).all()
    assert (df[df.method == "ego_batch"].agents_timed == 16).all()
    assert np.allclose(df.per_agent_s, df.median_s / df.agents_timed)
    kk = np.minimum(df.k, df.n_agents - 1)
    assert (df.n_edges == df.agents_timed * kk).all()
    assert np.allclose(df.theory_cost, df.layers * (df.agents_timed * df.hidden**2
                                                    + df.n_edges * df.hidden))
    assert (df.messages_per_agent == df.layers * kk).all()
    assert (df.bytes_per_agent == df.layers * kk * df.hidden * 4).all()
    assert (df.messages_counted == df.messages_per_agent).all()
    counted = [bench.counted_bytes_formula(k, 8, 1) for k in kk]
    assert (df.bytes_counted.astype(int) == counted).all()
    assert df[["fit_a", "fit_b", "fit_r2", "residual"]].notna().all().all()
    for _, g in df.groupby("method"):
        assert g.fit_a.nunique() == 1
        assert np.allclose(g.residual, g.median_s - (g.fit_a * g.theory_cost + g.fit_b))
    assert df.machine.str.contains("cpus=").all()
    assert (df.torch_version == torch.__version__).all()


def test_summary_and_output(tiny_table, tmp_path):
    summary = cost_fit.summarise(tiny_table)
    assert set(summary["per_agent_ratio"]) == {"ego", "ego_batch", "swarm", "act"}
    assert math.isfinite(summary["r2_time_vs_n"])
    text = cost_fit.format_summary(summary)
    assert "R^2" in text and "agents/s" in text
    out = bench.write_cost_table(tiny_table, tmp_path / "cost.parquet", {"bench": {}}, summary)
    back = pd.read_parquet(out)
    assert list(back.columns) == list(bench.COLUMNS) and len(back) == len(tiny_table)
    meta = read_metadata(out)
    assert "swarmscale.bench_summary" in meta and "swarmscale.versions" in meta
    table = aggregate_bench([out], tmp_path / "tables" / "bench.parquet")
    agg = pd.read_parquet(table)
    assert len(agg) == len(back) and list(agg.columns) == list(bench.COLUMNS)


@pytest.mark.slow
def test_cli_quick_runs_the_smoke_grid(tmp_path, capsys):
    out = tmp_path / "cost.parquet"
    assert main(["bench", "cost", "--quick", "--out", str(out), "--device", "cpu"]) == 0
    assert out.exists()
    text = capsys.readouterr().out
    assert "theory fit" in text and "per-agent" in text


def _synthetic_table(time_of):
    cfg = bench.BenchConfig(n_agents=(10, 100, 1000), hidden=(8, 16, 32), k=(1, 2, 4),
                            layers=(1, 2, 3), base_n_agents=100)
    rows = []
    for p in bench.grid(cfg, ModelConfig(hidden=16, k=2, layers=1)):
        edges = p.n_agents * p.k
        cost = bench.theory_cost(p.n_agents, edges, p.hidden, p.layers)
        rows.append({"sweep": p.sweep, "n_agents": p.n_agents, "hidden": p.hidden, "k": p.k,
                     "layers": p.layers, "agents_timed": p.n_agents, "n_edges": edges,
                     "theory_cost": cost, "median_s": time_of(p, edges, cost)})
    return pd.DataFrame(rows)


def test_two_constant_fit_and_exponents_on_synthetic_times():
    df = _synthetic_table(lambda p, e, c: 2e-9 * p.layers * p.n_agents * p.hidden**2
                          + 5e-8 * p.layers * e * p.hidden + 1e-4)
    two = cost_fit.fit_two_terms(df)
    assert two["a_v"] == pytest.approx(2e-9, rel=1e-6)
    assert two["a_e"] == pytest.approx(5e-8, rel=1e-6)
    assert two["b"] == pytest.approx(1e-4, rel=1e-6) and two["r2"] == pytest.approx(1.0)
    exact = cost_fit.axis_exponents(_synthetic_table(lambda p, e, c: 3e-9 * c))
    for sweep, e in exact.items():
        assert e["measured"] == pytest.approx(e["theory"]), sweep
    assert exact["n"]["theory"] == pytest.approx(1.0) and exact["K"]["theory"] == pytest.approx(1.0)
