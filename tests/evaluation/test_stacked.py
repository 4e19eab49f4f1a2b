"""Seed-stacked acting: Algorithm 2's actions, and a seed's numbers whatever shares its forward."""

import pytest
import torch

from swarmscale.config import AGGREGATORS, ModelConfig
from swarmscale.evaluation.stacked import StackedPolicy
from swarmscale.policy.baselines import GreedyPolicy, RandomPolicy
from swarmscale.policy.execute import AuthorsGraphPolicy, DecentralisedPolicy, centralised_actions
from swarmscale.policy.graph import knn_neighbours
from swarmscale.policy.model import GraphQNetwork


def networks(cfg: ModelConfig, seeds=(0, 1, 2)) -> list[GraphQNetwork]:
    """One network per seed, each initialised from its own seed (different weights)."""
    out = []
    for s in seeds:
        torch.manual_seed(s)
        out.append(GraphQNetwork(cfg))
    return out


def swarm_obs(blocks: int, envs: int, n: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(blocks * envs, n, 6, generator=g)
    obs[..., :2] *= 0.5
    return obs


@pytest.mark.parametrize("aggregator", AGGREGATORS)
@pytest.mark.parametrize("layers", [1, 2])
def test_stacked_actions_are_each_seeds_decentralised_actions(aggregator, layers):
    models = networks(ModelConfig(aggregator=aggregator, layers=layers))
    stacked = StackedPolicy(models)
    for n in (2, 6, 30):  # kk = 1, 5, 5
        obs = swarm_obs(3, 4, n, seed=n)
        got = stacked.act(obs, k=5)
        assert got.shape == (12, n) and got.dtype == torch.int64
        for s, model in enumerate(models):
            block = obs[s * 4:(s + 1) * 4]
            want = DecentralisedPolicy(model).act(block, k=5)
            assert torch.equal(got[s * 4:(s + 1) * 4], want), (aggregator, layers, n, s)
            assert torch.equal(want, centralised_actions(model, block, k=5))
    # the seeds' networks differ, so a wrong block-to-network mapping would show
    obs = swarm_obs(3, 4, 10, seed=99)
    same = [DecentralisedPolicy(models[0]).act(obs[s * 4:(s + 1) * 4], 5) for s in range(3)]
    assert not torch.equal(stacked.act(obs, 5), torch.cat(same))


def test_padded_training_graph_model_acts_as_decentralised():
    """A network trained on the complete graph still acts on its k-NN neighbours (masked form)."""
    models = networks(ModelConfig(train_graph="complete", self_loops=False))
    obs = swarm_obs(3, 2, 8)
    got = StackedPolicy(models).act(obs, 5)
    want = torch.cat([DecentralisedPolicy(m).act(obs[s * 2:(s + 1) * 2], 5)
                      for s, m in enumerate(models)])
    assert torch.equal(got, want)


def test_seed_alone_equals_seed_inside_the_stack_bitwise():
    models = networks(ModelConfig(), seeds=(0, 1, 2, 3))
    obs = swarm_obs(4, 8, 20).view(4, 8, 20, 6)
    nbr = knn_neighbours(obs[..., :2].reshape(32, 20, 2), 5).view(4, 8, 20, -1)
    stack = StackedPolicy(models)
    q_all = stack.learner.q_values(stack.learner.online, obs, nbr)
    for s in range(4):
        alone = StackedPolicy([models[s]])
        q_one = alone.learner.q_values(alone.learner.online, obs[s:s + 1], nbr[s:s + 1])
        assert torch.equal(q_all[s], q_one[0]), s
    pair = StackedPolicy([models[2], models[0]])  # order and company do not matter
    q_pair = pair.learner.q_values(pair.learner.online, obs[[2, 0]], nbr[[2, 0]])
    assert torch.equal(q_pair[0], q_all[2]) and torch.equal(q_pair[1], q_all[0])


def test_of_stacks_only_decentralised_networks_of_one_architecture():
    models = networks(ModelConfig(hidden=8, head_hidden=8))
    assert isinstance(StackedPolicy.of([DecentralisedPolicy(m) for m in models]), StackedPolicy)
    assert StackedPolicy.of([]) is None
    assert StackedPolicy.of([GreedyPolicy(), GreedyPolicy()]) is None
    assert StackedPolicy.of([RandomPolicy(torch.Generator())]) is None
    authors = GraphQNetwork(ModelConfig(hidden=8, head_hidden=8, test_graph="authors"))
    assert StackedPolicy.of([AuthorsGraphPolicy(authors)]) is None
    wider = networks(ModelConfig(hidden=16, head_hidden=8), seeds=(0,))[0]
    assert StackedPolicy.of([DecentralisedPolicy(models[0]), DecentralisedPolicy(wider)]) is None


def test_bad_inputs_are_named():
    models = networks(ModelConfig(hidden=8, head_hidden=8))
    with pytest.raises(ValueError, match="at least one network"):
        StackedPolicy([])
    wider = networks(ModelConfig(hidden=16, head_hidden=8), seeds=(0,))[0]
    with pytest.raises(ValueError, match="same architecture"):
        StackedPolicy([models[0], wider])
    with pytest.raises(ValueError, match="7 environments do not split into 3 blocks"):
        StackedPolicy(models).act(torch.zeros(7, 4, 6), 5)
