"""The claim tests: one function per ``test:`` of ``config/claims.yaml``.

Each test turns the rows of one (claim, task) into an :class:`Outcome`: one
p-value per direction, the effect with its interval, the unit of
replication, the smallest p the design can give, detail rows, and a sentence.
The array-level cores (:func:`slope_result`, :func:`hinge_result`,
:func:`onset_tost`, :func:`per_seed_rho`, :func:`sd_log_ratios`) are the
same functions ``tests/analysis/test_calibration.py`` runs on null designs.
:mod:`swarmscale.analysis.claims` runs these tests per role, adjusts families and
decides the verdicts.

Tests (:data:`TESTS`):

``per_n``
    At each N, the mean of ``metric - reference`` over seeds and episodes,
    with the reference another column (``against: {column: ...}``), a
    constant (``{threshold: ...}``), a baseline's per-episode mean
    (``{variant: random}``; one-sample on the paired difference, tested by the
    two-way bootstrap-t over seeds and starts, which keeps its level when a few
    starts fail or counts are overdispersed) or a learned variant with its own
    seeds (``{variant: mlp}``; two-sample, shared episodes, generalised t).
    ``require: all_sizes`` (default) is an intersection-union
    test: the claim's p is the largest per-N p, no adjustment across N; its
    opposite ("fails at some N") is a union and is Holm-adjusted across N.
    ``require: any_size`` swaps the two.
``trend_over_n``
    The OLS slope of the metric on N over the zero-shot sizes, tested as a
    contrast with a shared per-N part from the lack of fit of a line.
``acceleration``
    The coefficient of ``max(0, N - knot)`` in ``y ~ 1 + N + N^2 + max(0, N
    - knot)``: an acceleration at the knot that a smooth convex (quadratic)
    curve does not explain. The piecewise-linear slope change (no quadratic
    term) is reported beside it as a description.
``learning_onset``
    Onset per seed from the greedy validation curve
    (:func:`swarmscale.analysis.stats.learning_onset`), equivalence with the paper's
    band by two exact sign tests (TOST on the median); the band is clipped to
    the onsets the training length can show. A sensitivity grid over window
    and threshold goes to the detail table.
``trend_over_episodes``
    Per-seed Spearman rho of the metric vs training episode, exact sign test.
``variability_shrinks``
    Per-seed log ratio of the point-to-point variability of the greedy
    validation return (:func:`swarmscale.analysis.robust.difference_scale`: the
    SD of its second differences after excluding outlying ones, so a learning
    step or a drift inside a window is not counted) in the late window to the
    mid-training window
    (windows of equal length, so the ratio is symmetric under no change),
    exact sign test.
``slope_vs_variants``
    Per variant, its slope on N minus the paper policy's (independent seeds,
    shared episodes); Holm across variants.

Every test also returns a **robust companion** (:mod:`swarmscale.analysis.robust`):
the exact sign test of the per-seed values of the same contrast (one group),
or the exact Mann-Whitney test of both groups' per-seed values (two groups);
tests that are already sign tests over seeds are their own companion. And a
**planner**: the seeds that would give power 0.8 at the claim's stated
``min_effect`` (:mod:`swarmscale.analysis.power`), at the alpha the claims
layer hands it.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats

from swarmscale.analysis import power, robust, stats

__all__ = [
    "NotTestedError", "Outcome", "Companion", "Context", "Subject", "Cube", "TESTS",
    "slope_result", "hinge_result", "onset_tost", "per_seed_rho", "sd_log_ratios",
    "per_seed_contrast", "per_n_result", "iu_combine", "equivalence_outcome",
]

DEFAULT_BASELINES = ("random", "greedy")
LEVEL = 0.95


class NotTestedError(Exception):
    """The data cannot test this claim (missing variant, table, column or sizes)."""


@dataclass(frozen=True)
class Companion:
    """The robust companion of a row's test: same question, per-seed (or rank) form.

    Attributes:
        test: The test in words.
        p_claim, p_opposite: One-sided p in the claim's and the opposite direction
            (after the same rule across N or variants as the main test).
        effect, ci_low, ci_high: Median (or Hodges-Lehmann shift) with its exact interval.
        min_p: Smallest p the design can give.
        same_as_main: The main test already is a sign test over seeds.
    """

    test: str
    p_claim: float
    p_opposite: float
    effect: float
    ci_low: float
    ci_high: float
    min_p: float
    same_as_main: bool = False


@dataclass
class Outcome:
    """What one test returns before the family's Holm step.

    Attributes:
        statistic: Test statistic (t, or a count of seeds for sign tests).
        df: Effective degrees of freedom of a t statistic (NaN for exact tests).
        p_claim: One p-value for the claim's direction (after any step across N).
        p_opposite: The same for the opposite direction.
        effect, ci_low, ci_high, effect_name: The effect with its 95% interval.
        unit: ``seeds`` or ``episodes``.
        n_units: Units of the tested policy; ``n_units_reference`` those of a
            compared variant with its own seeds.
        min_p: Smallest p-value the design can produce (0 for t-tests; 1 / (B + 1)
            for a bootstrap of B resamples).
        detail: One paragraph in plain words.
        rows: Detail-table rows (per N, per variant, per sensitivity cell).
        crossed: The binding crossed-design result.
        two_sided: Whether the floor and seeds-needed are for a two-sided test.
        robust: The robust companion.
        seeds_for: ``(alpha, episode_factor=1)`` -> seeds (per group) giving power
            0.8 at the claim's ``min_effect`` (with ``episode_factor`` times the
            evaluation episodes); ``None`` inside when no number of seeds does.
        method: How the main p-value was computed (e.g. ``two-way bootstrap-t``).
        unit_values: One contrast value per unit (seed, or episode for a
            deterministic policy), for the robust companions of derived rows.
    """

    statistic: float
    df: float
    p_claim: float
    p_opposite: float
    effect: float
    ci_low: float
    ci_high: float
    effect_name: str
    unit: str
    n_units: int
    detail: str
    min_p: float = 0.0
    n_units_reference: int | None = None
    rows: list[dict[str, Any]] = field(default_factory=list)
    crossed: stats.CrossedResult | None = None
    two_sided: bool = False
    robust: Companion | None = None
    seeds_for: Callable[..., int | None] | None = None
    method: str = ""
    unit_values: np.ndarray | None = None


@dataclass(frozen=True)
class Context:
    """Shared evaluation settings.

    Attributes:
        n_train: Training swarm size.
        baselines: Policies without training (their seeds are not training runs).
        seed: Base seed of every bootstrap; each test draws from its own stream,
            keyed by what it tests, so no row depends on the order of the others.
        n_boot: Bootstrap resamples of the per-N tests.
    """

    n_train: int
    baselines: tuple[str, ...] = DEFAULT_BASELINES
    seed: int = 20251101
    n_boot: int = 2000

    def rng(self, *keys: Any) -> np.random.Generator:
        """A Generator for one test, from ``seed`` and a stable digest of ``keys``."""
        digest = hashlib.sha256(repr(keys).encode()).digest()
        return np.random.default_rng([int(self.seed), *np.frombuffer(digest[:16], np.uint32)])


@dataclass(frozen=True)
class Subject:
    """What a row tests: one variant's rows, or the per-episode difference of two."""

    variant: str
    minus: str | None = None

    @property
    def label(self) -> str:
        """Name used in the detail text."""
        return self.variant if self.minus is None else f"{self.variant} - {self.minus}"


