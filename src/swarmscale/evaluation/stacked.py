"""The trained networks of several seeds acting in one forward (Algorithm 2, seed-stacked).

An evaluation job plays every seed of a (task, variant) at a size N in one VMAS
batch: seed ``s`` owns environments ``s * E .. (s + 1) * E - 1``. Today's
per-agent execution (:class:`swarmscale.policy.execute.DecentralisedPolicy`)
would call each seed's network on its block in turn; :class:`StackedPolicy`
acts for all blocks at once:

1. every agent of every environment senses its ``kk = min(k, N - 1)`` nearest
   agents (:func:`swarmscale.policy.graph.knn_neighbours`, the rule of
   training and of Algorithm 2, one call over all ``S * E`` environments);
2. each seed's network computes every agent's Q-values from the agent's own
   observation and the messages of its neighbours only, through the dense
   k-NN form of the layers (:func:`swarmscale.policy.dense.dense_q`: agent
   ``i``'s row gathers ``h_j`` for ``j`` in ``N(i)`` and nothing else, round
   after round), ``vmap``-ed over the seeds;
3. every agent takes its greedy action.

The forward is the learner's own, :meth:`swarmscale.learn.step.SeedLearner.q_values`
on the seeds' weights, eager: the same function that greedy validation uses
to choose the checkpoint, so there is one seed-stacking mechanism in the
package, not two. It is not compiled: inductor compiles once per input
shape, i.e. once per swarm size of a job, which on a cold cache costs more
than the forward saves (docs/PERFORMANCE.md).

Guarantees, tested in ``tests/evaluation/test_stacked.py``:

* a seed's actions do not depend on which seeds share the forward, bitwise,
  at the one torch thread every job uses (``vmap`` runs each seed's
  arithmetic as its own batch entry);
* the actions are those of :class:`~swarmscale.policy.execute.DecentralisedPolicy`
  (the per-agent ego-graph execution through the PyG layers), for every
  aggregator and depth. The two sum the same terms in another order, so a
  Q-value may differ in its last bits; an action can only differ where two
  actions' Q-values tie to within that, which the test inputs never reach
  (docs/PERFORMANCE.md counts it on the paper study's trained policies).

:meth:`StackedPolicy.of` returns None for policies it cannot stack (a
baseline, the authors' test graph, networks of different architectures); the
evaluation then steps them block by block as before.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import torch
from torch import Tensor

from swarmscale.learn.optim import flatten_parameters, parameter_layout
from swarmscale.learn.step import SeedLearner
from swarmscale.policy.dense import has_dense_form
from swarmscale.policy.execute import DecentralisedPolicy
from swarmscale.policy.graph import knn_neighbours
from swarmscale.policy.model import GraphQNetwork

log = logging.getLogger(__name__)

__all__ = ["StackedPolicy"]


class StackedPolicy:
    """Greedy decentralised actions of S networks of one architecture, one forward per step.

    Args:
        models: One trained network per seed, in block order; same architecture.

    Raises:
        ValueError: No models, or models of different architectures.

    Attributes:
        seeds: The number of stacked networks S.
    """

    def __init__(self, models: Sequence[GraphQNetwork]):
        if not models:
            raise ValueError("models: need at least one network")
        cfgs = {m.cfg for m in models}
        layouts = {parameter_layout(m) for m in models}
        if len(cfgs) != 1 or len(layouts) != 1:
            raise ValueError("models: every stacked network needs the same architecture")
        self.seeds = len(models)
        flat = torch.stack([flatten_parameters(m) for m in models])
        # only q_values is used: an eager forward, no gradient step (lr is never applied)
        self.learner = SeedLearner(models[0], flat, lr=0.0, compile=False)

    @classmethod
    def of(cls, policies: Sequence[object]) -> StackedPolicy | None:
        """A stack of these per-seed policies, or None where they cannot share a forward.

        Stackable: every policy a :class:`DecentralisedPolicy` (Algorithm 2 on
        the k-NN graph) whose network has a dense form, all of one architecture.
        """
        if not policies or any(type(p) is not DecentralisedPolicy for p in policies):
            return None
        models = [p.model for p in policies]  # type: ignore[attr-defined]
        if len({m.cfg for m in models}) != 1 or not has_dense_form(models[0]):
            log.info("policies not stackable (architectures differ or no dense form); "
                     "acting block by block")
            return None
        return cls(models)

    @torch.no_grad()
    def act(self, obs: Tensor, k: int) -> Tensor:
        """Greedy actions of every agent of every seed's block.

        Args:
            obs: Local observations of ``S`` blocks of ``E`` environments, block
                ``s`` acted on by network ``s``.
            k: Neighbours per agent.

        Shapes:
            obs: (S * E, N, n_obs) -> actions (S * E, N) int64

        Raises:
            ValueError: If the batch does not split into S equal blocks.
        """
        total, n, d = obs.shape
        if total % self.seeds:
            raise ValueError(f"obs: {total} environments do not split into {self.seeds} blocks")
        e = total // self.seeds
        nbr = knn_neighbours(obs[..., :2], k)  # (S * E, N, kk): row i is agent i's own sensing
        q = self.learner.q_values(self.learner.online, obs.reshape(self.seeds, e, n, d),
                                  nbr.reshape(self.seeds, e, n, -1))
        return q.argmax(dim=-1).reshape(total, n)
