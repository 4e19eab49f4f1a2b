"""The generic fused learning step: equals autograd + torch Adam, compiled stays close, no fallback.

Every aggregator goes through the same step, so every test here is
parametrised over :data:`AGGREGATORS`. Compiling costs an inductor compile per
aggregator: ``gat``, ``gcn`` and ``max`` compile by default, all seven with
``SWARMSCALE_FULL_TEST=1``.
"""

import copy
import os

import pytest
import torch
from torch_geometric.nn import GATConv

from swarmscale.config import AGGREGATORS, ModelConfig, validate_config
from swarmscale.learn.inductor import ShapeCompiled
from swarmscale.learn.optim import flatten_parameters
from swarmscale.learn.step import SeedLearner, init_parameters, td_loss
from swarmscale.learn.train import Trainer
from swarmscale.policy.dense import NoDenseFormError, dense_q
from swarmscale.policy.graph import knn_neighbours
from swarmscale.policy.model import GraphQNetwork

FULL = os.environ.get("SWARMSCALE_FULL_TEST") == "1"
COMPILED = AGGREGATORS if FULL else ("gat", "gcn", "max")


def _cfg(aggregator="gat", layers=1, dropout=0.2, **over):
    return ModelConfig(aggregator=aggregator, layers=layers, dropout=dropout, k=3, **over)


def _batches(steps, b=6, n=7, k=3, seed=0):
    gen = torch.Generator().manual_seed(seed)
    obs = torch.randn(steps, b, n, 6, generator=gen)
    nbr = knn_neighbours(obs[..., :2].reshape(-1, n, 2), k).view(steps, b, n, -1)
    actions = torch.randint(0, 9, (steps, b, n), generator=gen)
    y = torch.randn(steps, b, n, generator=gen)
    return obs, nbr, actions, y


def _reference_run(cfg, seed, steps, clip, uniforms):
    """dense forward + autograd + clip_grad_norm_ + torch.optim.Adam, the textbook step."""
    net = GraphQNetwork(cfg).train()
    with torch.no_grad():
        for p, v in zip(net.parameters(), init_parameters(net, seed).split(
                [p.numel() for p in net.parameters()]), strict=True):
            p.copy_(v.view_as(p))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, foreach=False)
    obs, nbr, actions, y = _batches(steps)
    losses = []
    for s in range(steps):
        masks = None
        if uniforms is not None:
            masks = [(u[s, 0] >= cfg.dropout).float().div(1 - cfg.dropout) for u in uniforms]
        opt.zero_grad()
        loss = td_loss(dense_q(net, obs[s], nbr[s], masks), actions[s], y[s])
        loss.backward()
        if clip is not None:
            torch.nn.utils.clip_grad_norm_(net.parameters(), clip)
        opt.step()
        losses.append(loss.detach())
    return torch.stack(losses), flatten_parameters(net)


def _learner_run(cfg, seed, steps, clip, compile=False, uniform_seed=5, b=6, n=7,
                 compact=True):
    """``compact``: indices as the replay stores them (int16, int8), else as it samples them."""
    net = GraphQNetwork(cfg)
    learner = SeedLearner(net, init_parameters(net, seed).unsqueeze(0), lr=1e-3,
                          grad_clip=clip, compile=compile)
    obs, nbr, actions, y = _batches(steps, b=b, n=n, k=cfg.k)
    if compact:
        nbr, actions = nbr.to(torch.int16), actions.to(torch.int8)
    gen = torch.Generator().manual_seed(uniform_seed)
    uniforms = learner.draw_uniforms(steps, *obs.shape[1:3], [gen])
    losses = [learner.step(obs[s, None], nbr[s, None], actions[s, None], y[s, None],
                           None if uniforms is None else [u[s] for u in uniforms])[0]
              for s in range(steps)]
    return torch.stack(losses), learner, uniforms


@pytest.mark.parametrize("aggregator", AGGREGATORS)
@pytest.mark.parametrize("layers", [1, 2, 3])
@pytest.mark.parametrize("clip", [None, 0.05])
def test_eager_step_equals_autograd_and_torch_adam_bitwise(aggregator, layers, clip):
    """12 steps, same dropout masks: the generic step IS the textbook step, bit for bit.

    With ``clip`` 0.05 the clipping is active at every step (gradient norms are ~1 here).
    """
    cfg = _cfg(aggregator, layers)
    losses, learner, uniforms = _learner_run(cfg, seed=0, steps=12, clip=clip)
    ref_losses, ref_flat = _reference_run(cfg, 0, 12, clip, uniforms)
    assert torch.equal(losses, ref_losses)
    assert torch.equal(learner.online[0], ref_flat)
    assert not torch.equal(ref_flat, init_parameters(GraphQNetwork(cfg), 0))  # it did learn
    if clip is not None:  # the clip was active: the unclipped run ends elsewhere
        assert not torch.equal(ref_flat, _reference_run(cfg, 0, 12, None, uniforms)[1])


