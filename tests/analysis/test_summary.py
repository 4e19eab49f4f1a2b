"""The per-size summary table: hand-computed statistics, scopes, skipped metrics, RST."""

import numpy as np
import pandas as pd
import pytest

from swarmscale.analysis.summary import SUMMARY_COLUMNS, summary_rst, summary_table


def _eval():
    rows = []
    for task in ("go_to_position", "obstacle_avoidance"):
        for seed, base in ((0, 0.1), (1, 0.3)):
            for e, extra in enumerate((0.0, 0.1, 0.2, 0.3)):
                obst = task == "obstacle_avoidance"
                rows.append(dict(task=task, variant="dgql", seed=seed, n_agents=5, episode=e,
                                 terminal_distance=base + extra,
                                 obstacle_hits=float(e) if obst else np.nan,
                                 first_step_distance=1.0, obstacle_contacts=np.nan))
    return pd.DataFrame(rows)


def test_pooled_and_per_seed_statistics_by_hand():
    t = summary_table(_eval())
    assert list(t.columns) == SUMMARY_COLUMNS
    gtp = t[(t.task == "go_to_position") & (t.metric == "terminal_distance")]
    pooled = gtp[gtp.scope == "all"].iloc[0]
    values = [0.1, 0.2, 0.3, 0.4, 0.3, 0.4, 0.5, 0.6]
    assert pooled.n_values == 8 and pd.isna(pooled.seed)
    assert pooled["mean"] == pytest.approx(np.mean(values))
    assert pooled["median"] == pytest.approx(0.35)
    assert (pooled.q25, pooled.q75) == pytest.approx(tuple(np.quantile(values, [0.25, 0.75])))
    seeds = gtp[gtp.scope == "seed"].set_index("seed")
    assert seeds.loc[0, "mean"] == pytest.approx(0.25)
    assert seeds.loc[1, "mean"] == pytest.approx(0.45)
    # obstacle counts are NaN for Go-to-Position: no rows; all-NaN contacts: no rows anywhere
    assert "obstacle_hits" not in set(t[t.task == "go_to_position"].metric)
    assert "obstacle_contacts" not in set(t.metric)
    hits = t[(t.task == "obstacle_avoidance") & (t.metric == "obstacle_hits") & (t.scope == "all")]
    assert hits.iloc[0]["mean"] == pytest.approx(1.5)


def test_rst_lists_sizes_and_seed_means():
    text = summary_rst(summary_table(_eval()), ["dgql", "greedy"])
    assert "**go_to_position, dgql** (2 seeds; 8 values per N)" in text
    assert "0.250, 0.450" in text and "obstacle_hits mean" in text


def test_missing_identity_column_is_named():
    with pytest.raises(ValueError, match="episode"):
        summary_table(_eval().drop(columns="episode"))
