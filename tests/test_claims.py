from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from _synthetic import eval_table, train_table

from swarmscale import claims

CLAIMS_YAML = Path(__file__).resolve().parents[1] / "config" / "claims.yaml"


@pytest.fixture(scope="module")
def planted():
    tables = {"eval": eval_table(), "train": train_table(seeds=tuple(range(8)))}
    summary, detail = claims.evaluate_claims(CLAIMS_YAML, tables, seed=3, n_boot=100)
    return summary.set_index(["claim_id", "task"]), detail


def test_yaml_covers_required_claims():
    doc = yaml.safe_load(CLAIMS_YAML.read_text())
    loaded = claims.load_claims(CLAIMS_YAML)
    ids = {c["id"] for c in loaded}
    for prefix in ("a1", "a2", "b_", "c1", "c2", "d_", "e1", "e2", "f_", "g1", "h1", "h2"):
        assert any(i.startswith(prefix) for i in ids), prefix
    for c in doc["claims"]:
        assert c.get("alpha", doc["defaults"]["alpha"]) == 0.05
        assert {"id", "text", "tasks", "metric", "test", "direction"} <= set(c)


def test_planted_trend_is_reproduced(planted):
    summary, _ = planted
    for task in ("go_to_position", "obstacle_avoidance"):
        assert summary.loc[("b_distance_increases_with_n", task), "verdict"] == "reproduced"
        assert summary.loc[("d_degradation_accelerates", task), "verdict"] == "reproduced"
        assert summary.loc[("a1_functional_vs_random", task), "verdict"] == "reproduced"
        assert summary.loc[("a2_functional_vs_start", task), "verdict"] == "reproduced"
        # the planted hinge slope is 0.03 per agent beyond N = 20
        assert summary.loc[("d_degradation_accelerates", task), "effect"] == pytest.approx(
            0.03, abs=0.003)
    assert summary.loc[("c1_near_zero_contacts", "obstacle_avoidance"), "verdict"] == "reproduced"
    assert summary.loc[("f_wider_berth_to_obstacle", "obstacle_avoidance"),
                       "verdict"] == "reproduced"
    # onset planted at ~70 episodes (sigmoid centre 60 + trailing window): inside [25, 175]
    row = summary.loc[("e1_learning_onset_go_to_position", "go_to_position")]
    assert row["verdict"] == "reproduced"
    assert 60 <= row["effect"] <= 90
    # onset ~130 for the obstacle task is far outside [600, 1000]
    assert summary.loc[("e2_learning_onset_obstacle", "obstacle_avoidance"),
                       "verdict"] == "not reproduced"


def test_missing_variant_is_not_tested(planted):
    summary, _ = planted
    row = summary.loc[("h2_dgql_vs_mlp", "go_to_position")]
    assert row["verdict"] == "not tested"
    assert "mlp" in row["detail"]
    assert np.isnan(row["p_value"])


def test_summary_columns_and_holm(planted):
    summary, detail = planted
    s = summary.reset_index()
    for col in ("claim_id", "task", "claim", "test", "statistic", "p_value", "p_adjusted",
                "effect", "effect_ci_low", "effect_ci_high", "effect_name", "alpha", "verdict",
                "detail"):
        assert col in s.columns
    assert set(s["verdict"]) <= set(claims.VERDICTS)
    tested = s.dropna(subset=["p_value"])
    assert (tested["p_adjusted"] >= tested["p_value"] - 1e-15).all()
    per_n = detail[detail["claim_id"] == "a1_functional_vs_random"]
    assert sorted(per_n["n_agents"].unique()) == [15, 18, 20, 22, 25, 29]