# --------------------------------------------------------------------------- data helpers


def _table(tables: Mapping[str, pd.DataFrame], claim: Mapping[str, Any]) -> pd.DataFrame:
    name = claim["table"]
    df = tables.get(name)
    if df is None or len(df) == 0:
        raise NotTestedError(f"table {name!r} is missing or empty")
    if claim["metric"] not in df.columns:
        raise NotTestedError(f"column {claim['metric']!r} is not in table {name!r}")
    return df


def _rows(tables: Mapping[str, pd.DataFrame], claim: Mapping[str, Any], task: str,
          variant: str) -> pd.DataFrame:
    df = _table(tables, claim)
    sub = df[(df["task"] == task) & (df["variant"] == variant)]
    if len(sub) == 0:
        raise NotTestedError(f"variant {variant!r} has no rows for task {task!r} in "
                             f"{claim['table']!r}")
    if sub[claim["metric"]].notna().sum() == 0:
        raise NotTestedError(f"column {claim['metric']!r} is all NaN for {variant} on {task}")
    return sub


def _select_sizes(df: pd.DataFrame, claim: Mapping[str, Any], ctx: Context) -> list[int]:
    available = sorted(int(n) for n in df["n_agents"].dropna().unique())
    spec = claim.get("sizes", "zero_shot")
    if spec == "zero_shot":
        sizes = [n for n in available if n > ctx.n_train]
    elif spec == "all":
        sizes = available
    else:
        sizes = [int(n) for n in spec if int(n) in available]
    if not sizes:
        raise NotTestedError(f"no evaluated sizes match sizes={spec!r} (have {available})")
    return sizes


def _metric(df: pd.DataFrame, claim: Mapping[str, Any], column: str | None = None) -> pd.Series:
    y = df[column or claim["metric"]].astype(float)
    if claim.get("normalise", "none") == "sqrt_n":
        return y / np.sqrt(df["n_agents"].astype(float))
    return y


@dataclass(frozen=True)
class Cube:
    """One variant's evaluation values as a complete array ``y[seed, size, episode]``."""

    y: np.ndarray
    seeds: tuple[int, ...]
    sizes: tuple[int, ...]
    episodes: tuple[int, ...]
    deterministic: bool

    @property
    def unit(self) -> str:
        """``episodes`` for a policy whose seeds are identical, else ``seeds``."""
        return "episodes" if self.deterministic else "seeds"

    @property
    def n_units(self) -> int:
        """Number of independent units of the cube."""
        return len(self.episodes) if self.deterministic else len(self.seeds)


def _cube(df: pd.DataFrame, claim: Mapping[str, Any], sizes: Sequence[int],
          column: str | None = None, baseline: bool = False) -> Cube:
    """Complete seeds x sizes x episodes array; a baseline's identical seeds collapse to one.

    Only a baseline collapses: the seeds of a learned variant are independent
    training runs even when they happen to agree (then the seed part is 0). A
    baseline with one seed (evaluated once per episode) is deterministic too.
    """
    d = df[df["n_agents"].isin(sizes)].assign(_y=_metric(df, claim, column))
    mean = d.groupby(["seed", "n_agents", "episode"])["_y"].mean()
    seeds = sorted(mean.index.get_level_values("seed").unique())
    episodes = sorted(mean.index.get_level_values("episode").unique())
    full = pd.MultiIndex.from_product([seeds, list(sizes), episodes],
                                      names=["seed", "n_agents", "episode"])
    y = mean.reindex(full).to_numpy(float).reshape(len(seeds), len(sizes), len(episodes))
    ep_ok = np.all(np.isfinite(y), axis=(0, 1))
    if ep_ok.sum() == 0:  # rather drop seeds than every episode
        seed_ok = np.all(np.isfinite(y), axis=(1, 2))
        y, seeds = y[seed_ok], [s for s, k in zip(seeds, seed_ok, strict=True) if k]
        ep_ok = np.all(np.isfinite(y), axis=(0, 1))
    y, episodes = y[:, :, ep_ok], [e for e, k in zip(episodes, ep_ok, strict=True) if k]
    if y.size == 0:
        raise NotTestedError("no episode is complete over every seed and size")
    # a policy without training whose seeds agree row for row is one policy; stored
    # once (a single seed) it is that policy too
    deterministic = baseline and (len(seeds) == 1 or bool(np.all(y == y[:1])))
    if deterministic:
        y, seeds = y[:1], seeds[:1]
    return Cube(y, tuple(int(s) for s in seeds), tuple(int(n) for n in sizes),
                tuple(int(e) for e in episodes), deterministic)


def _align(a: Cube, b: Cube) -> tuple[Cube, Cube]:
    """Restrict two cubes to their common sizes and episodes."""
    sizes = [n for n in a.sizes if n in b.sizes]
    eps = [e for e in a.episodes if e in b.episodes]
    if not sizes or not eps:
        raise NotTestedError("the two policies share no evaluated (N, episode)")

    def cut(c: Cube) -> Cube:
        i = [c.sizes.index(n) for n in sizes]
        j = [c.episodes.index(e) for e in eps]
        return Cube(c.y[:, i][:, :, j], c.seeds, tuple(sizes), tuple(eps), c.deterministic)

    return cut(a), cut(b)


def _subject_cube(tables, claim, task, subject: Subject, ctx: Context,
                  sizes: Sequence[int] | None = None) -> Cube:
    """The cube of a subject: a variant, or ``variant - minus`` paired per episode."""
    df = _rows(tables, claim, task, subject.variant)
    sizes = list(sizes) if sizes is not None else _select_sizes(df, claim, ctx)
    a = _cube(df, claim, sizes, baseline=subject.variant in ctx.baselines)
    if subject.minus is None:
        return a
    b = _cube(_rows(tables, claim, task, subject.minus), claim, sizes,
              baseline=subject.minus in ctx.baselines)
    a, b = _align(a, b)
    ref = b.y.mean(axis=0, keepdims=True)  # a baseline's per-episode value (mean over its seeds)
    y = a.y - ref
    det = a.deterministic
    return Cube(y, a.seeds, a.sizes, a.episodes, det)


