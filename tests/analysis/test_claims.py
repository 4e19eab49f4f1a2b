"""The claims driver: roles, families, verdicts; a planted table for every verdict word."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from _synthetic import eval_table, train_table

from swarmscale.analysis import claims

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


@pytest.mark.slow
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
    effect_rows = b[b["role"] != "equivalence"]
    assert (effect_rows["family_size"] == 6).all() and len(effect_rows) == 6  # 2 tasks x 3 roles
    eq = b[b["role"] == "equivalence"]  # Holm over the family's equivalence rows on their own
    assert len(eq) == 2 and (eq["family_size"] == 2).all()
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


@pytest.mark.slow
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


def test_reproduced_but_control_missing_is_geometry_not_ruled_out():
    ev = eval_table()
    ev = ev[ev["variant"] != "greedy"]
    s, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {"eval": ev})
    s = s.set_index(["claim_id", "task", "role"])
    row = s.loc[("b_distance_increases_with_n", "go_to_position", "claim")]
    assert row["outcome"] == "effect in the claim's direction"
    assert row["verdict"] == "geometry not ruled out"
    assert "could not run in full" in row["detail"]
    assert s.loc[("b_distance_increases_with_n", "go_to_position", "negative control"),
                 "outcome"] == "not tested"
    assert s.loc[("b_distance_increases_with_n", "go_to_position", "equivalence"),
                 "outcome"] == "not tested"


@pytest.mark.parametrize("control,same,opposite,equivalent,want", [
    (True, False, False, True, "explained by geometry"),
    (False, False, False, True, "geometry not ruled out"),   # greedy does not show it
    (True, False, False, False, "geometry not ruled out"),   # neither significant nor equal
    (True, True, False, False, "reproduced"),                # beyond geometry
    (False, True, False, False, "reproduced"),               # the difference alone decides
    (True, False, True, False, "less than geometry"),
    (True, False, True, True, "explained by geometry"),      # smaller, but inside the margin
    (None, None, None, None, "geometry not ruled out"),      # no control data
])
def test_geometry_verdict_table(control, same, opposite, equivalent, want):
    assert claims.geometry_verdict(control, same, opposite, equivalent) == want


def _with_seed_slopes(ev, sd, rng_seed=7):
    """dgql seeds that each degrade at their own rate (N(0, sd) per agent on top)."""
    ev = ev.copy()
    rng = np.random.default_rng(rng_seed)
    dg = ev["variant"] == "dgql"
    for _key, idx in ev[dg].groupby(["task", "seed"]).groups.items():
        ev.loc[idx, "terminal_distance"] += rng.normal(0, sd) * (ev.loc[idx, "n_agents"] - 20)
    return ev


def test_less_than_geometry_and_geometry_not_ruled_out():
    """Greedy degrades faster than dgql: 'less than geometry'. The same slope as greedy with
    seeds that disagree: neither significant nor equivalent, 'geometry not ruled out', with
    the seeds either outcome needs."""
    steep = eval_table(greedy_slope=0.08)  # dgql: 0.01 per agent (+0.03 beyond 20)
    s, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {"eval": steep})
    s = s.set_index(["claim_id", "task", "role"])
    key = ("b_distance_increases_with_n", "go_to_position")
    assert s.loc[(*key, "claim"), "verdict"] == "less than geometry"
    assert s.loc[(*key, "difference"), "outcome"] == "effect in the opposite direction"
    assert "greedy baseline shows more" in s.loc[(*key, "claim"), "detail"]

    same = _with_seed_slopes(eval_table(greedy_slope=0.0178, trend=True), sd=0.01)
    s, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {"eval": same})
    s = s.set_index(["claim_id", "task", "role"])
    row = s.loc[(*key, "claim")]
    assert row["outcome"] == "effect in the claim's direction"
    assert row["verdict"] == "geometry not ruled out"
    assert s.loc[(*key, "difference"), "outcome"] == "no significant effect"
    assert s.loc[(*key, "equivalence"), "outcome"] == "not shown equivalent"
    assert "would show equivalence" in row["detail"] and "would detect a difference" in row[
        "detail"]
    eq = s.loc[(*key, "equivalence")]
    assert eq["margin"] == pytest.approx(0.0019) and eq["reference"].startswith("+-0.0019")
    # the planted hinge is a shared per-N wiggle around a line: no number of seeds makes the
    # slope of the difference that precise, and the row says so rather than inventing one
    assert pd.isna(eq["seeds_needed"]) or eq["seeds_needed"] > 4


def test_explained_by_geometry_needs_equivalence(planted):
    """The planted obstacle distance follows the geometry: the difference is equivalent to 0
    within the margin (its 90% interval inside +-margin), so the verdict is a finding."""
    summary, _ = planted
    eq = summary.loc[("f_wider_berth_to_obstacle", "obstacle_avoidance", "equivalence")]
    assert eq["outcome"] == "equivalent within the margin"
    assert -eq["margin"] < eq["effect_ci_low"] < eq["effect_ci_high"] < eq["margin"]
    assert eq["p_value"] < 0.05 and np.isnan(eq["p_opposite"])
    # with a margin too small for the data, the same rows are no longer a finding
    doc = _only("f_wider_berth_to_obstacle")
    doc["claims"][0]["margin"] = 1e-6
    s, _ = claims.evaluate_claims(doc, {"eval": eval_table()})
    row = s.set_index("role").loc["claim"]
    assert row["verdict"] == "geometry not ruled out"


@pytest.mark.slow
def test_margins_are_half_the_packing_floor_rise():
    """The stated margins are the physical size their reason names, recomputed here."""
    from swarmscale.analysis.packing import packing_floor
    sizes = np.arange(15, 31)
    floor = np.array([packing_floor(int(n), 0.05) for n in sizes])
    rise = np.polyfit(sizes, floor, 1)[0]  # 0.0038 m per agent
    loaded = {c["id"]: c for c in claims.load_claims(CLAIMS_YAML)}
    for cid in ("b_distance_increases_with_n", "d_degradation_accelerates",
                "f_wider_berth_to_obstacle", "g1_more_dispersed_raw"):
        assert loaded[cid]["margin"] == pytest.approx(rise / 2, abs=5e-5), cid
        assert "packing" in loaded[cid]["margin_reason"]
    assert loaded["g2_more_dispersed_per_sqrt_n"]["margin"] == pytest.approx(
        rise / 2 / np.sqrt(22.5), abs=5e-5)
    for c in loaded.values():
        if c["test"] != "learning_onset":
            assert c["min_effect"] > 0 and c["min_effect_reason"], c["id"]


def test_missing_margin_or_min_effect_is_named():
    base = dict(id="b", text="t", tasks=["go_to_position"], table="eval", metric="m",
                test="trend_over_n", direction="greater")
    with pytest.raises(ValueError, match=r"claims\[b\]\.min_effect"):
        claims.normalise_claims({"claims": [base]})
    ok = dict(base, min_effect=0.01, min_effect_reason="r")
    with pytest.raises(ValueError, match=r"claims\[b\]\.margin: required"):
        claims.normalise_claims({"claims": [dict(ok, controls="geometry")]})
    with pytest.raises(ValueError, match=r"claims\[b\]\.margin: expected a number > 0"):
        claims.normalise_claims({"claims": [dict(ok, controls="geometry", margin=-1,
                                                 margin_reason="r")]})
    with pytest.raises(ValueError, match="only claims with controls"):
        claims.normalise_claims({"claims": [dict(ok, margin=0.01)]})
    with pytest.raises(ValueError, match=r"diverged_seeds\.reason"):
        claims.normalise_claims({"claims": [ok], "diverged_seeds": {"metric": "m",
                                                                   "threshold": 3.5}})
    with pytest.raises(ValueError, match=r"diverged_seeds\.sizes"):
        claims.normalise_claims({"claims": [ok], "diverged_seeds": {
            "metric": "m", "threshold": 3.5, "reason": "r", "sizes": "some"}})


def _diverged(ev, seed=3, by=1.0):
    """dgql seed ``seed`` ends ``by`` m farther from the goal at every N (its run diverged)."""
    ev = ev.copy()
    bad = (ev["variant"] == "dgql") & (ev["seed"] == seed)
    ev.loc[bad, "terminal_distance"] += by
    return ev


@pytest.mark.slow
def test_a_diverged_seed_is_flagged_kept_and_its_weight_shown():
    seeds = tuple(range(8))
    ev = _diverged(eval_table(seeds=seeds, variants={"dgql": seeds, "random": seeds,
                                                     "greedy": seeds}))
    tables = {"eval": ev, "train": train_table(seeds=seeds)}
    s, _ = claims.evaluate_claims(CLAIMS_YAML, tables)
    s = s.set_index(["claim_id", "task", "role"])
    a1 = s.loc[("a1_functional_vs_random", "go_to_position", "claim")]
    assert a1["flagged_seeds"] == "dgql: 3"
    assert a1["n_units"] == 8  # kept: no seed is dropped
    assert "flagged as diverged" in a1["detail"]
    assert isinstance(a1["verdict_without_flagged"], str)
    ctrl = s.loc[("b_distance_increases_with_n", "go_to_position", "negative control")]
    assert ctrl["flagged_seeds"] == ""  # greedy has no training seeds
    # training claims carry the same flag (the run diverged)
    assert s.loc[("e3_return_increases", "go_to_position", "claim"), "flagged_seeds"] == \
        "dgql: 3"
    # a run where every seed agrees flags none, and leaves verdict_without_flagged empty
    clean, _ = claims.evaluate_claims(CLAIMS_YAML, {"eval": eval_table(seeds=seeds, variants={
        "dgql": seeds, "random": seeds, "greedy": seeds})})
    assert (clean["flagged_seeds"] == "").all() and clean["verdict_without_flagged"].isna().all()


def test_robust_companion_shows_when_one_seed_decides():
    """Seven seeds end far closer than random, one diverged seed ends 4 m farther at every N:
    its spread swamps the crossed mean (inconclusive), while the per-seed sign test still
    sees 7 of 8 seeds on the claim's side, and without the flagged seed the verdict is
    'reproduced'. No seed is dropped from the verdict itself."""
    seeds = tuple(range(8))
    ev = _diverged(eval_table(seeds=seeds, variants={"dgql": seeds, "random": seeds,
                                                     "greedy": seeds}), seed=3, by=4.0)
    s, d = claims.evaluate_claims(_only("a1_functional_vs_random"), {"eval": ev})
    row = s.set_index(["task", "role"]).loc[("go_to_position", "claim")]
    assert row["verdict"] == "inconclusive" and row["n_units"] == 8
    assert row["flagged_seeds"] == "dgql: 3"
    assert row["verdict_without_flagged"] == "reproduced"
    assert row["robust_test"].startswith("sign test over 8 seeds")
    # the companion's p is the exact sign test of the per-seed means at the least favourable N
    assert row["robust_p_value"] == pytest.approx(9 / 256)  # 7 of 8 below: P(X >= 7)
    assert row["robust_p_value"] < row["p_value"]
    assert row["robust_p_adjusted"] == pytest.approx(2 * 9 / 256)  # Holm over the 2 tasks
    assert row["robust_ci_low"] <= row["robust_effect"] <= row["robust_ci_high"]
    assert "Robust companion" in row["detail"]


def test_effective_learning_is_read_off_the_greedy_curve():
    """A fixed policy under the epsilon schedule: its training return rises (the observation
    holds) but its greedy validation return from fixed starts does not move (no learning)."""
    tr = train_table(seeds=tuple(range(8)), episodes=400)
    eps = np.maximum(0.01, np.exp(-1e-3 * tr["episode"].to_numpy()))
    rng = np.random.default_rng(3)
    tr["collective_return"] = -20 - 60 * eps + rng.normal(0, 1, len(tr))
    tr["val_return"] = np.where(tr["episode"] % 10 == 9, -20 + rng.normal(0, 1, len(tr)), np.nan)
    s, _ = claims.evaluate_claims(_only("e3_return_increases", "e34_effective_learning"),
                                  {"train": tr})
    s = s.set_index(["claim_id", "task"])
    assert s.loc[("e3_return_increases", "go_to_position"), "verdict"] == "reproduced"
    assert s.loc[("e3_return_increases", "go_to_position"), "kind"] == "observation"
    assert "not evidence of learning" in s.loc[("e3_return_increases", "go_to_position"),
                                               "detail"]
    inf = s.loc[("e34_effective_learning", "go_to_position")]
    assert inf["kind"] == "inference" and inf["verdict"] in ("inconclusive", "not reproduced")
    learned, _ = claims.evaluate_claims(_only("e34_effective_learning"),
                                        {"train": train_table(seeds=tuple(range(8)))})
    assert (learned["verdict"] == "reproduced").all()


def test_seeds_needed_is_at_the_stated_effect_not_the_observed():
    """Two identical tables but for min_effect: the planning figure moves with the stated
    effect (power at the observed effect would only restate the p-value)."""
    doc = _only("h1_dgql_vs_greedy")
    ev = eval_table(trend=False)
    small, _ = claims.evaluate_claims(doc, {"eval": ev})
    doc["claims"][0]["min_effect"] = 0.5
    large, _ = claims.evaluate_claims(doc, {"eval": ev})
    assert small.loc[0, "effect"] == large.loc[0, "effect"]
    assert small.loc[0, "min_effect"] == pytest.approx(0.1)
    assert large.loc[0, "seeds_needed"] <= small.loc[0, "seeds_needed"]


@pytest.mark.slow
def test_every_verdict_word_is_reachable_by_a_planted_table(planted):
    """The union of the planted tables of this module reaches every verdict word."""
    summary, _ = planted
    seen = set(summary.reset_index().query("role == 'claim'")["verdict"])
    steep, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"),
                                      {"eval": eval_table(greedy_slope=0.08)})
    same, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {
        "eval": _with_seed_slopes(eval_table(greedy_slope=0.0178), sd=0.01)})
    ev = eval_table()
    dg = ev["variant"] == "dgql"
    ev.loc[dg, "terminal_distance"] = 2.0 - ev.loc[dg, "terminal_distance"]
    opp, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"), {"eval": ev})
    flat, _ = claims.evaluate_claims(_only("b_distance_increases_with_n"),
                                     {"eval": eval_table(trend=False, rng_seed=3)})
    two, _ = claims.evaluate_claims(_only("e3_return_increases"),
                                    {"train": train_table(seeds=(0, 1))})
    for t in (steep, same, opp, flat, two):
        seen |= set(t.loc[t["role"] == "claim", "verdict"])
    assert seen == set(claims.VERDICTS)
    # an undecided crowding control says so, apart from the claim test's own seeds_needed
    rows = pd.concat([summary.reset_index(), steep, same, opp, flat, two])
    geometry = rows[(rows["role"] == "claim") & (rows["verdict"] == "geometry not ruled out")]
    assert len(geometry) and geometry["undecided_why"].str.startswith(
        "geometry, not the claim's own test (DGQL - greedy: neither different nor equivalent"
    ).all()


@pytest.mark.slow
def test_nested_study_is_the_subset_and_undecided_rows_say_why(tmp_path):
    """The nested study's verdicts are the claims on its seeds and first episodes alone, equal
    to evaluating those tables directly; undecided rows name their reason."""
    seeds = tuple(range(8))
    tables = {"eval": eval_table(seeds=seeds, variants={"dgql": seeds, "random": seeds,
                                                        "greedy": seeds}),
              "train": train_table(seeds=seeds)}
    s = claims.write_claims(CLAIMS_YAML, tables, tmp_path / "c.parquet", nested_seeds=[0, 1],
                            nested_episodes=6)
    small = claims.nested_tables(tables, [0, 1], 6)
    assert set(small["eval"]["seed"]) == {0, 1} and small["eval"]["episode"].max() == 5
    direct, _ = claims.evaluate_claims(CLAIMS_YAML, small)
    want = direct.set_index(["claim_id", "task", "role"])["verdict"]
    got = s.set_index(["claim_id", "task", "role"])["verdict_nested"]
    claim_keys = [k for k in got.index if k[2] == "claim"]
    assert [got[k] for k in claim_keys] == [want[k] for k in claim_keys]
    assert got[[k for k in got.index if k[2] != "claim"]].isna().all()
    und = s[(s["role"] == "claim") & s["verdict"].isin(claims.UNDECIDED)]
    decided = s[(s["role"] == "claim") & ~s["verdict"].isin(claims.UNDECIDED)]
    assert und["undecided_why"].notna().all() and decided["undecided_why"].isna().all()
    two = claims.evaluate_claims(_only("e3_return_increases"),
                                 {"train": train_table(seeds=(0, 1))})[0]
    assert two.loc[0, "undecided_why"].startswith("too few seeds: the test's smallest p")
    plain, _ = claims.evaluate_claims(CLAIMS_YAML, tables)
    assert plain["verdict_nested"].isna().all()