def test_flat_data_is_not_reproduced():
    tables = {"eval": eval_table(trend=False)}
    summary, _ = claims.evaluate_claims(CLAIMS_YAML, tables, seed=3, n_boot=50)
    s = summary.set_index(["claim_id", "task"])
    for task in ("go_to_position", "obstacle_avoidance"):
        assert s.loc[("b_distance_increases_with_n", task), "verdict"] != "reproduced"
        assert s.loc[("d_degradation_accelerates", task), "verdict"] != "reproduced"
    # no train table: training claims are not tested, never a crash
    assert s.loc[("e3_return_increases", "go_to_position"), "verdict"] == "not tested"


def test_decreasing_trend_is_not_reproduced():
    ev = eval_table()
    dg = ev["variant"] == "dgql"
    ev.loc[dg, "terminal_distance"] = 2.0 - ev.loc[dg, "terminal_distance"]
    summary, _ = claims.evaluate_claims(CLAIMS_YAML, {"eval": ev}, seed=3, n_boot=50)
    s = summary.set_index(["claim_id", "task"])
    assert s.loc[("b_distance_increases_with_n", "go_to_position"), "verdict"] == "not reproduced"


def test_functional_claim_that_fails():
    ev = eval_table()
    dg = ev["variant"] == "dgql"
    ev.loc[dg, "terminal_distance"] = 3.0 + ev.loc[dg, "terminal_distance"]  # worse than random
    summary, _ = claims.evaluate_claims(CLAIMS_YAML, {"eval": ev}, seed=3, n_boot=50)
    s = summary.set_index(["claim_id", "task"])
    assert s.loc[("a1_functional_vs_random", "go_to_position"), "verdict"] == "not reproduced"


def test_bit_identical_reruns(tmp_path):
    tables = {"eval": eval_table(), "train": train_table()}
    a = claims.write_claims(CLAIMS_YAML, tables, tmp_path / "a.parquet", seed=9, n_boot=60,
                            detail_parquet=tmp_path / "a_detail.parquet")
    b = claims.write_claims(CLAIMS_YAML, tables, tmp_path / "b.parquet", seed=9, n_boot=60)
    pd.testing.assert_frame_equal(a, b)
    back = pd.read_parquet(tmp_path / "a.parquet")
    pd.testing.assert_frame_equal(back, a)
    assert (tmp_path / "a_detail.parquet").stat().st_size > 0


def test_bad_claims_document():
    with pytest.raises(ValueError, match="unknown test"):
        claims.normalise_claims({"claims": [dict(id="x", text="t", tasks=["go_to_position"],
                                                 table="eval", metric="m", test="nope",
                                                 direction="less")]})
    with pytest.raises(ValueError, match=r"claims\[y\]\.metric"):
        claims.normalise_claims({"claims": [dict(id="y", text="t", tasks=["go_to_position"],
                                                 table="eval", test="hinge",
                                                 direction="less")]})
    with pytest.raises(ValueError, match=r"claims\[z\]\.direction"):
        claims.normalise_claims({"claims": [dict(id="z", text="t", tasks=["go_to_position"],
                                                 table="eval", metric="m", test="hinge",
                                                 direction="up")]})


def test_variability_shrinks_on_planted_data():
    tr = train_table(seeds=tuple(range(6)), episodes=100, onset=(20, 50))
    oa = tr["task"] == "obstacle_avoidance"
    # seeds learn at different times: large spread mid-training, none at the end
    shift = tr.loc[oa, "seed"].to_numpy() * 4.0
    ep = tr.loc[oa, "episode"].to_numpy()
    tr.loc[oa, "collective_return"] = -100 + 80 / (1 + np.exp(-(ep - 50 - shift + 10) / 3))
    doc = yaml.safe_load(CLAIMS_YAML.read_text())
    doc["claims"] = [c for c in doc["claims"] if c["id"] == "e5_obstacle_variability_shrinks"]
    summary, _ = claims.evaluate_claims(doc, {"train": tr}, seed=0, n_boot=50)
    assert summary.loc[0, "verdict"] == "reproduced"
    assert summary.loc[0, "effect"] < 0.2
