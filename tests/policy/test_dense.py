"""The dense k-NN layers equal the PyG layers: outputs and gradients, same parameters."""

import pytest
import torch

from swarmscale.config import AGGREGATORS, ModelConfig
from swarmscale.policy.dense import DENSE_LAYERS, dense_q, gather_neighbours, slot_sum
from swarmscale.policy.graph import knn_neighbours, neighbours_to_edge_index
from swarmscale.policy.model import GraphQNetwork


def _pyg_q(model, obs, nbr, to_edge_index=neighbours_to_edge_index):
    b, n, d = obs.shape
    return model(obs.reshape(b * n, d), to_edge_index(nbr)).view(b, n, -1)


def _assert_dense_equals_pyg(model, obs, nbr, to_edge_index=neighbours_to_edge_index):
    """dense_q and the PyG layers agree in Q-values and in every parameter's gradient."""
    w = torch.randn(*obs.shape[:2], 9)
    model.zero_grad()
    q_ref = _pyg_q(model, obs, nbr, to_edge_index)
    (q_ref * w).sum().backward()
    g_ref = {k: p.grad.clone() for k, p in model.named_parameters()}
    model.zero_grad()
    q = dense_q(model, obs, nbr)
    (q * w).sum().backward()
    torch.testing.assert_close(q, q_ref, atol=1e-5, rtol=1e-5)
    for name, p in model.named_parameters():
        torch.testing.assert_close(p.grad, g_ref[name], atol=1e-5, rtol=1e-5, msg=name)


def test_every_aggregator_has_a_dense_form():
    assert set(DENSE_LAYERS) == set(AGGREGATORS)


def test_gather_neighbours_values():
    x = torch.arange(6.0).view(1, 3, 2)  # agent i has features [2i, 2i+1]
    nbr = torch.tensor([[[1, 2], [0, 2], [1, 0]]])
    got = gather_neighbours(x, nbr)
    assert got.shape == (1, 3, 2, 2)
    assert torch.equal(got[0, 0], torch.tensor([[2.0, 3.0], [4.0, 5.0]]))
    assert torch.equal(got[0, 2], torch.tensor([[2.0, 3.0], [0.0, 1.0]]))


def test_slot_sum_values():
    x = torch.tensor([[[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]]])  # (1, 1, 3 slots, 2)
    w = torch.tensor([[[0.5, 1.0, 2.0]]])
    assert torch.equal(slot_sum(x), torch.tensor([[[9.0, 12.0]]]))
    assert torch.equal(slot_sum(x, w), torch.tensor([[[13.5, 17.0]]]))  # 0.5 x0 + x1 + 2 x2


@pytest.mark.parametrize("slots", [1, 2, 5, 6, 8, 9, 10, 17])
def test_slot_sum_is_bitwise_the_eager_sum(slots):
    """The same sequential order as ATen's ``sum(dim=2)``: the paper's trainings keep their bits."""
    gen = torch.Generator().manual_seed(slots)
    x = torch.randn(4, 10, slots, 32, generator=gen)
    w = torch.rand(4, 10, slots, generator=gen)
    assert torch.equal(slot_sum(x), x.sum(dim=2))
    assert torch.equal(slot_sum(x, w), (w.unsqueeze(-1) * x).sum(dim=2))
    assert torch.equal(slot_sum(x) / slots, x.mean(dim=2))  # the mean form's identity


@pytest.mark.parametrize("aggregator", AGGREGATORS)
def test_dense_matches_pyg_with_eight_or_more_slots(aggregator):
    """k = 8 (9 slots with the self-loop): the slot count where inductor's layout changed."""
    torch.manual_seed(3)
    cfg = ModelConfig(aggregator=aggregator, hidden=8, head_hidden=8, dropout=0.0, k=8)
    model = GraphQNetwork(cfg).eval()
    obs = torch.randn(3, 11, 6)
    nbr = knn_neighbours(obs[..., :2], cfg.k)
    assert nbr.shape == (3, 11, 8)
    _assert_dense_equals_pyg(model, obs, nbr)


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
        _assert_dense_equals_pyg(model, obs, nbr)