@pytest.mark.parametrize("aggregator", ["gat", "gcn", "max", "none"])
@pytest.mark.parametrize("self_loops", [True, False])
@pytest.mark.parametrize("activation", ["relu", "tanh", "elu"])
def test_eager_step_equals_reference_any_activation_and_self_loops(aggregator, self_loops,
                                                                   activation):
    """With active clipping, every activation and self-loop setting, K = 2: bitwise.

    The step takes the norm of the per-parameter norms of its flat gradient,
    as ``clip_grad_norm_`` does over the parameters, so even that is bitwise.
    """
    cfg = _cfg(aggregator, 2, self_loops=self_loops, activation=activation)
    losses, learner, uniforms = _learner_run(cfg, seed=1, steps=12, clip=0.05)
    ref_losses, ref_flat = _reference_run(cfg, 1, 12, 0.05, uniforms)
    assert torch.equal(losses, ref_losses)
    assert torch.equal(learner.online[0], ref_flat)


def test_seeds_in_one_learner_equal_each_seed_alone():
    """vmap over seeds: seed s's step inside a 3-seed learner equals its 1-seed learner."""
    cfg = _cfg("gat", 2)
    net = GraphQNetwork(cfg)
    seeds = [4, 0, 9]
    together = SeedLearner(net, torch.stack([init_parameters(net, s) for s in seeds]), lr=1e-3)
    alone = [SeedLearner(net, init_parameters(net, s)[None], lr=1e-3) for s in seeds]
    obs, nbr, actions, y = _batches(5)
    gens = [torch.Generator().manual_seed(s) for s in seeds]
    uni = together.draw_uniforms(5, 6, 7, gens)
    uni_alone = [a.draw_uniforms(5, 6, 7, [torch.Generator().manual_seed(s)])
                 for a, s in zip(alone, seeds, strict=True)]
    def stack(x, t):  # the same batch for every seed
        return x[t].expand(3, *x.shape[1:])

    for t in range(5):
        loss = together.step(stack(obs, t), stack(nbr, t), stack(actions, t), stack(y, t),
                             [u[t] for u in uni])
        for i, a in enumerate(alone):
            one = a.step(obs[t, None], nbr[t, None], actions[t, None], y[t, None],
                         [u[t] for u in uni_alone[i]])
            assert torch.equal(loss[i], one[0])
    for i, a in enumerate(alone):
        assert torch.equal(together.online[i], a.online[0])


def test_q_values_equal_dense_q_of_each_seed():
    cfg = _cfg("sage", 2)
    net = GraphQNetwork(cfg)
    flat = torch.stack([init_parameters(net, s) for s in (0, 1)])
    learner = SeedLearner(net, flat, lr=1e-3)
    obs, nbr, _, _ = _batches(2, b=5, n=9)
    q = learner.q_values(learner.online, obs, nbr)
    assert q.shape == (2, 5, 9, 9)
    for s in (0, 1):
        ref = GraphQNetwork(cfg).eval()
        ref.load_state_dict(learner.state_dict(learner.online, s))
        assert torch.equal(q[s], dense_q(ref, obs[s], nbr[s]))


def test_uniforms_only_with_dropout_and_per_seed():
    net = GraphQNetwork(_cfg(dropout=0.0))
    learner = SeedLearner(net, init_parameters(net, 0)[None], lr=1e-3)
    assert learner.draw_uniforms(3, 4, 5, [torch.Generator()]) is None
    obs, nbr, actions, y = _batches(1)
    with pytest.raises(ValueError, match="uniforms"):
        learner.step(obs, nbr, actions, y, [torch.rand(1, 6, 7, 32)])


