from pathlib import Path

import pytest
from _synthetic import bench_table, eval_table, positions_table, train_table

from swarmscale.analysis import claims, figures, report
from swarmscale.config import config_hash

ROOT = Path(__file__).resolve().parents[2]
CLAIMS_YAML = ROOT / "config" / "claims.yaml"
pytestmark = pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")


@pytest.fixture(scope="module")
def claims_and_detail():
    return claims.evaluate_claims(ROOT / "config" / "claims.yaml",
                                  {"eval": eval_table(episodes=6),
                                   "train": train_table(seeds=tuple(range(8)))})


@pytest.fixture(scope="module")
def claims_df(claims_and_detail):
    return claims_and_detail[0]


def test_claims_page_has_one_folded_line_per_row(claims_and_detail, tmp_path):
    claims_df, detail = claims_and_detail
    page = report.claims_table(claims_df, "html", detail=detail)
    assert page.startswith("<!DOCTYPE html>") and page.count("<details ") == len(claims_df)
    assert page.count("<tr>") == 10  # the e1 sensitivity grid: header and 3 x 3 cells
    for word in ("explained by geometry", "reproduced", "negative control", "difference",
                 "seeds, n = 4", "episodes, n = 6", "b_degradation", "exploratory"):
        assert word in page, word
    assert report.VERDICT_COLOURS["explained by geometry"] in page
    assert "Sensitivity of the onset" in page and "window=50, threshold=0.5" in page
    out = report.write_claims_table(claims_df, tmp_path / "claims.html", detail=detail)
    assert out.read_text() == page


def test_claims_front_page_rst_renders(claims_and_detail, tmp_path):
    from docutils.core import publish_parts

    claims_df, detail = claims_and_detail
    rst = report.claims_table(claims_df, "rst", detail=detail)
    html = publish_parts(rst, writer_name="html", settings_overrides={"report_level": 2,
                                                                      "halt_level": 2})["body"]
    n_claim_rows = int((claims_df["role"] == "claim").sum())
    assert html.count("<details ") == n_claim_rows  # the claim rows, one short line each
    assert html.startswith("<p>Claims (") and f"({n_claim_rows} claim rows" in html
    assert "report/claims.html" in html
    md = report.claims_table(claims_df, "md")
    assert md.count("\n|") == len(claims_df) + 2  # header, rule, one line per row
    out = report.write_claims_table(claims_df, tmp_path / "claims.md")
    assert out.read_text().startswith("Claims (")
    with pytest.raises(ValueError, match="fmt"):
        report.claims_table(claims_df, "pdf")


def test_captions_state_counts_and_verdicts(claims_df, tmp_path):
    from docutils.core import publish_parts

    tables = {"eval": eval_table(episodes=6), "train": train_table(episodes=30),
              "positions": positions_table(steps=3), "bench": bench_table()}
    paths = report.write_captions(tables, claims_df, tmp_path, CLAIMS_YAML, "dgql")
    assert [p.stem for p in paths] == [f.name for f in figures.FIGURES]
    fig5 = (tmp_path / "fig5_scaling.rst").read_text()
    assert "4 seeds" in fig5 and "6 episodes per (seed, N)" in fig5
    assert "b_distance_increases_with_n" in fig5 and "reproduced" in fig5
    assert "negative control" not in fig5  # captions list the claim rows only
    assert "30 episodes" in (tmp_path / "fig4_training.rst").read_text()
    for p in paths:
        publish_parts(p.read_text(), writer_name="html",
                      settings_overrides={"report_level": 2, "halt_level": 2})


def test_figure_claims_come_from_claims_yaml():
    ids = report.figure_claims(CLAIMS_YAML)
    assert set(ids) == {f.name for f in figures.FIGURES}
    assert ids["fig1_cost"] == ()
    assert ids["fig4_training"] == (
        "e1_learning_onset_go_to_position", "e2_learning_onset_obstacle", "e3_return_increases",
        "e4_loss_decreases", "e34_effective_learning", "e5_obstacle_variability_shrinks")
    assert ids["fig5_scaling"] == (
        "a1_functional_vs_random", "a2_functional_vs_start", "b_distance_increases_with_n",
        "c1_near_zero_contacts", "c2_near_zero_paper_count", "d_degradation_accelerates")
    assert ids["fig6_kde"] == ("f_wider_berth_to_obstacle", "g1_more_dispersed_raw",
                               "g2_more_dispersed_per_sqrt_n")
    assert ids["fig7_trajectories"] == ("f_wider_berth_to_obstacle",)
    assert ids["fig_zero_shot"] == ("a1_functional_vs_random", "b_distance_increases_with_n",
                                    "d_degradation_accelerates", "h1_dgql_vs_greedy",
                                    "h2_dgql_vs_mlp")
    assert ids["fig_ablation"] == ("i_receptive_field_limits_scaling",)


def test_a_claim_naming_an_unknown_figure_fails():
    doc = {"claims": [{"id": "x", "text": "t", "tasks": ["go_to_position"], "table": "eval",
                       "metric": "terminal_distance", "test": "trend_over_n",
                       "direction": "greater", "min_effect": 0.01,
                       "min_effect_reason": "r", "figures": ["fig99"]}]}
    with pytest.raises(ValueError, match=r"claims\[x\]\.figures: unknown figure"):
        report.figure_claims(doc)


def test_provenance_block(tmp_path):
    cfg = {"report": {"seed": 1, "n_boot": 10}, "model": {"k": 5}}
    text = report.provenance_rst(cfg, {"eval": "ffff"}, commit="abc")
    assert config_hash(cfg) in text
    assert "numpy" in text and "``abc``" in text and "differs" in text
    assert config_hash(cfg) == config_hash({"model": {"k": 5}, **cfg})
    out = report.write_provenance(cfg, tmp_path / "prov.rst", {"missing": tmp_path / "x.parquet"})
    assert out.read_text().startswith(":config hash:")