def test_dense_dropout_active_in_training_mode():
    torch.manual_seed(0)
    model = GraphQNetwork(ModelConfig(dropout=0.5)).train()
    obs = torch.randn(2, 5, 6)
    nbr = knn_neighbours(obs[..., :2], 5)
    assert not torch.equal(dense_q(model, obs, nbr), dense_q(model, obs, nbr))
    model.eval()
    assert torch.equal(dense_q(model, obs, nbr), dense_q(model, obs, nbr))


def test_explicit_masks_replace_dropout():
    torch.manual_seed(0)
    model = GraphQNetwork(ModelConfig(dropout=0.5, layers=2)).train()
    obs = torch.randn(2, 5, 6)
    nbr = knn_neighbours(obs[..., :2], 5)
    ones = [torch.ones(2, 5, 32)] * 2
    rng = torch.get_rng_state()
    q = dense_q(model, obs, nbr, ones)
    assert torch.equal(torch.get_rng_state(), rng)  # no random number drawn
    assert torch.equal(q, dense_q(model.eval(), obs, nbr))  # all-ones masks = no dropout
    masks = [torch.bernoulli(torch.full((2, 5, 32), 0.5)) * 2 for _ in range(2)]
    pyg = model(obs.reshape(10, 6), neighbours_to_edge_index(nbr),
                masks=[m.reshape(10, 32) for m in masks]).view(2, 5, 9)
    torch.testing.assert_close(dense_q(model, obs, nbr, masks), pyg, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("aggregator", ["gat", "gcn", "sage", "sum", "max"])
def test_duplicate_neighbours_count_twice_as_in_pyg(aggregator):
    """A neighbour listed twice is two edges, for the dense forms as for PyG's scatter."""
    torch.manual_seed(2)
    model = GraphQNetwork(ModelConfig(aggregator=aggregator, hidden=8, head_hidden=8)).eval()
    obs = torch.randn(2, 5, 6)
    nbr = knn_neighbours(obs[..., :2], 3)
    nbr[:, :, 2] = nbr[:, :, 0]  # every agent hears its nearest neighbour twice
    torch.testing.assert_close(dense_q(model, obs, nbr), _pyg_q(model, obs, nbr),
                               atol=1e-5, rtol=1e-5)


def test_layer_without_dense_form_is_named():
    from torch_geometric.nn import GATConv

    from swarmscale.policy.dense import NoDenseFormError, has_dense_form

    model = GraphQNetwork(ModelConfig())
    assert has_dense_form(model)
    model.convs[0] = type("OtherConv", (GATConv,), {})(6, 32)
    assert not has_dense_form(model)
    with pytest.raises(NoDenseFormError, match="aggregator 'gat': OtherConv"):
        dense_q(model, torch.randn(1, 3, 6), torch.tensor([[[1], [0], [0]]]))
    wide = GraphQNetwork(ModelConfig())
    wide.convs[0] = GATConv(6, 32, heads=2, concat=False)
    with pytest.raises(NoDenseFormError, match="heads=1"):
        dense_q(wide, torch.randn(1, 3, 6), torch.tensor([[[1], [0], [0]]]))


@pytest.mark.parametrize("aggregator", AGGREGATORS)
@pytest.mark.parametrize("self_loops", [True, False])
def test_dense_matches_pyg_on_the_padded_complete_graph(aggregator, self_loops):
    """The authors' training graph: in-degrees N and N - 1, PAD slots masked in every form."""
    from swarmscale.policy.graph import PAD, complete_neighbours, padded_to_edge_index

    torch.manual_seed(1)
    cfg = ModelConfig(aggregator=aggregator, layers=2, hidden=8, head_hidden=8, dropout=0.0,
                      self_loops=self_loops, train_graph="complete", activation="tanh")
    model = GraphQNetwork(cfg).eval()
    b, n = 3, 5
    obs = torch.randn(b, n, 6)
    nbr = complete_neighbours(b, n)
    assert (nbr == PAD).sum() == b * (n - 1) and nbr[0, 0, -1] == 0  # agent 0 hears itself
    _assert_dense_equals_pyg(model, obs, nbr, padded_to_edge_index)
