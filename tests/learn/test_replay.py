"""Tensor replay buffer: storage, FIFO eviction, growth, per-size rings, sampling."""

import dataclasses

import pytest
import torch

from swarmscale.learn.replay import ReplayBatch, ReplayBuffer


def _tr(b, n, start, kk=2, seeds=1):
    """b transitions per seed whose every value encodes its global index start + i.

    Seed s's values are offset by 1000 s, so a sample shows whose replay it came from.
    """
    ids = torch.arange(start, start + b, dtype=torch.float32).view(1, b, 1)
    ids = ids + 1000 * torch.arange(seeds, dtype=torch.float32).view(seeds, 1, 1)
    obs = ids.view(seeds, b, 1, 1).expand(seeds, b, n, 6).clone()
    actions = (ids.long() % 9).expand(seeds, b, n).clone()
    rewards = -ids.expand(seeds, b, n).clone()
    next_obs = obs + 0.5
    nbr = (torch.arange(n).view(1, n, 1) + torch.arange(1, kk + 1).view(1, 1, kk)) % n
    nbr = nbr.expand(seeds, b, n, kk).clone()
    return obs, actions, rewards, next_obs, nbr, nbr.flip(-1)


def _sample(buf, batch_size, generator):
    """One batch of a one-seed buffer: ``sample_many`` with count 1, leading dims dropped."""
    (block,) = buf.sample_many(1, batch_size, [generator])
    return ReplayBatch(*(getattr(block, f.name)[0, 0] for f in dataclasses.fields(block)))


def _nbytes(buf):
    """Bytes allocated by the buffer's storage tensors."""
    return sum(t.numel() * t.element_size() for r in buf.rings.values() for t in r.data.values())


def test_add_and_sample_values():
    buf = ReplayBuffer(100)
    buf.add(*_tr(3, 4, 0))
    buf.add(*_tr(3, 4, 3))
    assert len(buf) == 6 and buf.sizes() == {4: 6}
    batch = _sample(buf, 64, torch.Generator().manual_seed(0))
    assert batch.obs.shape == (64, 4, 6) and batch.actions.dtype == torch.int64
    assert batch.nbr.shape == (64, 4, 2) and batch.nbr.dtype == torch.int64
    ids = batch.obs[:, 0, 0]
    assert set(ids.long().tolist()) <= set(range(6))
    # every field of a sampled row belongs to the same transition
    assert torch.equal(batch.rewards[:, 0], -ids)
    assert torch.equal(batch.actions[:, 0], ids.long() % 9)
    assert torch.equal(batch.next_obs[:, 0, 0], ids + 0.5)
    assert torch.equal(batch.next_nbr, batch.nbr.flip(-1))
    assert torch.equal(batch.nbr[0], torch.tensor([[1, 2], [2, 3], [3, 0], [0, 1]]))


def test_sampling_is_reproducible_and_uniform():
    buf = ReplayBuffer(100)
    buf.add(*_tr(10, 3, 0))
    a = _sample(buf, 32, torch.Generator().manual_seed(5))
    b = _sample(buf, 32, torch.Generator().manual_seed(5))
    assert torch.equal(a.obs, b.obs)
    big = buf.sample_many(100, 100, [torch.Generator().manual_seed(1)])[0]
    counts = torch.bincount(big.obs[..., 0, 0].reshape(-1).long(), minlength=10)
    assert counts.min() > 850 and counts.max() < 1150  # 1000 expected each


def test_fifo_eviction_at_capacity():
    buf = ReplayBuffer(5, initial=2)
    for start in range(0, 8, 2):
        buf.add(*_tr(2, 3, start))
    assert len(buf) == 5
    batch = buf.sample_many(50, 20, [torch.Generator().manual_seed(0)])[0]
    assert set(batch.obs[..., 0, 0].reshape(-1).long().tolist()) == {3, 4, 5, 6, 7}


