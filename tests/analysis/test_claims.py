"""The claims driver: roles, families, verdicts; a planted table for every verdict word."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from _synthetic import eval_table, train_table

from swarmscale.analysis import claim_tests, claims

CLAIMS_YAML = Path(__file__).resolve().parents[2] / "config" / "claims.yaml"


def _only(*ids):
    doc = yaml.safe_load(CLAIMS_YAML.read_text())
    doc["claims"] = [c for c in doc["claims"] if c["id"] in ids]
    return doc


def _with_variant(ev, name, seeds=(0, 1, 2), shift=0.0, slope=0.0):
    """Copy dgql's rows as a learned variant with its own seeds, shifted / tilted."""
    src = ev[(ev["variant"] == "dgql") & ev["seed"].isin(seeds)].copy()
    rng = np.random.default_rng(5)
    src["variant"] = name
    src["terminal_distance"] += (shift + slope * (src["n_agents"] - 20)
                                 + rng.normal(0, 0.003, len(src)))
    return pd.concat([ev, src], ignore_index=True)


@pytest.fixture(scope="module")
def planted():
    tables = {"eval": eval_table(), "train": train_table(seeds=tuple(range(8)))}
    summary, detail = claims.evaluate_claims(CLAIMS_YAML, tables)
    return summary.set_index(["claim_id", "task", "role"]), detail


def _verdict(summary, cid, task):
    return summary.loc[(cid, task, "claim"), "verdict"]


def test_yaml_covers_required_claims_and_every_key_is_read():
    loaded = claims.load_claims(CLAIMS_YAML)
    ids = {c["id"] for c in loaded}
    for prefix in ("a1", "a2", "b_", "c1", "c2", "d_", "e1", "e2", "f_", "g1", "h1", "h2", "i_"):
        assert any(i.startswith(prefix) for i in ids), prefix
    assert {c["family"] for c in loaded if c["id"][0] in "hi"} == {"exploratory"}
    d = next(c for c in loaded if c["id"].startswith("d_"))
    assert d["knot"] == 20 and "twice the training" in d["knot_reason"]
    with pytest.raises(ValueError, match="unknown key"):
        claims.normalise_claims({"claims": [dict(id="x", text="t", tasks=["go_to_position"],
                                                 table="eval", metric="m", test="per_n",
                                                 direction="less", against={"column": "c"},
                                                 requires="all_sizes")]})


def test_reproduced_beyond_geometry(planted):
    """dgql degrades with N, greedy does not: reproduced, and the difference agrees."""
    summary, _ = planted
    for task in ("go_to_position", "obstacle_avoidance"):
        assert _verdict(summary, "b_distance_increases_with_n", task) == "reproduced"
        ctrl = summary.loc[("b_distance_increases_with_n", task, "negative control")]
        diff = summary.loc[("b_distance_increases_with_n", task, "difference")]
        assert ctrl["variant"] == "greedy" and ctrl["unit"] == "episodes"
        assert ctrl["outcome"] == "no significant effect" and pd.isna(ctrl["verdict"])
        assert diff["variant"] == "dgql - greedy" and diff["unit"] == "seeds"
        assert diff["outcome"] == "effect in the claim's direction"
        # planted slope: 0.01 per agent plus 0.03 beyond 20 over N = 15..29
        row = summary.loc[("b_distance_increases_with_n", task, "claim")]
        assert row["effect_ci_low"] < row["effect"] < row["effect_ci_high"]
        assert _verdict(summary, "d_degradation_accelerates", task) == "reproduced"
        d = summary.loc[("d_degradation_accelerates", task, "claim")]
        assert d["effect"] == pytest.approx(0.03, abs=0.004)
        assert _verdict(summary, "a1_functional_vs_random", task) == "reproduced"
        assert _verdict(summary, "a2_functional_vs_start", task) == "reproduced"
    assert _verdict(summary, "c1_near_zero_contacts", "obstacle_avoidance") == "reproduced"
    c1 = summary.loc[("c1_near_zero_contacts", "obstacle_avoidance", "claim"), "detail"]
    c2 = summary.loc[("c2_near_zero_paper_count", "obstacle_avoidance", "claim"), "detail"]
    assert "rests on this row" in c1 and "Reported for comparison" in c2  # verdict_basis
    assert "twice the training" in summary.loc[("d_degradation_accelerates", "go_to_position",
                                                "claim"), "detail"]  # knot_reason


