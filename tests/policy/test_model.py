"""Graph Q-network: permutation equivariance, any swarm size, registry == schema."""

import pytest
import torch
import yaml

from swarmscale.config import AGGREGATORS, ModelConfig, schema_path
from swarmscale.policy.dense import dense_q
from swarmscale.policy.graph import knn_edge_index, knn_neighbours
from swarmscale.policy.model import CONV_REGISTRY, GraphQNetwork


def _q(model, obs, k=5):
    b, n, d = obs.shape
    return model(obs.reshape(b * n, d), knn_edge_index(obs[..., :2], k)).view(b, n, -1)


@pytest.mark.parametrize("aggregator", AGGREGATORS)
@pytest.mark.parametrize("layers", [1, 2])
def test_relabelling_agents_permutes_q_rows(aggregator, layers):
    torch.manual_seed(0)
    model = GraphQNetwork(ModelConfig(aggregator=aggregator, layers=layers)).eval()
    obs = torch.randn(3, 10, 6)
    perm = torch.randperm(10)
    q = _q(model, obs)
    q_perm = _q(model, obs[:, perm])
    torch.testing.assert_close(q_perm, q[:, perm], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(dense_q(model, obs[:, perm],
                                       knn_neighbours(obs[:, perm, :2], 5)),
                               q[:, perm], atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("aggregator", AGGREGATORS)
def test_same_weights_any_swarm_size_and_batch(aggregator):
    torch.manual_seed(1)
    model = GraphQNetwork(ModelConfig(aggregator=aggregator)).eval()
    for n in (3, 10, 30):
        for b in (1, 4):
            obs = torch.randn(b, n, 6)
            q = _q(model, obs)
            assert q.shape == (b, n, 9) and torch.isfinite(q).all()
            # batching does not mix environments: each env alone gives the same rows
            for i in range(b):
                torch.testing.assert_close(_q(model, obs[i:i + 1])[0], q[i],
                                           atol=1e-5, rtol=1e-5)


def test_registry_names_equal_schema_enum_and_config():
    with schema_path().open() as fh:
        schema = yaml.safe_load(fh)
    enum = schema["properties"]["model"]["properties"]["aggregator"]["enum"]
    assert set(CONV_REGISTRY) == set(enum) == set(AGGREGATORS)


def test_parameter_count_independent_of_swarm_size():
    a = GraphQNetwork(ModelConfig())
    assert sum(p.numel() for p in a.parameters()) == 6 * 32 + 32 * 3 + 32 * 32 * 2 + 32 * 2 + \
        32 * 9 + 9
