import pytest
import torch

from swarmscale.policy.graph import knn_edge_index, knn_neighbours


def test_tiny_line_graph_exact():
    # agents on a line at x = 0, 1, 3, 6: nearest other agents by hand
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [6.0, 0.0]]])
    nbr = knn_neighbours(pos, 2)
    assert nbr[0].tolist() == [[1, 2], [0, 2], [1, 0], [2, 1]]
    ei = knn_edge_index(pos, 2)
    assert ei[:, :2].tolist() == [[1, 2], [0, 0]]  # sources -> target 0


def test_ties_break_by_lower_index():
    # agent 0 is equidistant to agents 1, 2 and 3
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]])
    assert knn_neighbours(pos, 2)[0, 0].tolist() == [1, 2]


@pytest.mark.parametrize("n,k", [(2, 5), (6, 5), (10, 5), (30, 8), (7, 1)])
def test_in_degree_and_no_cross_edges(n, k):
    b = 4
    pos = torch.rand(b, n, 2, generator=torch.Generator().manual_seed(n))
    ei = knn_edge_index(pos, k)
    kk = min(k, n - 1)
    assert ei.shape == (2, b * n * kk)
    indeg = torch.bincount(ei[1], minlength=b * n)
    assert torch.all(indeg == kk)
    batch = torch.arange(b).repeat_interleave(n)  # node b * N + i belongs to graph b
    assert torch.equal(batch[ei[0]], batch[ei[1]]), "edge crosses environments"
    assert not torch.any(ei[0] == ei[1]), "self-loop in the k-NN graph"


def test_permutation_equivariance():
    n, k = 12, 5
    pos = torch.rand(1, n, 2, generator=torch.Generator().manual_seed(3))
    perm = torch.randperm(n, generator=torch.Generator().manual_seed(4))
    ei = knn_edge_index(pos, k)
    ei_p = knn_edge_index(pos[:, perm], k)
    # new index j holds old agent perm[j]; map the permuted graph back to old labels
    back = perm[ei_p]
    as_set = lambda e: set(map(tuple, e.t().tolist()))  # noqa: E731
    assert as_set(back) == as_set(ei)


def test_deterministic():
    pos = torch.rand(3, 20, 2, generator=torch.Generator().manual_seed(0))
    assert torch.equal(knn_edge_index(pos, 5), knn_edge_index(pos.clone(), 5))


def test_bad_input():
    with pytest.raises(ValueError, match="k: must be >= 1"):
        knn_neighbours(torch.rand(1, 4, 2), 0)
    with pytest.raises(ValueError, match="at least 2 agents"):
        knn_neighbours(torch.rand(1, 1, 2), 3)
    with pytest.raises(ValueError, match=r"\(B, N, 2\)"):
        knn_neighbours(torch.rand(4, 2), 3)


def test_complete_training_graph_with_the_extra_self_edge():
    from swarmscale.policy.graph import PAD, complete_neighbours, padded_to_edge_index

    nbr = complete_neighbours(2, 4)
    assert nbr.shape == (2, 4, 4)
    assert nbr[1].tolist() == [[1, 2, 3, 0], [0, 2, 3, PAD], [0, 1, 3, PAD], [0, 1, 2, PAD]]
    e = padded_to_edge_index(nbr)
    assert e.shape == (2, 2 * (4 * 3 + 1))  # all ordered pairs i != j, plus (0, 0), per env
    pairs = set(map(tuple, e.t().tolist()))
    assert (0, 0) in pairs and (4, 4) in pairs and (1, 1) not in pairs and (5, 5) not in pairs
    with pytest.raises(ValueError, match="at least 2"):
        complete_neighbours(1, 1)


def test_authors_test_graph_by_hand():
    """Three agents on a line at x = 0, 1, 3 with k = 2 (self included, both directions)."""
    from collections import Counter

    from swarmscale.policy.graph import authors_test_edge_index

    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]])
    e = authors_test_edge_index(pos, 2)
    edges = Counter(map(tuple, e.t().tolist()))
    assert sum(edges.values()) == 2 * 3 * 2 + 1
    assert edges[(0, 0)] == 3  # a double self-loop plus the extra (0, 0)
    assert edges[(1, 1)] == 2 and edges[(2, 2)] == 2  # double self-loops
    assert edges[(1, 0)] == 2 and edges[(0, 1)] == 2 and edges[(2, 1)] == 1
    assert edges[(1, 2)] == 1 and edges[(0, 2)] == 0 and edges[(2, 0)] == 0
    indegree = Counter(dst for (_, dst), c in edges.items() for _ in range(c))
    assert [indegree[i] for i in range(3)] == [5, 5, 3]


def test_authors_test_graph_edge_count_n10_k5():
    from swarmscale.policy.graph import authors_test_edge_index

    e = authors_test_edge_index(torch.rand(3, 10, 2), 5)
    assert e.shape == (2, 3 * 101)  # 2 * N * k + 1 per environment
    assert (e // 10)[0].tolist() == (e // 10)[1].tolist()  # no edge crosses environments