def test_explained_by_geometry(planted):
    """Obstacle distance and dispersion follow the geometry alone, the same for greedy."""
    summary, _ = planted
    row = summary.loc[("f_wider_berth_to_obstacle", "obstacle_avoidance", "claim")]
    assert row["verdict"] == "explained by geometry"
    assert row["outcome"] == "effect in the claim's direction"
    assert summary.loc[("f_wider_berth_to_obstacle", "obstacle_avoidance", "negative control"),
                       "outcome"] == "effect in the claim's direction"
    assert summary.loc[("f_wider_berth_to_obstacle", "obstacle_avoidance", "difference"),
                       "outcome"] != "effect in the claim's direction"
    assert "greedy baseline" in row["detail"]
    assert _verdict(summary, "g1_more_dispersed_raw", "go_to_position") == "explained by geometry"


def test_not_reproduced_and_inconclusive():
    ev = eval_table()
    dg = ev["variant"] == "dgql"
    ev.loc[dg, "terminal_distance"] = 2.0 - ev.loc[dg, "terminal_distance"]
    s, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {"eval": ev})
    s = s.set_index(["claim_id", "task", "role"])
    assert _verdict(s, "b_distance_increases_with_n", "go_to_position") == "not reproduced"
    assert s.loc[("b_distance_increases_with_n", "go_to_position", "claim"),
                 "outcome"] == "effect in the opposite direction"
    flat, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"),
                                     {"eval": eval_table(trend=False, rng_seed=3)})
    flat = flat.set_index(["claim_id", "task", "role"])
    row = flat.loc[("b_distance_increases_with_n", "go_to_position", "claim")]
    assert row["verdict"] == "inconclusive"
    assert row["min_attainable_p"] == 0.0  # a t-test has no floor


def test_functional_claim_that_fails_at_one_size():
    """Intersection-union: failing at a single N is enough for 'not reproduced'."""
    ev = eval_table()
    bad = (ev["variant"] == "dgql") & (ev["n_agents"] == 25)
    ev.loc[bad, "terminal_distance"] += 3.0  # worse than random at N = 25 only
    s, d = claims.evaluate_claims(_only("a1_functional_vs_random"), {"eval": ev})
    s = s.set_index(["claim_id", "task", "role"])
    row = s.loc[("a1_functional_vs_random", "go_to_position", "claim")]
    assert row["verdict"] == "not reproduced"
    assert "N=25" in row["detail"]
    per_n = d[(d["task"] == "go_to_position")].set_index("n_agents")
    assert per_n.loc[25, "p_opposite_adjusted"] < 0.05
    assert (per_n.drop(index=25)["p_value"] < 0.05).all()


def test_underpowered_by_design_with_two_seeds():
    tables = {"train": train_table(seeds=(0, 1))}
    s, _ = claims.evaluate_claims(_only("e3_return_increases", "e4_loss_decreases"), tables)
    s = s.set_index(["claim_id", "task", "role"])
    row = s.loc[("e3_return_increases", "go_to_position", "claim")]
    assert row["verdict"] == "underpowered by design"
    assert row["min_attainable_p"] == pytest.approx(0.25)
    assert row["family_size"] == 4
    assert row["seeds_needed"] == 7  # 2^-7 <= 0.05 / 4
    assert "smallest attainable p = 0.25" in row["detail"]


def test_not_tested_says_why(planted):
    summary, _ = planted
    row = summary.loc[("h2_dgql_vs_mlp", "go_to_position", "claim")]
    assert row["verdict"] == "not tested" and "mlp" in row["detail"]
    assert np.isnan(row["p_value"])


