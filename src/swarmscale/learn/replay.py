"""Tensor replay buffer of whole-swarm transitions (the ``B`` of Algorithm 1).

One transition is one environment step of one swarm:
``(o_t (N, 6), a_t (N,), r_t (N,), o_{t+1} (N, 6), G_t, G_{t+1})`` where the
graphs are stored compactly as k-NN neighbour indices ``(N, kk)`` (int16),
exactly the ones the agents used when acting, so nothing is rebuilt when a
batch is sampled.

Scale-aware training (N varies per episode batch) keeps **one ring per swarm
size N** inside one buffer: a sampled batch is drawn from a single size, so
the learning step stays dense (no padding, no masks). Capacity counts whole
swarm transitions over all sizes together; when it is full the oldest
transition overall is evicted (global FIFO, as one ring would). A batch first
picks a size with probability proportional to its number of stored
transitions (i.e. it picks a uniformly random stored transition and uses its
size), then draws ``batch_size`` indices uniformly, with replacement, within
that size. With one size (the paper) this is plain uniform sampling.

Seeds: a buffer holds the replays of ``seeds`` training seeds side by side
(a leading seed axis on every stored tensor), for a job that trains several
seeds at once. Seed ``s`` only ever sees its own transitions, and its batches
are drawn from its own generator with the same calls as in a one-seed buffer,
so a seed's samples do not depend on the other seeds of the job. Several
swarm sizes (scale-aware training) need one seed per buffer: each seed draws
its own sizes, so their batches would not stack.

Memory: storage grows geometrically (doubling from ``initial``) up to
``min(capacity, reserve)`` transitions per size, so a 100k-transition run
with N = 10 allocates about 55 MB per seed, not the 1e6-transition capacity.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor

__all__ = ["ReplayBatch", "ReplayBuffer"]

_BATCH_FIELDS = ("obs", "actions", "rewards", "next_obs", "nbr", "next_nbr")


@dataclass
class ReplayBatch:
    """A sampled batch of transitions of one swarm size (leading dims ``...``).

    :meth:`ReplayBuffer.sample_many` returns leading dims ``(count, S, batch)``.

    Shapes:
        obs, next_obs: (..., N, 6) float32; actions: (..., N) int64;
        rewards: (..., N) float32; nbr, next_nbr: (..., N, kk) int64
    """

    obs: Tensor
    actions: Tensor
    rewards: Tensor
    next_obs: Tensor
    nbr: Tensor
    next_nbr: Tensor

    @property
    def n_agents(self) -> int:
        """Swarm size N of the batch."""
        return int(self.obs.shape[-2])


class _Ring:
    """Storage of one swarm size: a growable ring of transitions."""

    FIELDS = ("obs", "actions", "rewards", "next_obs", "nbr", "next_nbr", "stamp")

    def __init__(self, seeds: int, n: int, n_obs: int, kk: int, initial: int, limit: int):
        self.seeds, self.n, self.n_obs, self.kk = seeds, n, n_obs, kk
        self.limit = limit
        self.alloc = 0
        self.start = 0  # slot of the oldest transition
        self.size = 0
        self.data: dict[str, Tensor] = {}
        self._grow(min(initial, limit))

    def _empty(self, cap: int) -> dict[str, Tensor]:
        s, n, d, kk = self.seeds, self.n, self.n_obs, self.kk
        return {
            "obs": torch.zeros(s, cap, n, d),
            "actions": torch.zeros(s, cap, n, dtype=torch.int8),
            "rewards": torch.zeros(s, cap, n),
            "next_obs": torch.zeros(s, cap, n, d),
            "nbr": torch.zeros(s, cap, n, kk, dtype=torch.int16),
            "next_nbr": torch.zeros(s, cap, n, kk, dtype=torch.int16),
            "stamp": torch.zeros(cap, dtype=torch.int64),
        }

    def _grow(self, cap: int) -> None:
        new = self._empty(cap)
        if self.size:
            order = (self.start + torch.arange(self.size)) % self.alloc
            new["stamp"][: self.size] = self.data["stamp"][order]
            for key in _BATCH_FIELDS:
                new[key][:, : self.size] = self.data[key][:, order]
        self.data, self.alloc, self.start = new, cap, 0

    def oldest_stamp(self) -> int:
        return int(self.data["stamp"][self.start]) if self.size else 2**62

    def pop_oldest(self) -> None:
        self.start = (self.start + 1) % self.alloc
        self.size -= 1

    def push(self, items: dict[str, Tensor], stamps: Tensor) -> None:
        m = stamps.shape[0]
        if self.size + m > self.alloc:
            cap = self.alloc
            while cap < self.size + m:
                cap *= 2
            self._grow(min(cap, self.limit))
        slots = (self.start + self.size + torch.arange(m)) % self.alloc
        for key, value in items.items():
            self.data[key][:, slots] = value.to(self.data[key].dtype)
        self.data["stamp"][slots] = stamps
        self.size += m

    def slots(self, idx: Tensor) -> Tensor:
        return (self.start + idx) % self.alloc


class ReplayBuffer:
    """FIFO replay of whole-swarm transitions, one ring per swarm size, one replay per seed.

    Args:
        capacity: Maximum number of stored swarm transitions per seed (all sizes together).
        n_obs: Observation width per agent.
        reserve: Expected total transitions of the run per seed (allocation never
            exceeds ``min(capacity, reserve)`` per size); ``None`` = ``capacity``.
        initial: First allocation per size (doubles as it fills).
        seeds: Number S of seeds stored side by side.
    """

    def __init__(
        self, capacity: int, n_obs: int = 6, reserve: int | None = None, initial: int = 1024,
        seeds: int = 1,
    ):
        if capacity < 1:
            raise ValueError(f"capacity: must be >= 1, got {capacity}")
        if seeds < 1:
            raise ValueError(f"seeds: must be >= 1, got {seeds}")
        self.capacity = int(capacity)
        self.n_obs = n_obs
        self.seeds = int(seeds)
        self.limit = min(self.capacity, int(reserve)) if reserve is not None else self.capacity
        self.limit = max(self.limit, 1)
        self.initial = max(1, int(initial))
        self.rings: dict[int, _Ring] = {}
        self._stamp = 0

    def __len__(self) -> int:
        """Stored transitions per seed (every seed stores the same number)."""
        return sum(r.size for r in self.rings.values())

    def sizes(self) -> dict[int, int]:
        """Stored transitions per swarm size N (per seed)."""
        return {n: r.size for n, r in sorted(self.rings.items())}

    def add(
        self, obs: Tensor, actions: Tensor, rewards: Tensor, next_obs: Tensor,
        nbr: Tensor, next_nbr: Tensor,
    ) -> None:
        """Store one transition per environment of a VMAS batch, for every seed.

        Shapes:
            obs, next_obs: (S, B, N, 6); actions: (S, B, N) int; rewards: (S, B, N);
            nbr, next_nbr: (S, B, N, kk) int (indices within the swarm)
        """
        s, b, n, _ = obs.shape
        kk = nbr.shape[-1]
        if s != self.seeds:
            raise ValueError(f"add: {s} seeds given, the buffer stores {self.seeds}")
        if b > self.limit:
            raise ValueError(f"add: {b} transitions exceed the capacity {self.limit}")
        if n not in self.rings:
            if self.rings and self.seeds > 1:
                raise ValueError("add: several swarm sizes need one seed per buffer")
            self.rings[n] = _Ring(self.seeds, n, self.n_obs, kk, self.initial, self.limit)
        ring = self.rings[n]
        if ring.kk != kk:
            raise ValueError(f"add: neighbour width {kk} != {ring.kk} stored for N={n}")
        while len(self) + b > self.capacity:  # global FIFO eviction
            min(self.rings.values(), key=_Ring.oldest_stamp).pop_oldest()
        for _ in range(ring.size + b - ring.limit):
            ring.pop_oldest()  # this size's ring is at its allocation limit (reserve)
        stamps = torch.arange(self._stamp, self._stamp + b)
        self._stamp += b
        ring.push(
            {"obs": obs, "actions": actions, "rewards": rewards, "next_obs": next_obs,
             "nbr": nbr, "next_nbr": next_nbr},
            stamps,
        )

    def sample_many(
        self, count: int, batch_size: int, generators: Sequence[torch.Generator]
    ) -> list[ReplayBatch]:
        """Draw ``count`` independent batches per seed at once, stacked per swarm size.

        Each batch picks its size with probability proportional to the stored
        transitions of that size, then its ``batch_size`` transitions
        uniformly with replacement within that size. Batches of the same size
        are stacked into one block (ascending N), so a caller can process
        them with one gather (and one target forward). Seed ``s`` draws
        everything from ``generators[s]``.

        Args:
            count: Number of batches per seed.
            batch_size: Transitions per batch.
            generators: One per seed, the only source of randomness.

        Shapes:
            output: blocks with leading dimensions (count_N, S, batch_size),
            sum count_N = count
        """
        if len(self) == 0:
            raise ValueError("sample: the replay buffer is empty")
        if len(generators) != self.seeds:
            raise ValueError(f"generators: need one per seed ({self.seeds}), got {len(generators)}")
        sizes = sorted(n for n, r in self.rings.items() if r.size)
        if len(sizes) == 1:
            per_size = {sizes[0]: count}
        else:  # one seed (add() refuses several sizes for several seeds)
            counts = torch.tensor([self.rings[n].size for n in sizes], dtype=torch.float64)
            pick = torch.multinomial(counts, count, replacement=True, generator=generators[0])
            per_size = {n: int((pick == i).sum()) for i, n in enumerate(sizes)}
        out: list[ReplayBatch] = []
        for n, c in per_size.items():
            if c == 0:
                continue
            ring = self.rings[n]
            idx = torch.stack([torch.randint(ring.size, (c * batch_size,), generator=g)
                               for g in generators])  # (S, c * batch)
            rows = ring.slots(idx) + (torch.arange(self.seeds) * ring.alloc).view(-1, 1)
            rows = rows.view(self.seeds, c, batch_size).transpose(0, 1).reshape(-1)
            parts = []
            for key in _BATCH_FIELDS:
                store = ring.data[key]
                t = store.view(-1, *store.shape[2:]).index_select(0, rows)  # faster than t[rows]
                if t.dtype != torch.float32:
                    t = t.long()
                parts.append(t.view(c, self.seeds, batch_size, *t.shape[1:]))
            out.append(ReplayBatch(*parts))
        return out
