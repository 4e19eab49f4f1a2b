"""Decentralised execution (Algorithm 2) picks the centralised actions."""

import pytest
import torch

from swarmscale.config import AGGREGATORS, ModelConfig
from swarmscale.policy.execute import DecentralisedPolicy, centralised_actions, centralised_q
from swarmscale.policy.model import GraphQNetwork


@pytest.mark.parametrize("aggregator", AGGREGATORS)
@pytest.mark.parametrize("layers", [1, 2])
def test_decentralised_equals_centralised(aggregator, layers):
    torch.manual_seed(1)
    model = GraphQNetwork(ModelConfig(aggregator=aggregator, layers=layers)).train()
    policy = DecentralisedPolicy(model)
    for n in (5, 10, 30):
        obs = torch.randn(4, n, 6)
        obs[..., :2] *= 0.5
        got = policy.act(obs, k=5)
        want = centralised_actions(model, obs, k=5)
        assert got.shape == (4, n) and got.dtype == torch.int64
        assert torch.equal(got, want), (aggregator, layers, n)
        assert model.training  # mode restored
        kk = min(5, n - 1)
        if aggregator == "none":
            assert policy.messages_per_agent == 0 and policy.bytes_per_agent == 0
        else:
            assert policy.messages_per_agent == layers * kk
            floats = [6] + [32] * (layers - 1)
            extra = 1 if aggregator == "gcn" else 0
            assert policy.bytes_per_agent == kk * 4 * sum(f + extra for f in floats)


def test_centralised_q_shape_and_eval_mode():
    model = GraphQNetwork(ModelConfig(dropout=0.5))
    obs = torch.randn(2, 10, 6)
    q1 = centralised_q(model, obs, 5)
    q2 = centralised_q(model, obs, 5)
    assert q1.shape == (2, 10, 9) and torch.equal(q1, q2)


def test_authors_test_graph_policy_and_dispatch():
    from swarmscale.config import ModelConfig
    from swarmscale.policy.execute import AuthorsGraphPolicy, DecentralisedPolicy, execution_policy
    from swarmscale.policy.graph import authors_test_edge_index
    from swarmscale.policy.model import GraphQNetwork

    torch.manual_seed(0)
    cfg = ModelConfig(hidden=8, head_hidden=8, self_loops=False, test_graph="authors", n_obs=7)
    model = GraphQNetwork(cfg)
    policy = execution_policy(model)
    assert isinstance(policy, AuthorsGraphPolicy)
    assert isinstance(execution_policy(GraphQNetwork(ModelConfig(hidden=8))), DecentralisedPolicy)
    obs = torch.randn(2, 6, 7)
    with torch.no_grad():
        edges = authors_test_edge_index(obs[..., :2], 5)
        q = model.eval()(obs.reshape(12, 7), edges).view(2, 6, -1)
    assert torch.equal(policy.act(obs, 5), q.argmax(-1))
    # duplicates count: the authors' graph differs from the plain k-NN graph's answer
    from swarmscale.policy.execute import centralised_q
    assert not torch.allclose(centralised_q(model, obs, 5), q)
