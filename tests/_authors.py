"""A module of the authors' published layout, built by hand from PyG parts, and files of it.

The layout (facts of the authors' code, issue 26): conv1 = GATConv(7, 32,
add_self_loops=False, bias=True), tanh, lin1 = Linear(32, 32), ReLU,
lin2 = Linear(32, 9). The tests compare the suite's import of such a state
dict with this module; the workflow tests write directories of such files.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn
from torch_geometric.nn import GATConv

from swarmscale.config import AUTHORS_FILES


class AuthorsLayoutNet(nn.Module):
    """Q(x, edge_index) of the authors' network, parameters named as in their state dict."""

    def __init__(self, n_in: int = 7, hidden: int = 32, n_actions: int = 9):
        super().__init__()
        self.conv1 = GATConv(n_in, hidden, add_self_loops=False, bias=True)
        self.lin1 = nn.Linear(hidden, hidden)
        self.lin2 = nn.Linear(hidden, n_actions)

    def forward(self, x, edge_index):
        h = torch.tanh(self.conv1(x, edge_index))
        return self.lin2(torch.relu(self.lin1(h)))


def authors_state_dict(seed: int, **kwargs) -> dict[str, torch.Tensor]:
    """The state dict of an :class:`AuthorsLayoutNet` with weights from ``seed``.

    Its weights are redrawn so that the argmax depends on which neighbours an agent
    hears, as a trained policy's does: N(0, 1) everywhere but the GAT's input weight,
    N(0, 0.1^2), which keeps tanh out of saturation by the agent-index feature. On
    the authors' starts at N = 10 and 12 the tie order then changes the first
    actions in about a quarter of the episodes (33 of 128 for seeds 0..3).
    """
    torch.manual_seed(seed)
    net = AuthorsLayoutNet(**kwargs)
    with torch.no_grad():
        for p in net.parameters():
            p.normal_(0.0, 1.0)
        net.conv1.lin.weight.normal_(0.0, 0.1)
    return net.state_dict()


def write_authors_dir(directory: Path, seeds, tasks=tuple(AUTHORS_FILES)) -> Path:
    """A directory of published files in the authors' names, one per task and seed."""
    directory.mkdir(parents=True, exist_ok=True)
    for t, task in enumerate(tasks):
        for seed in seeds:
            name = AUTHORS_FILES[task].replace("{seed}", str(seed))
            torch.save(authors_state_dict(1000 * t + seed), directory / name)
    return directory