def _compiled_against_eager(cfg, clip, b=6, n=7, q_b=6, compact=True):
    """40 steps eager, compiled, compiled again: losses, weights and a Q forward of each."""
    runs = []
    for compile_ in (False, True, True):
        losses, learner, _ = _learner_run(cfg, seed=2, steps=40, clip=clip, compile=compile_,
                                          b=b, n=n, compact=compact)
        obs, nbr, _, _ = _batches(1, b=q_b, n=n, k=cfg.k)
        q = learner.q_values(learner.online, obs, nbr)
        runs.append((losses, learner.online.clone(), q))
    (l_e, p_e, q_e), (l_c, p_c, q_c), (l_c2, p_c2, q_c2) = runs
    torch.testing.assert_close(l_c, l_e, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(p_c, p_e, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(q_c, q_e, atol=1e-5, rtol=1e-4)
    assert torch.equal(l_c, l_c2) and torch.equal(p_c, p_c2) and torch.equal(q_c, q_c2)


@pytest.mark.slow
@pytest.mark.parametrize(("aggregator", "layers"),
                         [(a, 1) for a in COMPILED if a != "gat"] + [("gat", 3)])
def test_compiled_step_stays_close_to_eager_and_is_deterministic(aggregator, layers):
    """Inductor's graph: the eager maths up to float rounding over 40 steps, same on rerun.

    With gradient clipping and dropout 0.2 (both paths of the step). One-layer GAT,
    the paper's model, is the next test's, at the paper's settings.
    """
    _compiled_against_eager(_cfg(aggregator, layers), clip=1.0)


@pytest.mark.slow
def test_the_paper_model_s_compiled_step_stays_close_to_eager(smoke_graphs):
    """As above for the graphs the smoke run's k = 3 ablation compiles and trains with.

    The paper's model and learning step (one GAT layer, dropout 0.1, no clipping) at
    k = 3, on its shapes and index dtypes: batches of 32 swarms of N = 10 as the
    replay samples them (int64), the acting forward of 4 episodes. Inductor loads
    both graphs from its cache when the session has built the smoke run
    (``smoke_graphs``), so the check costs no compilation of its own.
    """
    _compiled_against_eager(_cfg("gat", 1, dropout=0.1), clip=None, b=32, n=10, q_b=4,
                            compact=False)


def test_paper_config_and_every_aggregator_take_the_compiled_path(paper_config):
    """No silent fallback: the paper's run and every aggregator get the compiled dense step."""
    study = validate_config(paper_config())
    paper = study.run("go_to_position", "dgql", 0)
    assert paper.train.compile and paper.train.backend == "dense"
    runs = [paper] + [study.run("go_to_position", v, 0)
                      for v in ("gcn", "sage", "mean", "max", "sum", "mlp", "layers3")]
    assert {r.model.aggregator for r in runs} == set(AGGREGATORS)
    for run in runs:
        learner = Trainer(run).learner
        assert learner.compiled and learner.backend == "dense", run.variant
        assert isinstance(learner._update, ShapeCompiled), run.variant
        assert isinstance(learner._q, ShapeCompiled), run.variant


class _OtherGAT(GATConv):
    """A layer type with no dense form (a future registry entry)."""


def _without_dense_form():
    net = GraphQNetwork(_cfg("gat", 1))
    old = net.convs[0]
    net.convs[0] = _OtherGAT(old.in_channels, old.out_channels, heads=1)
    return net


def test_no_dense_form_is_an_error_naming_the_aggregator_when_compiling():
    net = _without_dense_form()
    with pytest.raises(NoDenseFormError, match="aggregator 'gat'.*train.compile: false"):
        SeedLearner(net, flatten_parameters(net)[None], lr=1e-3, compile=True)


def test_no_dense_form_trains_eagerly_through_pyg():
    net = _without_dense_form()
    learner = SeedLearner(net, torch.stack([flatten_parameters(net)] * 2), lr=1e-3)
    assert learner.backend == "pyg" and not learner.compiled
    obs, nbr, actions, y = _batches(1)
    loss = learner.step(obs.expand(2, -1, -1, -1, -1)[:, 0], nbr.expand(2, -1, -1, -1, -1)[:, 0],
                        actions.expand(2, -1, -1, -1)[:, 0], y.expand(2, -1, -1, -1)[:, 0],
                        [torch.rand(2, 6, 7, 32)])
    assert loss.shape == (2,) and torch.isfinite(loss).all()


def test_pyg_backend_equals_dense_backend():
    """The PyG layers (reference) and the dense forms take the same step (same masks)."""
    cfg = _cfg("gcn", 2)
    net = GraphQNetwork(cfg)
    init = init_parameters(net, 0)[None]
    a = SeedLearner(net, init, lr=1e-3)
    b = SeedLearner(copy.deepcopy(net), init, lr=1e-3, backend="pyg")
    obs, nbr, actions, y = _batches(4)
    uni = a.draw_uniforms(4, 6, 7, [torch.Generator().manual_seed(0)])
    for s in range(4):
        args = (obs[s, None], nbr[s, None], actions[s, None], y[s, None], [u[s] for u in uni])
        torch.testing.assert_close(a.step(*args), b.step(*args), atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(a.online, b.online, atol=1e-6, rtol=1e-5)
    with pytest.raises(ValueError, match="pyg runs eager only"):
        SeedLearner(net, init, lr=1e-3, backend="pyg", compile=True)


def test_attention_dropout_is_no_dense_form_and_active_in_the_pyg_loss():
    """A GAT with attention dropout: an error when compiling; eager, PyG trains it with it on."""
    net = GraphQNetwork(_cfg("gat", 1))
    net.convs[0].dropout = 0.5
    with pytest.raises(NoDenseFormError, match="attention dropout"):
        SeedLearner(net, flatten_parameters(net)[None], lr=1e-3, compile=True)
    learner = SeedLearner(net, flatten_parameters(net)[None], lr=0.0)
    assert learner.backend == "pyg"
    obs, nbr, actions, y = _batches(1)
    ones = [torch.ones(1, 6, 7, 32)]  # keep every unit: only attention dropout is random
    losses = {float(learner.step(obs, nbr, actions, y, ones)[0]) for _ in range(4)}
    assert len(losses) > 1  # attention dropout drew masks in the loss
    q = [learner.q_values(learner.online, obs[0, None], nbr[0, None]) for _ in range(2)]
    assert torch.equal(q[0], q[1])  # and none when acting