def test_growth_allocates_only_what_is_filled():
    buf = ReplayBuffer(1_000_000, reserve=3000, initial=16)
    buf.add(*_tr(10, 10, 0, kk=5))
    small = _nbytes(buf)
    assert small < 16 * 10 * (6 * 4 * 2 + 4 + 1 + 5 * 2 * 2) + 16 * 8 + 1
    for s in range(10, 3000, 10):
        buf.add(*_tr(10, 10, s, kk=5))
    assert buf.rings[10].alloc == 3000  # capped by the reserve, not 1e6
    # the oldest survive growth in order
    batch = buf.sample_many(10, 5000, [torch.Generator().manual_seed(0)])[0]
    assert set(batch.obs[..., 0, 0].reshape(-1).long().tolist()) == set(range(3000))


def test_per_size_rings_and_global_fifo():
    buf = ReplayBuffer(6)
    buf.add(*_tr(3, 4, 0))
    buf.add(*_tr(3, 7, 3))
    assert buf.sizes() == {4: 3, 7: 3}
    buf.add(*_tr(2, 7, 6))  # evicts the two oldest overall: 0 and 1 (size 4)
    assert buf.sizes() == {4: 1, 7: 5}
    blocks = buf.sample_many(200, 8, [torch.Generator().manual_seed(0)])
    assert sum(b.obs.shape[0] for b in blocks) == 200
    for block in blocks:
        n = block.n_agents
        ids = set(block.obs[..., 0, 0].reshape(-1).long().tolist())
        assert ids <= ({2} if n == 4 else {3, 4, 5, 6, 7})
    counts = {b.n_agents: b.obs.shape[0] for b in blocks}
    assert counts[7] > counts[4]  # sizes picked in proportion to their transitions


def test_bad_use_raises():
    buf = ReplayBuffer(4)
    with pytest.raises(ValueError, match="empty"):
        _sample(buf, 2, torch.Generator())
    with pytest.raises(ValueError, match="capacity"):
        buf.add(*_tr(5, 3, 0))
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0)


def test_seed_axis_keeps_replays_apart_and_samples_each_as_alone():
    together = ReplayBuffer(100, seeds=3)
    alone = ReplayBuffer(100)
    for start in (0, 4):
        together.add(*_tr(4, 5, start, seeds=3))
        one = [t[2:3] for t in _tr(4, 5, start, seeds=3)]  # seed 2's transitions alone
        alone.add(*one)
    assert len(together) == 8 and together.sizes() == {5: 8}
    gens = [torch.Generator().manual_seed(s) for s in (7, 8, 9)]
    (block,) = together.sample_many(6, 4, gens)
    assert block.obs.shape == (6, 3, 4, 5, 6) and block.nbr.shape == (6, 3, 4, 5, 2)
    ids = block.obs[..., 0, 0]  # (count, S, batch)
    for s in range(3):
        got = set((ids[:, s] - 1000 * s).long().reshape(-1).tolist())
        assert got <= set(range(8)), s  # seed s only ever sees its own transitions
    (solo,) = alone.sample_many(6, 4, [torch.Generator().manual_seed(9)])
    for f in ("obs", "actions", "rewards", "next_obs", "nbr", "next_nbr"):
        assert torch.equal(getattr(block, f)[:, 2], getattr(solo, f)[:, 0]), f


def test_seed_axis_refuses_several_sizes_and_wrong_generator_counts():
    buf = ReplayBuffer(100, seeds=2)
    buf.add(*_tr(2, 4, 0, seeds=2))
    with pytest.raises(ValueError, match="several swarm sizes need one seed per buffer"):
        buf.add(*_tr(2, 5, 2, seeds=2))
    with pytest.raises(ValueError, match="3 seeds given"):
        buf.add(*_tr(2, 4, 2, seeds=3))
    with pytest.raises(ValueError, match="one per seed"):
        buf.sample_many(1, 2, [torch.Generator()])