def _one_sided(direction: str) -> str:
    if direction not in ("less", "greater"):
        raise ValueError(f"direction: expected less | greater here, got {direction!r}")
    return direction


def _opposite(direction: str) -> str:
    return "greater" if direction == "less" else "less"


def fmt(x: Any, digits: int = 3, missing: str | None = None) -> str:
    """A number for the detail text: 3 significant digits, ``never`` for +inf, ``nan``.

    Args:
        x: The number.
        digits: Significant digits.
        missing: When given, the text of a non-finite value instead (the report's
            tables leave such cells blank with ``""``); a value that is not a
            number is then shown as it is.

    """
    if missing is not None:
        try:
            v = float(x)
        except (TypeError, ValueError):
            return str(x)
        return missing if not np.isfinite(v) else f"{v:.{digits}g}"
    if x is None:
        return "nan"
    x = float(x)
    if np.isinf(x):
        return "never" if x > 0 else "-inf"
    return "nan" if not np.isfinite(x) else f"{x:.{digits}g}"


def fmt_p(x: float) -> str:
    """A p-value for the detail text (``<1e-4`` below that)."""
    return "nan" if not np.isfinite(x) else ("<1e-4" if x < 1e-4 else f"{x:.2g}")


def _directional(res: stats.CrossedResult, direction: str,
                 two_sided: bool) -> tuple[float, float]:
    """(p in the claim's direction, p in the opposite one), two-sided doubled when asked."""
    p_c, p_o = res.p_value(direction), res.p_value(_opposite(direction))
    if two_sided:
        p_c, p_o = min(1.0, 2 * p_c), min(1.0, 2 * p_o)
    return p_c, p_o


def _units(cube: Cube, ref: Cube | None = None) -> str:
    if ref is not None:
        return f"{len(cube.seeds)} vs {len(ref.seeds)} seeds"
    if cube.deterministic:
        return "1 policy (its seeds give identical rows)"
    return f"{len(cube.seeds)} seeds"


def _df(x: float) -> str:
    return "inf" if np.isinf(x) else fmt(x, 2)


def _variance_note(res: stats.CrossedResult) -> str:
    parts = {k: v for k, v in res.components.items() if v > 0}
    total = sum(parts.values())
    if total <= 0:
        return "zero variance"
    share = ", ".join(f"{k.replace('_', ' ')} {100 * v / total:.0f}%" for k, v in parts.items())
    return f"variance from {share}"


# --------------------------------------------------------------------------- pure tests
# The array-level core of each test: the claims below and tests/analysis/test_calibration.py
# call the same functions.


def slope_result(groups: Sequence[np.ndarray], sizes: Sequence[float]) -> stats.CrossedResult:
    """groups: arrays (n_seeds, n_sizes, n_episodes); OLS slope on N (difference for two groups).

    The shared per-N part comes from the lack of fit of a line (>= 3 sizes).
    """
    x = np.asarray(sizes, float)
    design = stats.linear_design(x)
    return stats.crossed_contrast(list(groups), stats.slope_contrast(design, 1) / x.std(),
                                  design if x.size >= 3 else None)


def hinge_result(groups: Sequence[np.ndarray], sizes: Sequence[float],
                 knot: float) -> stats.CrossedResult:
    """groups: arrays (n_seeds, n_sizes, n_episodes); the hinge coefficient beyond a quadratic.

    The coefficient of ``max(0, N - knot)`` in ``y ~ 1 + N + N^2 + max(0, N - knot)``,
    with the shared per-N part from that model's lack of fit.
    """
    design = stats.linear_design(np.asarray(sizes, float), knot=knot, quadratic=True)
    return stats.crossed_contrast(list(groups), stats.slope_contrast(design, 3), design)


def onset_tost(onsets: np.ndarray, lo_b: float, hi_b: float) -> tuple[float, float, float]:
    """onsets: array (n_seeds,); (TOST p, p outside the band, seeds inside) for [lo_b, hi_b].

    Two exact sign tests on the median: above ``lo_b`` and below ``hi_b``;
    the equivalence p is the larger. "Outside" is the smaller of the two
    opposite sign tests, doubled.
    """
    p_above_lo = stats.sign_test(onsets, "greater", lo_b).p_value
    p_below_hi = stats.sign_test(onsets, "less", hi_b).p_value
    p_out = min(1.0, 2 * min(stats.sign_test(onsets, "greater", hi_b).p_value,
                             stats.sign_test(onsets, "less", lo_b).p_value))
    inside = float(np.sum((onsets >= lo_b) & (onsets <= hi_b)))
    return max(p_above_lo, p_below_hi), p_out, inside


def per_seed_rho(episodes: np.ndarray, curves: np.ndarray) -> np.ndarray:
    """episodes: array (n,), curves: array (n_seeds, n); Spearman rho of each non-flat curve."""
    out = []
    for row in np.asarray(curves, float):
        ok = np.isfinite(row)
        if ok.sum() >= 3 and np.ptp(row[ok]) > 0:
            out.append(scipy.stats.spearmanr(episodes[ok], row[ok]).statistic)
    return np.array(out, float)


def sd_log_ratios(episodes: np.ndarray, curves: np.ndarray, mid: slice,
                  late: slice) -> np.ndarray:
    """curves: array (n_seeds, n); per seed log(variability in ``late`` / in ``mid``).

    Variability is :func:`swarmscale.analysis.robust.difference_scale`, the SD of
    a window's second differences after excluding outlying ones: a learning step
    or a drift inside a window does not count (the SD around a straight line
    counted a step in full, so an onset inside the mid window read as
    "variability shrinks").
    ``episodes`` is kept for the contract (equally spaced validation points).
    """
    out = []
    for row in np.asarray(curves, float):
        a = robust.difference_scale(row[mid])
        b = robust.difference_scale(row[late])
        if np.isfinite(a) and np.isfinite(b) and a > 0 and b > 0:
            out.append(math.log(b / a))
    return np.array(out, float)


def per_seed_contrast(y: np.ndarray, contrast: np.ndarray | None = None) -> np.ndarray:
    """y: array (n_seeds, n_sizes, n_episodes); each seed's contrast averaged over episodes.

    The one number per seed that the robust companion's sign test uses (its
    mean, OLS slope or hinge over the shared episodes).

    Shapes:
        y: (S, J, E); contrast: (J,) -> (S,).
    """
    a = np.asarray(y, float)
    c = np.full(a.shape[1], 1.0 / a.shape[1]) if contrast is None else np.asarray(contrast)
    return np.einsum("sje,j->s", a, c) / a.shape[2]


