"""The fused learning step: eager equals the reference path bit for bit, compiled stays close."""

import copy

import pytest
import torch

from swarmscale.config import ModelConfig
from swarmscale.dense import GATTDStep, dense_q
from swarmscale.graph import knn_neighbours
from swarmscale.model import GraphQNetwork
from swarmscale.optim import FlatAdam, FusedGATUpdate, check_compiler, flatten_parameters


def _batches(steps, b=6, n=7, k=3, seed=0):
    gen = torch.Generator().manual_seed(seed)
    obs = torch.randn(steps, b, n, 6, generator=gen)
    nbr = knn_neighbours(obs[..., :2].reshape(-1, n, 2), k).view(steps, b, n, -1)
    actions = torch.randint(0, 9, (steps, b, n), generator=gen)
    y = torch.randn(steps, b, n, generator=gen)
    return obs, nbr, actions, y


def _pair(layers=1, dropout=0.2, seed=0):
    torch.manual_seed(seed)
    model = GraphQNetwork(ModelConfig(layers=layers, dropout=dropout, k=3)).train()
    twin = copy.deepcopy(model)
    return model, twin


@pytest.mark.parametrize("clip", [None, 0.05])
@pytest.mark.parametrize("layers", [1, 2])
def test_eager_fused_update_equals_reference_step_bitwise(clip, layers):
    """GATTDStep + clip_grad_norm_ + FlatAdam vs the one fused function, 12 steps."""
    ref_model, model = _pair(layers)
    ref_flat, flat = flatten_parameters(ref_model), flatten_parameters(model)
    ref_adam, adam = FlatAdam(ref_flat, 1e-3), FlatAdam(flat, 1e-3)
    ref_step = GATTDStep(ref_model)
    fused = FusedGATUpdate(model, flat, adam, grad_clip=clip)
    obs, nbr, actions, y = _batches(12)
    uniforms = fused.block_uniforms(12, *obs.shape[1:3])
    assert uniforms is not None and len(uniforms) == layers
    for s in range(12):
        masks = [(u[s] >= 0.2).float().div_(0.8) for u in uniforms]
        ref_loss = ref_step(obs[s], nbr[s], actions[s], y[s], masks=masks)
        if clip is not None:
            torch.nn.utils.clip_grad_norm_([ref_flat], clip)
        ref_adam.step()
        loss = fused(obs[s], nbr[s].to(torch.int16), actions[s].to(torch.int8), y[s],
                     [u[s] for u in uniforms])
        assert torch.equal(loss, ref_loss), s
        assert torch.equal(flat, ref_flat), s
    assert not torch.equal(flat, flatten_parameters(_pair(layers)[0]))  # it did learn


@pytest.mark.parametrize(("dropout", "training"), [(0.0, True), (0.3, False)])
def test_no_dropout_draws_when_inactive(dropout, training):
    model, _ = _pair(dropout=dropout)
    model.train(training)
    flat = flatten_parameters(model)
    rng = torch.get_rng_state()
    assert FusedGATUpdate(model, flat, FlatAdam(flat, 1e-3)).block_uniforms(3, 4, 5) is None
    assert torch.equal(torch.get_rng_state(), rng)  # no draw consumed


def test_q_values_match_dense_q_for_any_network_of_the_architecture():
    model, other = _pair()
    with torch.no_grad():
        for p in other.parameters():
            p.add_(0.1)
    flat, other_flat = flatten_parameters(model), flatten_parameters(other)
    fused = FusedGATUpdate(model, flat, FlatAdam(flat, 1e-3))
    obs, nbr, _, _ = _batches(1, b=5, n=9)
    other.eval()
    q = fused.q_values(other_flat.data, obs[0], nbr[0])
    assert q.shape == (5, 9, 9)
    torch.testing.assert_close(q, dense_q(other, obs[0], nbr[0]), atol=1e-6, rtol=1e-5)


def test_flat_size_mismatch_is_refused():
    model, _ = _pair()
    with pytest.raises(ValueError, match="flat does not hold exactly"):
        FusedGATUpdate(model, torch.nn.Parameter(torch.zeros(3)), FlatAdam(torch.zeros(3), 1e-3))


@pytest.mark.slow
def test_compiled_update_stays_close_to_eager_and_is_deterministic():
    """Inductor's graph: same maths as eager up to float rounding, same result on rerun."""
    runs = []
    for compile_ in (False, True, True):
        model, _ = _pair(seed=1)
        flat = flatten_parameters(model)
        fused = FusedGATUpdate(model, flat, FlatAdam(flat, 1e-3), grad_clip=1.0,
                               compile=compile_)
        obs, nbr, actions, y = _batches(40, seed=2)
        torch.manual_seed(5)
        uniforms = fused.block_uniforms(40, *obs.shape[1:3])
        losses = [fused(obs[s], nbr[s], actions[s], y[s], [u[s] for u in uniforms])
                  for s in range(40)]
        model.eval()
        q = fused.q_values(flat.data, obs[0], nbr[0])
        runs.append((torch.stack(losses), flat.detach().clone(), q))
    (l_e, p_e, q_e), (l_c, p_c, q_c), (l_c2, p_c2, q_c2) = runs
    torch.testing.assert_close(l_c, l_e, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(p_c, p_e, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(q_c, q_e, atol=1e-5, rtol=1e-4)
    assert torch.equal(l_c, l_c2) and torch.equal(p_c, p_c2) and torch.equal(q_c, q_c2)


def test_missing_compiler_is_named(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CXX", raising=False)
    with pytest.raises(RuntimeError, match="train.compile: true needs a C\\+\\+ compiler"):
        check_compiler()
    model, _ = _pair()
    flat = flatten_parameters(model)
    with pytest.raises(RuntimeError, match="train.compile: false"):
        FusedGATUpdate(model, flat, FlatAdam(flat, 1e-3), compile=True)
