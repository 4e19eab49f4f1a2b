"""Ablation statistics: seeds as the unit, Holm per group, verdicts that follow planted slopes."""

import numpy as np
import pandas as pd
import pytest

from swarmscale.analysis.ablation import (
    COMPARISON_COLUMNS,
    DEGRADATION_COLUMNS,
    compare_to_reference,
    degradation_beyond,
    summary_html,
)


def _table(slopes: dict[str, float], noise=0.01, seeds=(0, 1, 2), sizes=(10, 15, 20, 25, 30),
           seed_sd=0.0, rng_seed=0):
    """Terminal distance = 0.5 + slope * max(0, N - 20) + seed offset + episode effect + noise."""
    rng = np.random.default_rng(rng_seed)
    start = rng.normal(0, 0.05, size=8)  # episode e's start, shared by every policy
    rows = []
    for variant, slope in slopes.items():
        for seed in seeds:
            off = rng.normal(0, seed_sd)
            for n in sizes:
                for ep in range(8):
                    d = (0.5 + slope * max(0, n - 20) + off + start[ep]
                         + noise * rng.standard_normal())
                    rows.append(dict(task="go_to_position", variant=variant, seed=seed,
                                     n_agents=n, episode=ep, terminal_distance=d))
    return pd.DataFrame(rows)


def test_degradation_verdicts_follow_planted_slopes():
    df = _table({"dgql": 0.05, "k8": 0.0, "k1": 0.10, "k3": 0.05})
    out = degradation_beyond(df, "neighbours", ["k1", "k3", "dgql", "k8"], n_train=10)
    assert list(out.columns) == DEGRADATION_COLUMNS
    verdict = dict(zip(out["variant"], out["verdict"], strict=True))
    assert verdict == {"k1": "increases degradation", "k3": "no clear difference",
                       "dgql": "reference", "k8": "reduces degradation"}
    slope = dict(zip(out["variant"], out["slope"], strict=True))
    assert slope["dgql"] == pytest.approx(0.05, abs=0.002)
    assert slope["k8"] == pytest.approx(0.0, abs=0.002)


def test_comparison_is_seed_level_holm_corrected_and_signed():
    df = _table({"dgql": 0.05, "k8": 0.0, "k1": 0.10})
    out = compare_to_reference(df, "neighbours", ["dgql", "k8", "k1"], np.random.default_rng(0),
                               n_boot=200)
    assert list(out.columns) == COMPARISON_COLUMNS
    worse = out[out["variant"] == "k1"].set_index("n_agents")
    assert worse.loc[30, "verdict"] == "worse" and worse.loc[30, "diff"] > 0
    out = out[out["variant"] == "k8"]
    assert set(out["unit"]) == {"seeds"}
    by_n = out.set_index("n_agents")
    # identical below the knot (up to noise); clearly better (smaller distance) at 25 and 30
    assert by_n.loc[30, "verdict"] == "better" and by_n.loc[25, "verdict"] == "better"
    assert (by_n.loc[[10, 15, 20], "verdict"] == "no significant difference").all()
    assert (out["p_holm"] >= out["p_value"]).all()
    assert by_n.loc[30, "diff"] == pytest.approx(-0.5, abs=0.02)


@pytest.mark.slow
def test_seed_spread_is_not_an_effect():
    """Two identical algorithms, 8 vs 3 seeds, seed spread 0.15 m: 'different' only by chance.

    With episodes as the unit this design said 'different at every N' in most
    repetitions; with seeds as the unit it stays near the nominal rate.
    """
    hits = 0
    for r in range(40):
        a = _table({"dgql": 0.0}, seeds=range(8), seed_sd=0.15, rng_seed=r)
        b = _table({"k8": 0.0}, seeds=range(3), seed_sd=0.15, rng_seed=1000 + r)
        b["episode"] = a["episode"].iloc[: len(b)].to_numpy()  # same episode labels
        out = compare_to_reference(pd.concat([a, b]), "g", ["k8"], np.random.default_rng(0),
                                   n_boot=20)
        hits += bool((out["verdict"] != "no significant difference").any())
    assert hits <= 6  # 5% family-wise; 6 of 40 allows for chance


def test_missing_variant_or_one_seed_is_not_tested_not_a_crash():
    df = _table({"dgql": 0.05})
    comp = compare_to_reference(df, "g", ["dgql", "absent"], np.random.default_rng(0), n_boot=50)
    assert set(comp["verdict"]) == {"not tested"}
    deg = degradation_beyond(df, "g", ["absent"], 10)
    assert deg["verdict"].tolist() == ["not tested"]
    one = pd.concat([df, _table({"k3": 0.0}, seeds=(0,))])
    assert set(compare_to_reference(one, "g", ["k3"], np.random.default_rng(0),
                                    n_boot=20)["verdict"]) == {"not tested"}
    html = summary_html("g", comp, deg)
    assert "not tested" in html
    small = _table({"dgql": 0.05}, sizes=(10, 15, 20))  # one size at 2 N_train: not tested
    ref_only = degradation_beyond(small, "g", ["dgql"], 10)
    assert ref_only["verdict"].tolist() == ["not tested"]
    assert "<b>go_to_position, dgql</b>" not in summary_html("g", comp, ref_only)


def test_deterministic_with_seeded_generator():
    df = _table({"dgql": 0.05, "k8": 0.0})
    a = compare_to_reference(df, "g", ["k8"], np.random.default_rng(7), n_boot=300)
    b = compare_to_reference(df, "g", ["k8"], np.random.default_rng(7), n_boot=300)
    pd.testing.assert_frame_equal(a, b)


def test_metrics_doc_lists_the_ablation_columns_in_order():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "METRICS.md").read_text()

    def cols(heading):
        section = text.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
        return [ln.split("|")[1].strip().strip("`") for ln in section.splitlines()
                if ln.startswith("| `")]

    assert cols("Ablations: `ablation/group={group}/comparisons.parquet`") == COMPARISON_COLUMNS
    assert cols("Ablations: `ablation/group={group}/degradation.parquet`") == DEGRADATION_COLUMNS
