"""The dense k-NN layers equal the PyG layers: outputs and gradients, same parameters."""

import pytest
import torch

from swarmscale.config import AGGREGATORS, ModelConfig
from swarmscale.dense import DENSE_LAYERS, dense_q, gather_neighbours
from swarmscale.graph import knn_neighbours, neighbours_to_edge_index
from swarmscale.model import GraphQNetwork


def _pyg_q(model, obs, nbr):
    b, n, d = obs.shape
    return model(obs.reshape(b * n, d), neighbours_to_edge_index(nbr)).view(b, n, -1)


def test_every_aggregator_has_a_dense_form():
    assert set(DENSE_LAYERS) == set(AGGREGATORS)


def test_gather_neighbours_values():
    x = torch.arange(6.0).view(1, 3, 2)  # agent i has features [2i, 2i+1]
    nbr = torch.tensor([[[1, 2], [0, 2], [1, 0]]])
    got = gather_neighbours(x, nbr)
    assert got.shape == (1, 3, 2, 2)
    assert torch.equal(got[0, 0], torch.tensor([[2.0, 3.0], [4.0, 5.0]]))
    assert torch.equal(got[0, 2], torch.tensor([[2.0, 3.0], [0.0, 1.0]]))


@pytest.mark.parametrize("aggregator", AGGREGATORS)
@pytest.mark.parametrize("layers", [1, 2])
@pytest.mark.parametrize("self_loops", [True, False])
def test_dense_matches_pyg_outputs_and_gradients(aggregator, layers, self_loops):
    torch.manual_seed(0)
    cfg = ModelConfig(aggregator=aggregator, layers=layers, hidden=8, head_hidden=8,
                      dropout=0.1, self_loops=self_loops, k=3, activation="tanh")
    model = GraphQNetwork(cfg).eval()  # dropout off: both paths deterministic
    for b, n in [(1, 2), (3, 4), (2, 7)]:
        obs = torch.randn(b, n, 6)
        nbr = knn_neighbours(obs[..., :2], cfg.k)
        w = torch.randn(b, n, 9)
        model.zero_grad()
        q_ref = _pyg_q(model, obs, nbr)
        (q_ref * w).sum().backward()
        g_ref = {k: p.grad.clone() for k, p in model.named_parameters()}
        model.zero_grad()
        q = dense_q(model, obs, nbr)
        (q * w).sum().backward()
        torch.testing.assert_close(q, q_ref, atol=1e-5, rtol=1e-5)
        for name, p in model.named_parameters():
            torch.testing.assert_close(p.grad, g_ref[name], atol=1e-5, rtol=1e-5, msg=name)


def test_dense_dropout_active_in_training_mode():
    torch.manual_seed(0)
    model = GraphQNetwork(ModelConfig(dropout=0.5)).train()
    obs = torch.randn(2, 5, 6)
    nbr = knn_neighbours(obs[..., :2], 5)
    assert not torch.equal(dense_q(model, obs, nbr), dense_q(model, obs, nbr))
    model.eval()
    assert torch.equal(dense_q(model, obs, nbr), dense_q(model, obs, nbr))


@pytest.mark.parametrize("layers", [1, 2])
@pytest.mark.parametrize("self_loops", [True, False])
@pytest.mark.parametrize("activation", ["relu", "tanh", "elu"])
def test_hand_derived_gat_step_matches_autograd(layers, self_loops, activation):
    from swarmscale.dense import GATTDStep

    torch.manual_seed(3)
    cfg = ModelConfig(layers=layers, self_loops=self_loops, activation=activation, dropout=0.2)
    model = GraphQNetwork(cfg).train()
    assert GATTDStep.supports(model)
    step = GATTDStep(model)
    b, n = 5, 7
    obs = torch.randn(b, n, 6)
    nbr = knn_neighbours(obs[..., :2], cfg.k)
    actions = torch.randint(0, 9, (b, n))
    y = torch.randn(b, n)
    masks = [torch.empty(b * n, cfg.hidden).bernoulli_(0.8).div_(0.8) for _ in range(layers)]
    # autograd reference with the same dropout masks
    it = iter(masks)
    model.dropout.register_forward_hook(lambda mod, inp, out: inp[0] * next(it).view_as(inp[0]))
    model.zero_grad()
    q = dense_q(model, obs, nbr)
    ref = ((q.gather(-1, actions.unsqueeze(-1)).squeeze(-1) - y) ** 2).mean()
    ref.backward()
    want = {k: p.grad.clone() for k, p in model.named_parameters()}
    model.zero_grad()
    loss = step(obs, nbr, actions, y, masks=masks)
    torch.testing.assert_close(loss, ref.detach(), atol=1e-6, rtol=1e-5)
    for name, p in model.named_parameters():
        torch.testing.assert_close(p.grad, want[name], atol=1e-6, rtol=1e-5, msg=name)


def test_hand_derived_step_supports_only_gat():
    from swarmscale.dense import GATTDStep

    assert not GATTDStep.supports(GraphQNetwork(ModelConfig(aggregator="gcn")))
    assert GATTDStep.supports(GraphQNetwork(ModelConfig()))


@pytest.mark.parametrize("self_loops", [True, False])
def test_block_indices_equal_per_batch_indices(self_loops):
    from swarmscale.dense import GATTDStep

    torch.manual_seed(0)
    model = GraphQNetwork(ModelConfig(self_loops=self_loops, dropout=0.0))
    step = GATTDStep(model)
    obs = torch.randn(3, 4, 6, 6)
    nbr = knn_neighbours(obs[..., :2].reshape(12, 6, 2), 5).view(3, 4, 6, 5)
    actions, y = torch.randint(0, 9, (4, 6)), torch.randn(4, 6)
    for c, index in enumerate(step.indices(nbr)):
        model.zero_grad()
        a = step(obs[c], nbr[c], actions, y)
        ga = [p.grad.clone() for p in model.parameters()]
        b = step(obs[c], nbr[c], actions, y, index=index)
        assert torch.equal(a, b)
        assert all(torch.equal(g, p.grad) for g, p in zip(ga, model.parameters(), strict=True))