def test_verdict_words_are_the_documented_ones(planted):
    summary, _ = planted
    s = summary.reset_index()
    assert list(s.columns) == claims.SUMMARY_COLUMNS
    claim_rows = s[s["role"] == "claim"]
    assert set(claim_rows["verdict"]) <= set(claims.VERDICTS)
    assert s.loc[s["role"] != "claim", "verdict"].isna().all()
    assert set(s["outcome"]) <= set(claims.OUTCOMES)
    assert set(s["role"]) == set(claims.ROLES)


def test_no_row_compares_learned_policies_with_episodes_as_unit():
    ev = _with_variant(_with_variant(eval_table(), "mlp", shift=0.2), "k8", slope=-0.008)
    s, _ = claims.evaluate_claims(CLAIMS_YAML, {"eval": ev})
    tested = s[s["outcome"] != "not tested"]
    by_episode = tested[tested["unit"] == "episodes"]
    assert set(by_episode["variant"]) == {"greedy"}
    assert set(by_episode["role"]) == {"negative control"}
    h2 = s.set_index(["claim_id", "task", "role"]).loc[("h2_dgql_vs_mlp", "go_to_position",
                                                        "claim")]
    assert h2["unit"] == "seeds" and h2["n_units"] == 4 and h2["n_units_reference"] == 3
    assert h2["verdict"] == "reproduced"  # mlp is 0.2 m worse at every N
    i = s.set_index(["claim_id", "task", "role"]).loc[("i_receptive_field_limits_scaling",
                                                       "go_to_position", "claim")]
    assert i["verdict"] == "reproduced" and i["n_units_reference"] == 3


def test_families_holm_within_claim(planted):
    summary, _ = planted
    s = summary.reset_index()
    tested = s.dropna(subset=["p_value"])
    assert (tested["p_adjusted"] >= tested["p_value"] - 1e-15).all()
    b = tested[tested["family"] == "b_degradation"]
    assert (b["family_size"] == len(b)).all() and len(b) == 6  # 2 tasks x 3 roles
    explo = tested[tested["family"] == "exploratory"]
    assert set(explo["claim_id"]) == {"h1_dgql_vs_greedy"}  # mlp and k8 are absent here


def test_onset_band_clipped_and_sensitivity_written():
    tr = train_table(seeds=tuple(range(8)), episodes=1000, onset=(70, 800))
    s, d = claims.evaluate_claims(_only("e1_learning_onset_go_to_position",
                                        "e2_learning_onset_obstacle"), {"train": tr})
    s = s.set_index("claim_id")
    assert s.loc["e1_learning_onset_go_to_position", "verdict"] == "reproduced"
    e2 = s.loc["e2_learning_onset_obstacle"]
    assert "clipped to 949" in e2["detail"]
    assert e2["verdict"] == "reproduced"
    sens = d[d["claim_id"] == "e1_learning_onset_go_to_position"]
    assert len(sens) == 9 and sens["against"].str.contains("window=50, threshold=0.5").any()


def test_require_any_size_is_read():
    doc = _only("a1_functional_vs_random")
    ev = eval_table()
    bad = (ev["variant"] == "dgql") & (ev["n_agents"] != 25)
    ev.loc[bad, "terminal_distance"] += 3.0  # better than random at N = 25 only
    all_n, _ = claims.evaluate_claims(doc, {"eval": ev})
    doc["claims"][0]["require"] = "any_size"
    any_n, _ = claims.evaluate_claims(doc, {"eval": ev})
    assert all_n.loc[0, "verdict"] == "not reproduced"
    assert any_n.loc[0, "verdict"] == "reproduced"
    doc["claims"][0]["require"] = "every_size"
    with pytest.raises(ValueError, match="require"):
        claims.normalise_claims(doc)


def test_bit_identical_reruns(tmp_path):
    tables = {"eval": eval_table(), "train": train_table()}
    a = claims.write_claims(CLAIMS_YAML, tables, tmp_path / "a.parquet",
                            detail_parquet=tmp_path / "a_detail.parquet")
    b = claims.write_claims(CLAIMS_YAML, tables, tmp_path / "b.parquet")
    pd.testing.assert_frame_equal(a, b)
    back = pd.read_parquet(tmp_path / "a.parquet")
    pd.testing.assert_frame_equal(back, a, check_dtype=False)
    assert (tmp_path / "a_detail.parquet").stat().st_size > 0