def _units_values(cube_y: np.ndarray, deterministic: bool,
                  contrast: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """Per-seed contrast values, or per-episode ones for a deterministic policy."""
    if deterministic:
        a = np.asarray(cube_y, float)
        c = np.full(a.shape[1], 1.0 / a.shape[1]) if contrast is None else np.asarray(contrast)
        return np.einsum("sje,j->e", a, c) / a.shape[0], "episodes"
    return per_seed_contrast(cube_y, contrast), "seeds"


def _companion(res: robust.RankResult, direction: str, two_sided: bool = False,
               same_as_main: bool = False) -> Companion:
    p_c, p_o = res.p_value(direction), res.p_value(_opposite(direction))
    if two_sided:
        p_c, p_o = min(1.0, 2 * p_c), min(1.0, 2 * p_o)
    return Companion(res.test, p_c, p_o, res.estimate, res.ci_low, res.ci_high,
                     res.min_p * (2 if two_sided else 1), same_as_main)


def _self_companion(test: str, p_c: float, p_o: float, effect: float, lo: float, hi: float,
                    min_p: float) -> Companion:
    return Companion(f"{test} (the main test is already one)", p_c, p_o, effect, lo, hi, min_p,
                     True)


def _min_effect(claim: Mapping[str, Any]) -> float | None:
    v = claim.get("min_effect")
    return None if v is None else abs(float(v))


def _crossed_planner(results: Sequence[stats.CrossedResult], effect: float | None,
                     two_sided: bool) -> Callable[..., int | None] | None:
    """(alpha, episode_factor) -> seeds per group so that *each* result reaches power 0.8."""
    if effect is None or not results:
        return None

    def plan(alpha: float, episode_factor: float = 1.0) -> int | None:
        need = [r.seeds_needed(alpha, effect=effect, two_sided=two_sided,
                               episode_factor=episode_factor) for r in results]
        return None if any(n is None for n in need) else max(need)

    return plan


def iu_combine(pc: np.ndarray, po: np.ndarray, require: str) -> tuple[np.ndarray, np.ndarray,
                                                                      float, float, int]:
    """Per-N p-values -> (adjusted claim p, adjusted opposite p, claim p, opposite p, worst N).

    ``all_sizes``: intersection-union for the claim (its p is the largest per-N p,
    no adjustment), a union with Holm across N for the opposite; ``any_size``
    swaps the two.
    """
    if require == "all_sizes":
        adj_c, adj_o = pc.copy(), stats.holm(po)[0]
        return adj_c, adj_o, float(pc.max()), float(adj_o.min()), int(np.argmax(pc))
    adj_c, adj_o = stats.holm(pc)[0], po.copy()
    return adj_c, adj_o, float(adj_c.min()), float(po.max()), int(np.argmin(adj_c))


def per_n_result(y: np.ndarray, ref: np.ndarray | None, rng: np.random.Generator,
                 n_boot: int) -> stats.CrossedResult:
    """y: array (n_seeds, n_episodes) at one N; the per-N test of its mean (or difference).

    One group (``ref`` None; ``y`` already minus any paired reference): the
    two-way bootstrap-t over seeds and starts
    (:func:`swarmscale.analysis.stats.crossed_bootstrap`). Two groups of
    independent seeds on shared episodes (``ref`` given): the generalised t
    (:func:`swarmscale.analysis.stats.crossed_contrast`), conservative for small
    unequal groups (3 vs 8 seeds, 3x the spread), where a bootstrap of 3 seeds
    is not.
    """
    if ref is None:
        return stats.crossed_bootstrap(y, rng, n_boot)
    return stats.crossed_contrast([y, ref])


# --------------------------------------------------------------------------- eval tests


def _test_per_n(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    two_sided = claim.get("alternative", "one-sided") == "two-sided"
    against = claim["against"] or {}
    require = claim.get("require", "all_sizes")
    df = _rows(tables, claim, task, subject.variant)
    sizes = _select_sizes(df, claim, ctx)
    cube = _cube(df, claim, sizes, baseline=subject.variant in ctx.baselines)
    ref_cube, shift, ref_name = None, None, ""
    if "variant" in against:
        ref_name = str(against["variant"])
        other = _cube(_rows(tables, claim, task, ref_name), claim, sizes,
                      baseline=ref_name in ctx.baselines)
        cube, other = _align(cube, other)
        if ref_name in ctx.baselines:  # a policy without training: its per-episode mean
            shift = other.y.mean(axis=0, keepdims=True)
        else:
            ref_cube = other
    elif "column" in against:
        ref_name = str(against["column"])
        if ref_name not in df.columns:
            raise NotTestedError(f"column {ref_name!r} is not in table {claim['table']!r}")
        other = _cube(df, claim, sizes, column=ref_name, baseline=True)
        cube, other = _align(cube, other)
        if other.y.shape != cube.y.shape:
            other = Cube(np.broadcast_to(other.y, cube.y.shape), cube.seeds, cube.sizes,
                         cube.episodes, cube.deterministic)
        shift = other.y
    else:
        ref_name = f"threshold {float(against['threshold']):g}"
        shift = np.float64(float(against["threshold"]))
    rows, results, comps = [], [], []
    y_all = cube.y if shift is None else cube.y - shift
    if ref_cube is None:
        if y_all.shape[0] < 2 and y_all.shape[2] < 2:
            raise NotTestedError("one seed and one episode: no variance to test against")
        boots = stats.crossed_bootstrap_per_size(
            y_all, ctx.rng(claim["id"], task, subject.label), ctx.n_boot)
    for j, n in enumerate(cube.sizes):
        ya = y_all[:, j, :]
        if ref_cube is None:
            res = boots[j]
            values, unit_word = _units_values(ya[:, None, :], cube.deterministic)
            comp = robust.sign_companion(values, unit_word)
        else:
            if min(ya.shape[0], ref_cube.y.shape[0]) < 2:
                raise NotTestedError(f"comparing two learned policies needs >= 2 seeds each "
                                     f"(have {ya.shape[0]} and {ref_cube.y.shape[0]})")
            res = per_n_result(ya, ref_cube.y[:, j, :], ctx.rng(), ctx.n_boot)
            comp = robust.rank_companion(ya.mean(axis=1), ref_cube.y[:, j, :].mean(axis=1))
        p_c, p_o = _directional(res, direction, two_sided)
        lo, hi = res.ci(LEVEL)
        results.append(res)
        comps.append(comp)
        rows.append(dict(n_agents=n, against=ref_name, statistic=res.t, df=res.df, p_value=p_c,
                         p_opposite=p_o, effect=res.estimate, effect_ci_low=lo,
                         effect_ci_high=hi, unit=cube.unit, n_units=cube.n_units))
    pc = np.array([r["p_value"] for r in rows])
    po = np.array([r["p_opposite"] for r in rows])
    adj_c, adj_o, p_claim, p_opp, worst = iu_combine(pc, po, require)
    for r, c, o in zip(rows, adj_c, adj_o, strict=True):
        r["p_adjusted"], r["p_opposite_adjusted"] = float(c), float(o)
    # the companion under the same rule across N
    rc = np.array([_companion(c, direction, two_sided).p_claim for c in comps])
    ro = np.array([_companion(c, direction, two_sided).p_opposite for c in comps])
    _, _, rp_claim, rp_opp, rworst = iu_combine(rc, ro, require)
    wc = _companion(comps[rworst], direction, two_sided)
    companion = Companion(f"{wc.test} per N, the same rule across N", rp_claim, rp_opp,
                          wc.effect, wc.ci_low, wc.ci_high, wc.min_p)
    w, res = rows[worst], results[worst]
    alpha = claim["alpha"]
    n_sig = int(np.sum(adj_c < alpha))
    n_opp = int(np.sum(adj_o < alpha))
    word = {"less": "below", "greater": "above"}[direction]
    label = claim["metric"] + (" / sqrt(N)" if claim.get("normalise") == "sqrt_n" else "")
    per_n = "; ".join(f"N={r['n_agents']}: {fmt(r['effect'])} [{fmt(r['effect_ci_low'])}, "
                      f"{fmt(r['effect_ci_high'])}]" for r in rows)
    if ref_cube is not None:
        how = ("two-sample, independent seeds, shared episodes, generalised (Behrens-Fisher) "
               "t over the seed and episode parts")
        method = "generalized t"
    else:
        how = (f"one-sample on the paired difference, two-way bootstrap-t over seeds and starts "
               f"({ctx.n_boot} resamples)")
        method = "two-way bootstrap-t"
    rule = ("the claim must hold at every N: its p is the largest per-N p (intersection-union), "
            "failing at some N is Holm-adjusted across N" if require == "all_sizes"
            else "the claim needs one N: Holm across N")
    detail = (
        f"{subject.label} {label} minus {ref_name} is significantly {word} zero at {n_sig} of "
        f"{len(rows)} sizes and significantly the other way at {n_opp} "
        f"({'two' if two_sided else 'one'}-sided test per N over {_units(cube, ref_cube)} x "
        f"{len(cube.episodes)} episodes, {how}; {rule}). "
        f"Least favourable N={w['n_agents']}: {fmt(w['effect'])} (95% CI "
        f"{fmt(w['effect_ci_low'])} to {fmt(w['effect_ci_high'])}, t = {fmt(w['statistic'])},"
        f" {_variance_note(res)}). Mean difference per N: {per_n}."
    )
    if "verdict_basis" in claim:
        detail += (" The verdict of this paper claim rests on this row." if claim["verdict_basis"]
                   else " Reported for comparison; the verdict of this paper claim rests on "
                   "another row of its family.")
    return Outcome(
        statistic=float(w["statistic"]), df=float(w["df"]), p_claim=p_claim, p_opposite=p_opp,
        effect=float(w["effect"]), ci_low=float(w["effect_ci_low"]),
        ci_high=float(w["effect_ci_high"]),
        effect_name=f"mean {label} of {subject.label} minus {ref_name} at N={w['n_agents']}",
        unit=cube.unit, n_units=cube.n_units,
        n_units_reference=None if ref_cube is None else len(ref_cube.seeds),
        detail=detail, rows=rows, crossed=res, two_sided=two_sided,
        min_p=max(r.min_p for r in results) * (2 if two_sided else 1), robust=companion,
        seeds_for=None if cube.deterministic else _crossed_planner(results, _min_effect(claim),
                                                                   two_sided),
        method=method,
    )


def _trend_cube(claim, task, tables, ctx, subject: Subject, min_sizes: int) -> Cube:
    df = _rows(tables, claim, task, subject.variant)
    sizes = _select_sizes(df, claim, ctx)
    if len(sizes) < min_sizes:
        raise NotTestedError(f"{claim['test']} needs >= {min_sizes} sizes, have {sizes}")
    cube = _subject_cube(tables, claim, task, subject, ctx, sizes)
    if cube.y.shape[0] * cube.y.shape[2] < 2:
        raise NotTestedError("one seed and one episode: no variance to test against")
    return cube


def _contrast_companion(cube: Cube, contrast: np.ndarray, direction: str,
                        what: str) -> tuple[Companion, np.ndarray]:
    values, unit_word = _units_values(cube.y, cube.deterministic, contrast)
    comp = _companion(robust.sign_companion(values, unit_word), direction)
    return Companion(f"{comp.test} on the per-{unit_word[:-1]} {what}", comp.p_claim,
                     comp.p_opposite, comp.effect, comp.ci_low, comp.ci_high,
                     comp.min_p), values


def equivalence_outcome(diff: Outcome, margin: float, alpha: float) -> Outcome:
    """The TOST row of a controlled claim: is the difference to greedy inside +-margin?

    Two one-sided tests on the difference row's crossed result
    (:meth:`swarmscale.analysis.stats.CrossedResult.equivalence_p`), with the
    ``1 - 2 alpha`` interval that the TOST inverts; its robust companion is the
    same pair of tests as exact sign tests on the per-seed differences.
    ``p_opposite`` is NaN (an equivalence test has one alternative).
    """
    res = diff.crossed
    if res is None:
        raise ValueError("equivalence_outcome: the difference row has no crossed result")
    p = res.equivalence_p(margin)
    lo, hi = res.ci(1 - 2 * alpha)
    comp = None
    if diff.unit_values is not None:
        v = np.asarray(diff.unit_values, float)
        rp = max(stats.sign_test(v, "greater", -margin).p_value,
                 stats.sign_test(v, "less", margin).p_value)
        med, a, b, _ = stats.median_ci_exact(v, 1 - 2 * alpha)
        comp = Companion(f"two exact sign tests over {v.size} {diff.unit} on the per-unit "
                         "differences", rp, float("nan"), med, a, b,
                         stats.sign_test_floor(v.size))
    inside = "inside" if lo > -margin and hi < margin else "not inside"
    detail = (
        f"{diff.effect_name}: {fmt(res.estimate)}, {100 * (1 - 2 * alpha):g}% interval "
        f"{fmt(lo)} to {fmt(hi)}, {inside} the margin +-{margin:g}; two one-sided tests "
        f"(generalised t over {diff.n_units} {diff.unit}) p = {fmt_p(p)}."
    )
    return Outcome(res.t, res.df, p, float("nan"), res.estimate, lo, hi,
                   f"{diff.effect_name}, equivalence margin +-{margin:g}", diff.unit,
                   diff.n_units, detail, crossed=res, robust=comp,
                   seeds_for=lambda a, episode_factor=1.0: res.seeds_needed(
                       a, equivalence_margin=margin, episode_factor=episode_factor),
                   method="two one-sided tests (generalized t)", unit_values=diff.unit_values)


def _robust_note(c: Companion) -> str:
    return (f" Robust companion ({c.test}): median {fmt(c.effect)} (CI {fmt(c.ci_low)} to "
            f"{fmt(c.ci_high)}), one-sided p = {fmt_p(c.p_claim)}, opposite {fmt_p(c.p_opposite)}.")


def _test_trend_over_n(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    cube = _trend_cube(claim, task, tables, ctx, subject, min_sizes=3)
    res = slope_result([cube.y], cube.sizes)
    p_c, p_o = _directional(res, direction, False)
    lo, hi = res.ci(LEVEL)
    label = claim["metric"] + (" / sqrt(N)" if claim.get("normalise") == "sqrt_n" else "")
    means = cube.y.mean(axis=(0, 2))
    x = np.asarray(cube.sizes, float)
    comp, values = _contrast_companion(
        cube, stats.slope_contrast(stats.linear_design(x), 1) / x.std(), direction, "slope")
    detail = (
        f"{subject.label}: OLS slope of {label} on N over N={cube.sizes[0]}..{cube.sizes[-1]} "
        f"({len(cube.sizes)} sizes) = {fmt(res.estimate)} per agent (95% CI {fmt(lo)} to "
        f"{fmt(hi)}; t = {fmt(res.t)}, effective df = {_df(res.df)}, one-sided p = "
        f"{fmt_p(p_c)}, generalised t) over {_units(cube)} x {len(cube.episodes)} paired "
        f"episodes; crossed variance ({_variance_note(res)}, the shared per-N part from the "
        "lack of fit of a line). Mean per N: "
        + ", ".join(f"{n}: {fmt(m)}" for n, m in zip(cube.sizes, means, strict=True)) + "."
        + _robust_note(comp)
    )
    return Outcome(res.t, res.df, p_c, p_o, res.estimate, lo, hi,
                   f"slope of {label} per agent ({subject.label})", cube.unit, cube.n_units,
                   detail, crossed=res, robust=comp, unit_values=values,
                   seeds_for=None if cube.deterministic
                   else _crossed_planner([res], _min_effect(claim), False),
                   method="generalized t")


def _test_acceleration(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    knot = float(claim["knot"])
    cube = _trend_cube(claim, task, tables, ctx, subject, min_sizes=5)
    sizes = np.array(cube.sizes, float)
    if (sizes < knot).sum() < 2 or (sizes > knot).sum() < 2:
        raise NotTestedError(f"need >= 2 sizes on each side of the knot {knot:g}, have "
                             f"{cube.sizes}")
    res = hinge_result([cube.y], sizes, knot)
    p_c, p_o = _directional(res, direction, False)
    lo, hi = res.ci(LEVEL)
    pw_design = stats.linear_design(sizes, knot=knot)
    pw = stats.crossed_contrast([cube.y], stats.slope_contrast(pw_design, 2), pw_design)
    pw_lo, pw_hi = pw.ci(LEVEL)
    hinge = stats.slope_contrast(stats.linear_design(sizes, knot=knot, quadratic=True), 3)
    comp, values = _contrast_companion(cube, hinge, direction, "hinge coefficient")
    decide = ("" if p_c < claim["alpha"] or p_o < claim["alpha"] else
              " At this precision the data cannot tell an acceleration at the knot from a "
              "smooth convex trend.")
    detail = (
        f"{subject.label}: in {claim['metric']} ~ 1 + N + N^2 + max(0, N - {knot:g}) over "
        f"N={cube.sizes[0]}..{cube.sizes[-1]}, the slope change at N={knot:g} beyond what a "
        f"smooth quadratic explains is {fmt(res.estimate)} per agent (95% CI {fmt(lo)} to "
        f"{fmt(hi)}; t = {fmt(res.t)}, effective df = {_df(res.df)}, one-sided p = "
        f"{fmt_p(p_c)}, generalised t; {_units(cube)} x {len(cube.episodes)} paired episodes, "
        f"{_variance_note(res)}). "
        f"Without the quadratic term (slope above minus below the knot, a description) "
        f"{fmt(pw.estimate)} (95% CI {fmt(pw_lo)} to {fmt(pw_hi)}).{decide}" + _robust_note(comp)
    )
    if claim.get("knot_reason"):
        detail += f" Knot: {' '.join(str(claim['knot_reason']).split())}"
    return Outcome(res.t, res.df, p_c, p_o, res.estimate, lo, hi,
                   f"hinge beyond quadratic at N={knot:g} ({subject.label})", cube.unit,
                   cube.n_units, detail, crossed=res, robust=comp, unit_values=values,
                   seeds_for=None if cube.deterministic
                   else _crossed_planner([res], _min_effect(claim), False),
                   method="generalized t")


def _test_slope_vs_variants(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    base = _trend_cube(claim, task, tables, ctx, subject, min_sizes=3)
    rows, results, comps = [], [], []
    for v in claim["variants"]:
        try:
            other = _trend_cube(claim, task, tables, ctx, Subject(v), min_sizes=3)
        except NotTestedError:
            continue
        b, o = _align(base, other)
        if min(b.y.shape[0], o.y.shape[0]) < 2:
            continue
        res = slope_result([o.y, b.y], b.sizes)
        p_c, p_o = _directional(res, direction, False)
        lo, hi = res.ci(LEVEL)
        x = np.asarray(b.sizes, float)
        c = stats.slope_contrast(stats.linear_design(x), 1) / x.std()
        comps.append(_companion(robust.rank_companion(per_seed_contrast(o.y, c),
                                                      per_seed_contrast(b.y, c)), direction))
        results.append(res)
        rows.append(dict(n_agents=-1, against=v, statistic=res.t, df=res.df, p_value=p_c,
                         p_opposite=p_o, effect=res.estimate, effect_ci_low=lo,
                         effect_ci_high=hi, unit="seeds", n_units=len(o.seeds)))
    if not rows:
        raise NotTestedError(f"none of {claim['variants']} has >= 2 seeds and >= 3 sizes")
    pc = np.array([r["p_value"] for r in rows])
    po = np.array([r["p_opposite"] for r in rows])
    adj_c = stats.holm(pc)[0]
    for r, c in zip(rows, adj_c, strict=True):
        r["p_adjusted"], r["p_opposite_adjusted"] = float(c), float(r["p_opposite"])
    best = int(np.argmin(adj_c))
    b, res = rows[best], results[best]
    r_adj = stats.holm(np.array([c.p_claim for c in comps]))[0]
    rbest = int(np.argmin(r_adj))
    rc = comps[rbest]
    companion = Companion(f"{rc.test} on per-seed slopes, Holm across variants",
                          float(r_adj.min()), float(max(c.p_opposite for c in comps)), rc.effect,
                          rc.ci_low, rc.ci_high, rc.min_p)
    detail = (
        f"Slope of {claim['metric']} on N of each variant minus {subject.label}'s (two-sample, "
        f"independent seeds, shared episodes, crossed variance, generalised t): "
        + "; ".join(f"{r['against']} {fmt(r['effect'])} (95% CI {fmt(r['effect_ci_low'])} to "
                    f"{fmt(r['effect_ci_high'])}, {r['n_units']} vs {base.n_units} seeds, "
                    f"p_Holm {fmt_p(r['p_adjusted'])})" for r in rows)
        + ". The claim needs one variant that degrades more slowly (Holm across variants); "
          "'not reproduced' needs every one to degrade faster (intersection-union)."
        + f" Robust companion ({companion.test}): Hodges-Lehmann shift of the best variant "
          f"{fmt(rc.effect)} (CI {fmt(rc.ci_low)} to {fmt(rc.ci_high)}), p = "
          f"{fmt_p(companion.p_claim)}."
    )
    return Outcome(float(b["statistic"]), float(b["df"]), float(adj_c.min()), float(po.max()),
                   float(b["effect"]), float(b["effect_ci_low"]), float(b["effect_ci_high"]),
                   f"slope of {b['against']} minus slope of {subject.label} per agent",
                   "seeds", base.n_units, detail, n_units_reference=int(b["n_units"]),
                   rows=rows, crossed=res, robust=companion,
                   seeds_for=_crossed_planner(results, _min_effect(claim), False),
                   method="generalized t")


# --------------------------------------------------------------------------- train tests


def _train_matrix(df: pd.DataFrame, metric: str) -> tuple[np.ndarray, np.ndarray, list[int]]:
    mat = df.groupby(["seed", "episode"])[metric].mean().unstack("episode").sort_index(axis=1)
    keep = mat.notna().any(axis=0)
    mat = mat.loc[:, keep]
    return mat.to_numpy(float), mat.columns.to_numpy(float), [int(s) for s in mat.index]


def _sign_floor_note(n: int) -> str:
    return f"smallest attainable one-sided p with {n} seeds = {fmt_p(stats.sign_test_floor(n))}"


def _sign_planner(values: np.ndarray, effect: float | None,
                  two_sided: bool = False) -> Callable[..., int | None] | None:
    """Alpha -> seeds for the sign test, per-seed values spread as observed around ``effect``."""
    if effect is None:
        return None
    q = power.shift_probability(effect, power.robust_spread(values))

    def plan(alpha: float, episode_factor: float = 1.0) -> int | None:
        del episode_factor  # one number per seed from the training curves
        if not np.isfinite(q):
            return None
        return power.sign_test_seeds_for_power(q, alpha / 2 if two_sided else alpha)

    return plan


def _kind_note(claim: Mapping[str, Any]) -> str:
    kind = claim.get("kind")
    if kind == "observation":
        return (" This row tests the observation as the paper states it; it is not evidence "
                "of learning by itself (falling epsilon moves a training curve too): "
                f"{claim.get('inference', 'the inference row')} tests the inference.")
    if kind == "inference":
        return (" This row tests the paper's inference on a curve that epsilon cannot move "
                "(the greedy validation return from fixed starts).")
    return ""


def _test_learning_onset(claim, task, tables, ctx, subject: Subject) -> Outcome:
    df = _rows(tables, claim, task, subject.variant)
    mat, episodes, seeds = _train_matrix(df, claim["metric"])
    window = float(claim.get("window", 50))
    frac = float(claim.get("threshold_fraction", 0.5))
    smooth = int(claim.get("smooth", 3))
    if episodes.size < 6:
        raise NotTestedError(f"onset needs >= 6 points of {claim['metric']} per seed, have "
                             f"{episodes.size}")
    last = float(episodes[-1]) - window  # the latest onset a run of this length can show
    paper, tol = float(claim["paper_value"]), float(claim["tolerance"])
    lo_b, hi_b = paper - tol, min(paper + tol, last)
    if hi_b < lo_b:
        raise NotTestedError(f"the band [{lo_b:g}, {paper + tol:g}] lies beyond the latest "
                             f"onset these runs can show ({last:g} = last point "
                             f"{episodes[-1]:g} - window {window:g})")
    per_seed = stats.learning_onsets(episodes, mat, window=window, threshold=frac,
                                     smooth=smooth)
    onsets = per_seed[~np.isnan(per_seed)]
    if onsets.size == 0:
        raise NotTestedError("no seed has >= 4 finite points")
    p_equiv, p_out, inside = onset_tost(onsets, lo_b, hi_b)
    med, ci_lo, ci_hi, cover = stats.median_ci_exact(onsets, LEVEL)
    rows = []
    for win in claim.get("sensitivity", {}).get("window", [20, 50, 100]):
        for thr in claim.get("sensitivity", {}).get("threshold_fraction", [0.25, 0.5, 0.75]):
            o = stats.learning_onsets(episodes, mat, window=float(win), threshold=float(thr),
                                      smooth=smooth)
            o = o[~np.isnan(o)]
            hb = min(paper + tol, float(episodes[-1]) - float(win))
            pe, po, ins = onset_tost(o, lo_b, hb) if hb >= lo_b else (1.0, 1.0, 0.0)
            m, a, b, _ = stats.median_ci_exact(o, LEVEL)
            rows.append(dict(n_agents=-1, against=f"window={win:g}, threshold={thr:g}",
                             statistic=ins, df=np.nan, p_value=pe, p_opposite=po,
                             p_adjusted=np.nan, p_opposite_adjusted=np.nan, effect=m,
                             effect_ci_low=a, effect_ci_high=b, unit="seeds", n_units=o.size))
    clipped = (f" (the paper's upper edge {paper + tol:g} is clipped to {hi_b:g}, the latest "
               f"onset {episodes.size} validation points up to episode {episodes[-1]:g} can "
               f"show with a {window:g}-episode window)" if hi_b < paper + tol else "")
    detail = (
        f"Onset per seed from {claim['metric']} (first point after which the {smooth}-point "
        f"centred mean stays at or above {frac:g} of the way from the initial to the final "
        f"level for {window:g} episodes): "
        + ", ".join(f"seed {s}: {fmt(o, 4)}" for s, o in zip(seeds, per_seed, strict=True))
        + f". Median {fmt(med, 4)} (CI {fmt(ci_lo, 4)} to {fmt(ci_hi, 4)}, exact coverage "
        f"{cover:.2f}); {int(inside)} of {onsets.size} seeds inside the band [{lo_b:g}, "
        f"{hi_b:g}]{clipped} around the paper's ~{paper:g}. Equivalence by two exact sign tests "
        f"on the median: p = {fmt_p(p_equiv)} ({_sign_floor_note(onsets.size)}); outside the "
        f"band: p = {fmt_p(p_out)}. 'never' = no onset within training. Sensitivity over window "
        f"and threshold: claims_detail.parquet."
    )
    spread = power.robust_spread(onsets)

    def plan(alpha: float, episode_factor: float = 1.0) -> int | None:
        del episode_factor  # onsets come from the training curves
        return power.equivalence_sign_seeds(paper - lo_b, hi_b - paper, spread, alpha)

    floor = stats.sign_test_floor(int(onsets.size))
    return Outcome(inside, np.nan, p_equiv, p_out, med, ci_lo, ci_hi, "median onset episode",
                   "seeds", int(onsets.size), detail, min_p=floor, rows=rows,
                   robust=_self_companion("two exact sign tests over seeds", p_equiv, p_out,
                                          med, ci_lo, ci_hi, floor),
                   seeds_for=plan, method="exact sign tests (TOST)")


def _test_trend_over_episodes(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    df = _rows(tables, claim, task, subject.variant)
    mat, episodes, _ = _train_matrix(df, claim["metric"])
    rhos = per_seed_rho(episodes, mat)
    if rhos.size < 1:
        raise NotTestedError(f"no seed has a non-constant {claim['metric']} curve")
    res = stats.sign_test(rhos, direction)
    opp = stats.sign_test(rhos, _opposite(direction))
    med, lo, hi, cover = stats.median_ci_exact(rhos, LEVEL)
    detail = (
        f"Per-seed Spearman rho of {claim['metric']} vs training episode over "
        f"{episodes.size} episodes: " + ", ".join(fmt(r, 2) for r in rhos)
        + f"; {int(res.statistic) if direction == 'greater' else rhos.size - int(res.statistic)}"
        f" of {rhos.size} seeds in the claim's direction. Exact sign test over seeds p = "
        f"{fmt_p(res.p_value)} ({_sign_floor_note(rhos.size)}); median rho {fmt(med, 2)} "
        f"(CI {fmt(lo, 2)} to {fmt(hi, 2)}, exact coverage {cover:.2f})." + _kind_note(claim)
    )
    floor = stats.sign_test_floor(int(rhos.size))
    return Outcome(res.statistic, np.nan, res.p_value, opp.p_value, med, lo, hi,
                   f"median per-seed Spearman rho ({claim['metric']} vs episode)", "seeds",
                   int(rhos.size), detail, min_p=floor,
                   robust=_self_companion("exact sign test over seeds", res.p_value,
                                          opp.p_value, med, lo, hi, floor),
                   seeds_for=_sign_planner(rhos, _min_effect(claim)),
                   method="exact sign test")


def _test_variability_shrinks(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    df = _rows(tables, claim, task, subject.variant)
    mat, episodes, _ = _train_matrix(df, claim["metric"])
    mid_lo, mid_hi = (float(x) for x in claim.get("mid_window", (0.4, 0.6)))
    late_lo, late_hi = (float(x) for x in claim.get("late_window", (0.8, 1.0)))
    if not math.isclose(mid_hi - mid_lo, late_hi - late_lo):
        raise ValueError(f"claims[{claim['id']}]: mid_window and late_window must have equal "
                         "length (a log SD ratio is symmetric under no change only then)")
    n = episodes.size
    mid = slice(int(round(mid_lo * n)), int(round(mid_hi * n)))
    late = slice(int(round(late_lo * n)), int(round(late_hi * n)))
    if min(mid.stop - mid.start, late.stop - late.start) < 4:
        raise NotTestedError(f"{n} points of {claim['metric']} leave < 4 per window")
    ratios = sd_log_ratios(episodes, mat, mid, late)
    if ratios.size < 1:
        raise NotTestedError("no seed has a finite, non-zero variability in both windows")
    res = stats.sign_test(ratios, direction)
    opp = stats.sign_test(ratios, _opposite(direction))
    med, lo, hi, cover = stats.median_ci_exact(np.exp(ratios), LEVEL)
    sd_mid = np.nanstd(mat[:, mid], axis=0, ddof=1).mean() if mat.shape[0] > 1 else np.nan
    sd_late = np.nanstd(mat[:, late], axis=0, ddof=1).mean() if mat.shape[0] > 1 else np.nan
    detail = (
        f"Per seed, the point-to-point variability of {claim['metric']} (SD of its second "
        f"differences after excluding outlying ones, so a learning step or a drift inside a "
        f"window does not count) in "
        f"the late window (points {late.start}-{late.stop - 1} of {n}) over that in the "
        f"mid-training window (points {mid.start}-{mid.stop - 1}): "
        + ", ".join(fmt(r, 2) for r in np.exp(ratios))
        + f". Median ratio {fmt(med, 2)} (CI {fmt(lo, 2)} to {fmt(hi, 2)}, exact coverage "
        f"{cover:.2f}); exact sign test over seeds on the log ratio p = {fmt_p(res.p_value)} "
        f"({_sign_floor_note(ratios.size)}). One number per seed and window, so the "
        f"autocorrelation of a curve cannot inflate the evidence. Across-seed SD per point, "
        f"mean over the window (a description): {fmt(sd_mid)} mid vs {fmt(sd_late)} late."
    )
    eff = claim.get("min_effect")
    log_eff = None if eff is None else abs(math.log(float(eff)))
    floor = stats.sign_test_floor(int(ratios.size))
    return Outcome(res.statistic, np.nan, res.p_value, opp.p_value, med, lo, hi,
                   "median per-seed variability ratio late / mid", "seeds", int(ratios.size),
                   detail, min_p=floor,
                   robust=_self_companion("exact sign test over seeds", res.p_value,
                                          opp.p_value, med, lo, hi, floor),
                   seeds_for=_sign_planner(ratios, log_eff), method="exact sign test")


TESTS: dict[str, Callable[..., Outcome]] = {
    "per_n": _test_per_n,
    "trend_over_n": _test_trend_over_n,
    "acceleration": _test_acceleration,
    "slope_vs_variants": _test_slope_vs_variants,
    "learning_onset": _test_learning_onset,
    "trend_over_episodes": _test_trend_over_episodes,
    "variability_shrinks": _test_variability_shrinks,
}
