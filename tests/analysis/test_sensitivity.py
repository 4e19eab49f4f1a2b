"""Verdict sensitivity: a planted change of verdict is found, an identical variant changes none."""

from pathlib import Path

import pandas as pd
import pytest
from _synthetic import eval_table, train_table

from swarmscale.analysis.claims import load_claims
from swarmscale.analysis.sensitivity import (
    SENSITIVITY_COLUMNS,
    paper_claims,
    sensitivity_rst,
    verdict_sensitivity,
)

CLAIMS = load_claims(Path(__file__).resolve().parents[2] / "config" / "claims.yaml")
SEEDS = tuple(range(8))


@pytest.fixture(scope="module")
def tables():
    base = eval_table(seeds=SEEDS, episodes=8)  # dgql degrades with N; random, greedy
    flat = eval_table(seeds=(0, 1, 2), episodes=8, trend=False,
                      variants={"flat": (0, 1, 2)}, rng_seed=5)
    same = eval_table(seeds=(0, 1, 2), episodes=8, variants={"same": (0, 1, 2)}, rng_seed=6)
    train = pd.concat([train_table(seeds=SEEDS, episodes=120)]
                      + [train_table(seeds=(0, 1, 2), episodes=120).assign(variant=v)
                         for v in ("flat", "same")])
    return {"eval": pd.concat([base, flat, same], ignore_index=True), "train": train}


def test_only_paper_claims_on_the_reference_are_rerun():
    ids = {c["id"] for c in paper_claims(CLAIMS, "dgql")}
    assert "b_distance_increases_with_n" in ids
    assert not {"h1_dgql_vs_greedy", "h2_dgql_vs_mlp", "i_receptive_field_limits_scaling"} & ids


@pytest.mark.slow
def test_planted_change_is_found_and_an_identical_variant_changes_nothing(tables):
    out = verdict_sensitivity(CLAIMS, tables, {"g": ["dgql", "flat", "same"]})
    assert list(out.columns) == SENSITIVITY_COLUMNS
    assert set(out["variant"]) == {"flat", "same"} and (out["n_seeds"] == 3).all()
    b = out[(out["claim_id"] == "b_distance_increases_with_n")].set_index(["variant", "task"])
    for task in ("go_to_position", "obstacle_avoidance"):
        assert b.loc[("flat", task), "verdict_reference"] == "reproduced"
        assert b.loc[("flat", task), "verdict_variant"] != "reproduced"
        assert b.loc[("flat", task), "changed"]
        assert b.loc[("same", task), "verdict_variant"] == "reproduced"
        assert not b.loc[("same", task), "changed"]
    text = sensitivity_rst(out)
    assert "``flat`` (3 seeds" in text and "b_distance_increases_with_n (go_to_position)" in text


@pytest.mark.slow
def test_reference_is_restricted_to_the_variant_seeds(tables):
    out = verdict_sensitivity(CLAIMS, tables, {"g": ["flat"]})
    e3 = out[out["claim_id"] == "e3_return_increases"].iloc[0]
    # 3 seeds: an exact sign test cannot reach alpha / family size for the reference either
    assert e3["verdict_reference"] == "underpowered by design"
    assert e3["verdict_reference_all_seeds"] != "underpowered by design"


def _doc_columns(heading: str) -> list[str]:
    text = (Path(__file__).resolve().parents[2] / "docs" / "METRICS.md").read_text()
    section = text.split(f"## {heading}", 1)[1].split("\n#", 1)[0]
    return [line.split("|")[1].strip().strip("`") for line in section.splitlines()
            if line.startswith("| `")]


def test_metrics_doc_lists_the_sensitivity_and_protocol_columns_in_order():
    from swarmscale.analysis.summary import SUMMARY_COLUMNS

    assert _doc_columns("`sensitivity.parquet`") == SENSITIVITY_COLUMNS
    assert _doc_columns("`protocol.parquet`") == SUMMARY_COLUMNS


@pytest.mark.slow
def test_a_variant_run_for_one_task_only_gets_rows_for_that_task(tables):
    def drop_gtp(df):
        return df[(df["variant"] != "flat") | (df["task"] == "obstacle_avoidance")]

    one = {name: drop_gtp(df) for name, df in tables.items()}
    out = verdict_sensitivity(CLAIMS, one, {"g": ["flat"]})
    assert set(out["task"]) == {"obstacle_avoidance"}
