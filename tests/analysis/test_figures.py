"""Every figure of the registry draws from the tables, degrades on missing data, reproduces."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from _synthetic import bench_table, eval_table, positions_table, train_table

from swarmscale.analysis import figures
from swarmscale.analysis.figures import _base, fig_zero_shot
from swarmscale.analysis.figures.fig1_cost import fig1_cost, fit_cost
from swarmscale.analysis.figures.fig4_training import fig4_training
from swarmscale.analysis.figures.fig5_scaling import fig5_scaling_boxplots
from swarmscale.analysis.figures.fig6_kde import fig6_kde
from swarmscale.analysis.figures.fig7_trajectories import fig7_trajectories
from swarmscale.analysis.figures.fig_ablation import fig_ablation
from swarmscale.config import load_config, validate_config

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def tables():
    return {"eval": eval_table(episodes=4), "train": train_table(episodes=60),
            "positions": positions_table(steps=8), "bench": bench_table()}


@pytest.fixture(scope="module")
def study():
    cfg = load_config([ROOT / "config" / "config.yaml", ROOT / "config" / "smoke.yaml"])
    cfg["report"].update(seed=1, n_boot=20, kde_sizes=[15, 20], trajectory_sizes=[15, 26])
    return validate_config(cfg)


def _assert_written(paths):
    assert [p.suffix for p in paths] == [".pdf", ".png"]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 1000


@pytest.mark.slow
@pytest.mark.parametrize("name", [f.name for f in figures.FIGURES])
def test_every_figure_renders(tables, tmp_path, study, name):
    _assert_written(figures.render(name, tables, tmp_path / name, study))


def test_registry_is_light_to_import():
    """The DAG imports the registry at parse time: no matplotlib, no torch."""
    code = ("import sys, swarmscale.analysis.figures.registry; "
            "print(sorted(m for m in ('matplotlib', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_every_figure_has_a_module_and_a_caption():
    for fig in figures.FIGURES:
        module = figures.module_of(fig.name)
        assert callable(module.plot) and callable(module.facts), fig.name
        caption = "ablation_figure" if not fig.own_rule else fig.name
        assert (ROOT / "report" / "captions" / f"{caption}.rst").is_file(), fig.name
    assert figures.FIGURE_NAMES == tuple(f.name for f in figures.FIGURES if f.own_rule)
    with pytest.raises(KeyError, match="unknown"):
        figures.figure("fig99")


def test_style_ships_with_the_package():
    assert _base.STYLE.is_file()
    assert _base.STYLE.parent == Path(figures.__file__).parent


@pytest.mark.slow
def test_missing_sizes_and_variants_degrade(tables, tmp_path):
    rng = np.random.default_rng(0)
    _assert_written(fig6_kde(tables["positions"], tmp_path / "kde", rng, sizes=[15, 99]))
    _assert_written(fig7_trajectories(tables["positions"], tmp_path / "traj", sizes=[15, 99]))
    only_gtp = tables["eval"][tables["eval"]["task"] == "go_to_position"]
    _assert_written(fig5_scaling_boxplots(only_gtp, tmp_path / "box"))
    _assert_written(fig_ablation(tables["eval"], {"g": ["absent"]}, tmp_path / "abl", rng,
                                 n_boot=10))
    empty = tables["eval"].iloc[:0]
    _assert_written(fig_zero_shot.fig_zero_shot(empty, tmp_path / "zs", rng, n_boot=10))
    _assert_written(fig_ablation(empty, {"g": ["k3"]}, tmp_path / "abl0", rng, n_boot=10))
    _assert_written(fig4_training(tables["train"].iloc[:0], tmp_path / "tr", rng, 10))
    _assert_written(fig1_cost(tables["bench"].iloc[:0], tmp_path / "cost"))


def test_fit_cost_recovers_line():
    b = fit_cost(bench_table())
    cen = b[b["path"] == "centralised"].iloc[0]
    assert cen["fit_a"] == pytest.approx(2e-9, rel=1e-6)
    assert cen["fit_b"] == pytest.approx(1e-5, rel=1e-6)
    assert cen["fit_r2"] == pytest.approx(1.0)


def test_geometry_is_the_study_s():
    cfg = load_config([ROOT / "config" / "config.yaml"])
    cfg["tasks"]["obstacle_avoidance"].update(goal=[0.5, 0.5], obstacle_radius=0.3)
    geo = _base.geometry(validate_config(cfg))
    assert geo["obstacle_avoidance"]["goal"] == (0.5, 0.5)
    assert geo["obstacle_avoidance"]["obstacle_radius"] == 0.3
    assert geo["obstacle_avoidance"]["obstacle_center"] == tuple(
        cfg["tasks"]["obstacle_avoidance"]["obstacle_center"])
    assert geo["go_to_position"]["obstacle_center"] is None
    assert geo["go_to_position"]["obstacle_radius"] is None


@pytest.mark.slow
def test_pdf_is_reproducible(tables, tmp_path):
    a = fig5_scaling_boxplots(tables["eval"], tmp_path / "a")
    b = fig5_scaling_boxplots(tables["eval"], tmp_path / "b")
    assert a[0].read_bytes() == b[0].read_bytes()
    assert a[1].read_bytes() == b[1].read_bytes()


def test_unknown_figure(tmp_path, study):
    with pytest.raises(KeyError, match="unknown"):
        figures.render("fig99", {}, tmp_path / "x", study)


@pytest.mark.slow
def test_fig1_uses_sweep_column(tmp_path):
    b = bench_table()
    b["sweep"] = ["n"] * 4 + ["d"] * 3 + ["k"] * 3 + ["n"] * 4 + ["d"] * 3 + ["k"] * 3
    _assert_written(fig1_cost(b, tmp_path / "cost"))


@pytest.mark.slow
def test_fit_cost_one_fit_per_method(tmp_path):
    b = pd.concat([bench_table().assign(method="act"),
                   bench_table().assign(method="swarm", median_s=lambda d: d["median_s"] * 3)])
    fits = fit_cost(b)
    assert len(fits) == 4  # 2 paths x 2 methods
    swarm = fits[(fits["method"] == "swarm") & (fits["path"] == "centralised")].iloc[0]
    assert swarm["fit_a"] == pytest.approx(6e-9, rel=1e-6)
    _assert_written(fig1_cost(b.drop(columns=["fit_a", "fit_b", "fit_r2"]), tmp_path / "cost"))


def _capture(monkeypatch):
    """Keep the figure a figure function draws (it is closed after saving otherwise)."""
    drawn = []
    real = fig_zero_shot.save

    def keep(fig, stem):
        drawn.append(fig)
        return real(fig, stem)

    monkeypatch.setattr(fig_zero_shot, "save", keep)
    return drawn


@pytest.mark.slow
def test_zero_shot_draws_main_baselines_and_the_computed_packing_floor(tables, tmp_path,
                                                                        monkeypatch, study):
    from swarmscale.analysis.packing import packing_floor

    drawn = _capture(monkeypatch)
    ev = pd.concat([tables["eval"], tables["eval"][tables["eval"]["variant"] == "dgql"]
                    .assign(variant="k3")])  # an ablation variant: not in this figure
    assert study.variants == ("dgql",) and study.baselines == ("random", "greedy")
    assert study.task_configs["go_to_position"].agent_radius == 0.05
    figures.render("fig_zero_shot", {"eval": ev}, tmp_path / "zs", study)
    (fig,) = drawn
    labels = {ln.get_label(): (ax, ln) for ax in fig.axes for ln in ax.get_lines()
              if not ln.get_label().startswith("_")}
    assert {lab.split(" (")[0] for lab in labels} == {"dgql", "greedy", "random",
                                                      "packing floor"}
    floor = [ln for lab, (_, ln) in labels.items() if lab.startswith("packing floor")]
    for ln in floor:  # one per task panel (same label, the legend keeps one)
        x, y = ln.get_data()
        assert list(y) == pytest.approx([packing_floor(int(n), 0.05) for n in x])
    # random sits alone in the strip above the broken axis, so it cannot squeeze the rest
    random_ax = next(ax for lab, (ax, _) in labels.items() if lab.startswith("random"))
    assert [ln.get_label().split(" (")[0] for ln in random_ax.get_lines()
            if not ln.get_label().startswith("_")] == ["random"]
    assert not any(lg for ax in fig.axes for lg in [ax.get_legend()] if lg is not None)
    assert len(fig.legends) == 1  # one legend, below the panels


def test_variant_colors_are_distinct_and_stable():
    names = ["dgql", "greedy", "random", "gcn", "sage", "mean", "max", "sum", "mlp", "k1", "k3",
             "k8", "layers2", "layers3"]
    colors = _base.variant_colors(names)
    assert len({str(c) for c in colors.values()}) == len(names)
    assert _base.variant_colors(["k1", "dgql"])["dgql"] == colors["dgql"]


def test_a_figure_module_with_a_declaration_is_discovered(tmp_path):
    """Adding a figure is one module (plus its caption): the registry finds it by itself."""
    from swarmscale.analysis.figures.registry import discover
    (tmp_path / "fig9_new.py").write_text(
        'import matplotlib  # never imported by discover\n'
        'FIGURE = {"tables": ("eval", "train"), "category": "New", "order": 5}\n')
    (tmp_path / "fig8_late.py").write_text('FIGURE = {"tables": ("eval",), "category": "New", '
                                          '"order": 99, "own_rule": False}\n')
    (tmp_path / "_helpers.py").write_text('FIGURE = {"tables": (), "category": "x", "order": 0}\n')
    (tmp_path / "not_a_figure.py").write_text("X = 1\n")
    found = discover(tmp_path)
    assert [(f.name, f.tables, f.category, f.own_rule) for f in found] == [
        ("fig9_new", ("eval", "train"), "New", True), ("fig8_late", ("eval",), "New", False)]


def test_a_bad_figure_declaration_names_the_module(tmp_path):
    from swarmscale.analysis.figures.registry import discover
    (tmp_path / "fig_bad.py").write_text('FIGURE = {"tables": ("eval",), "order": 1}\n')
    with pytest.raises(ValueError, match=r"fig_bad.py: FIGURE needs .*missing \['category'\]"):
        discover(tmp_path)
    (tmp_path / "fig_bad.py").write_text('FIGURE = {"tables": ("eval",), "category": NAME, '
                                        '"order": 1}\n')
    with pytest.raises(ValueError, match="fig_bad.py: FIGURE must be a literal"):
        discover(tmp_path)


def test_the_readme_figure_recipe_is_found_and_draws(tables, tmp_path, study):
    """The README's figure recipe, as written there, is one complete figure module."""
    import importlib.util
    import re

    from swarmscale.analysis.figures import _base
    from swarmscale.analysis.figures.registry import discover

    readme = (ROOT / "README.md").read_text()
    code = re.search(r'```python\n("""Figure 8.*?)```', readme, re.S)
    assert code, "README: the figure recipe's code block is missing"
    path = tmp_path / "fig8_recipe.py"
    path.write_text(code.group(1))
    (found,) = discover(tmp_path)
    assert (found.name, found.tables, found.category) == ("fig8_recipe", ("eval",),
                                                          "Zero-shot scaling")
    spec = importlib.util.spec_from_file_location("fig8_recipe", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    settings = _base.Settings.from_study(study, np.random.default_rng(0))
    _assert_written(module.plot(tables, tmp_path / "fig8", settings))
    assert module.facts(tables, "dgql")