def test_bad_claims_document():
    base = dict(text="t", tasks=["go_to_position"], table="eval", metric="m")
    with pytest.raises(ValueError, match="unknown test"):
        claims.normalise_claims({"claims": [dict(id="x", test="nope", direction="less", **base)]})
    with pytest.raises(ValueError, match=r"claims\[y\]\.knot"):
        claims.normalise_claims({"claims": [dict(id="y", test="acceleration", direction="less",
                                                 **base)]})
    with pytest.raises(ValueError, match=r"claims\[z\]\.direction"):
        claims.normalise_claims({"claims": [dict(id="z", test="trend_over_n", direction="up",
                                                 **base)]})
    with pytest.raises(ValueError, match="controls"):
        claims.normalise_claims({"claims": [dict(id="w", test="per_n", direction="less",
                                                 against={"threshold": 1},
                                                 controls="geometry", **base)]})


def test_variability_shrinks_on_planted_data():
    tr = train_table(seeds=tuple(range(8)), episodes=400)
    oa = tr["task"] == "obstacle_avoidance"
    ep = tr.loc[oa, "episode"].to_numpy()
    rng = np.random.default_rng(0)
    wobble = np.where((ep > 120) & (ep < 280), 20.0, 2.0) * rng.standard_normal(ep.size)
    tr.loc[oa, "val_return"] = np.where(ep % 10 == 9, -20 + wobble, np.nan)
    s, _ = claims.evaluate_claims(_only("e5_obstacle_variability_shrinks"), {"train": tr})
    assert s.loc[0, "verdict"] == "reproduced"
    assert s.loc[0, "effect"] < 0.5


def _doc_columns(heading: str) -> list[str]:
    """Column names of the table under ``heading`` in docs/METRICS.md, in order."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "METRICS.md").read_text()
    section = text.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    return [line.split("|")[1].strip().strip("`") for line in section.splitlines()
            if line.startswith("| `")]


def test_metrics_doc_lists_the_claims_columns_in_order():
    assert _doc_columns("`claims.parquet`") == claims.SUMMARY_COLUMNS
    assert _doc_columns("`claims_detail.parquet`") == claims.DETAIL_COLUMNS


def test_reproduced_but_control_missing_says_so():
    ev = eval_table()
    ev = ev[ev["variant"] != "greedy"]
    s, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {"eval": ev})
    s = s.set_index(["claim_id", "task", "role"])
    row = s.loc[("b_distance_increases_with_n", "go_to_position", "claim")]
    assert row["verdict"] == "reproduced" and "geometry is not ruled out" in row["detail"]
    assert s.loc[("b_distance_increases_with_n", "go_to_position", "negative control"),
                 "outcome"] == "not tested"


@pytest.mark.parametrize("control_p,diff_p,want", [
    (0.001, 0.5, "explained by geometry"),
    (0.03, 0.5, "explained by geometry"),  # the control counts at the unadjusted alpha
    (0.3, 0.5, "reproduced"),               # greedy does not show it
    (0.001, 0.001, "reproduced"),           # beyond geometry: the difference shows it
])
def test_crowding_control_combination(control_p, diff_p, want):
    out = claim_tests.Outcome(3.0, 7.0, 0.001, 0.9, 0.1, 0.05, 0.15, "slope", "seeds", 8, "")
    rec = dict(alpha=0.05, p_adjusted=0.003, p_opposite_adjusted=1.0, _floor_blocks=False,
               _alpha_family=0.05 / 6, family_size=6, _has_controls=True)
    control = dict(p_value=control_p, p_adjusted=min(1.0, 3 * control_p))
    difference = dict(p_value=diff_p, p_adjusted=min(1.0, 2 * diff_p))
    assert claims._verdict(rec, out, control, difference)[0] == want
