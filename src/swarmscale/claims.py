"""Evaluate the paper's claims (``config/claims.yaml``) on the result tables.

The unit of replication is the training seed. Every test that compares
learned policies or asks how a learned policy changes with N works on the
evaluation cube ``y[seed, N, episode]`` (episode e starts from the same swarm
centre at every N, for every policy and seed) with
:func:`swarmscale.stats.crossed_contrast`: seeds and episodes are crossed
random factors, and contrasts over N also carry a shared per-N part, so an
effect every seed shares at one start or one size cannot pass for a trend.
A policy whose seeds give identical rows (the deterministic ``greedy``
baseline) has only its episodes as units and says so (``unit = episodes``).
Tests on one number per seed (onsets, trends over training) are exact sign
tests; their floor ``0.5 ** n_seeds`` is what makes a row "underpowered by
design".

Tests (:data:`TESTS`):

``per_n``
    At each N, the mean of ``metric - reference`` over seeds and episodes,
    with the reference another column (``against: {column: ...}``), a
    constant (``{threshold: ...}``), a baseline's per-episode mean
    (``{variant: random}``; one-sample on the paired difference) or a learned
    variant with its own seeds (``{variant: mlp}``; two-sample, shared
    episodes). ``require: all_sizes`` (default) is an intersection-union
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
    (:func:`swarmscale.stats.learning_onset`), equivalence with the paper's
    band by two exact sign tests (TOST on the median); the band is clipped to
    the onsets the training length can show. A sensitivity grid over window
    and threshold goes to the detail table.
``trend_over_episodes``
    Per-seed Spearman rho of the metric vs training episode, exact sign test.
``variability_shrinks``
    Per-seed log ratio of the detrended SD of the greedy validation return in
    the late window to the mid-training window (windows of equal length, so
    the ratio is symmetric under no change), exact sign test.
``slope_vs_variants``
    Per variant, its slope on N minus the paper policy's (independent seeds,
    shared episodes); Holm across variants.

Crowding controls (``controls: geometry``): a claim about change with N gets
three rows per task, ``role`` = ``claim`` (the test as the paper states it,
on ``variant``), ``negative control`` (the same test on the greedy baseline,
which has no learned coordination) and ``difference`` (the same test on the
paired per-episode difference ``variant - greedy``). The claim's verdict is
"explained by geometry" when it holds, greedy shows the effect as well (at
the unadjusted alpha: a negative control should be sensitive, and a false
alarm there only makes the verdict more cautious) and the difference does
not (after Holm); never "reproduced" then.

Multiplicity: Holm within each family (``family`` in claims.yaml: one per
paper claim, across its tasks and roles; the checks beyond the paper share
the ``exploratory`` family), separately for the paper's direction
("reproduced") and the opposite one ("not reproduced"). A row whose smallest
attainable p exceeds ``alpha / m`` (m tested rows in its family) and that
is not significant is "underpowered by design", with the seeds it would need.

Nothing here is random: t-intervals and exact order-statistic intervals need
no bootstrap, so reruns are bit-identical.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
import yaml

from swarmscale import stats

logger = logging.getLogger(__name__)

__all__ = [
    "SUMMARY_COLUMNS",
    "DETAIL_COLUMNS",
    "VERDICTS",
    "OUTCOMES",
    "ROLES",
    "TESTS",
    "NotTestedError",
    "load_claims",
    "normalise_claims",
    "evaluate_claims",
    "write_claims",
]

VERDICTS = ("reproduced", "not reproduced", "explained by geometry", "inconclusive",
            "underpowered by design", "not tested")
"""Verdicts of a claim row (``role == "claim"``); other roles have no verdict."""
OUTCOMES = ("effect in the claim's direction", "effect in the opposite direction",
            "no significant effect", "not tested")
"""Outcome of every row's own test after the family's Holm step."""
ROLES = ("claim", "negative control", "difference")
SUMMARY_COLUMNS = [
    "claim_id", "task", "role", "family", "claim", "test", "metric", "variant", "reference",
    "unit", "n_units", "n_units_reference", "statistic", "df", "p_value", "p_opposite",
    "p_adjusted", "p_opposite_adjusted", "min_attainable_p", "family_size", "effect",
    "effect_ci_low", "effect_ci_high", "effect_name", "alpha", "outcome", "verdict",
    "seeds_needed", "detail", "source",
]
"""Columns of ``claims.parquet``, one row per (claim, task, role); see docs/METRICS.md."""
DETAIL_COLUMNS = [
    "claim_id", "task", "role", "n_agents", "against", "statistic", "df", "p_value",
    "p_opposite", "p_adjusted", "p_opposite_adjusted", "effect", "effect_ci_low",
    "effect_ci_high", "unit", "n_units",
]
"""Columns of ``claims_detail.parquet``: per N, per compared variant, or per sensitivity cell."""
DEFAULT_N_TRAIN = 10
DEFAULT_BASELINES = ("random", "greedy")
CONTROL_VARIANT = "greedy"
LEVEL = 0.95


class NotTestedError(Exception):
    """The data cannot test this claim (missing variant, table, column or sizes)."""


@dataclass
class Outcome:
    """What one test returns before the family's Holm step.

    Attributes:
        statistic: Test statistic (t, or a count of seeds for sign tests).
        df: Degrees of freedom of a t statistic (NaN for exact tests).
        p_claim: One p-value for the claim's direction (after any step across N).
        p_opposite: The same for the opposite direction.
        effect, ci_low, ci_high, effect_name: The effect with its 95% interval.
        unit: ``seeds`` or ``episodes``.
        n_units: Units of the tested policy; ``n_units_reference`` those of a
            compared variant with its own seeds.
        min_p: Smallest p-value the design can produce (0 for t-tests).
        detail: One paragraph in plain words.
        rows: Detail-table rows (per N, per variant, per sensitivity cell).
        crossed: The binding crossed-design result (for a seeds-needed figure).
        two_sided: Whether the floor and seeds-needed are for a two-sided test.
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


@dataclass(frozen=True)
class Context:
    """Shared evaluation settings."""

    n_train: int
    baselines: tuple[str, ...] = DEFAULT_BASELINES


@dataclass(frozen=True)
class Subject:
    """What a row tests: one variant's rows, or the per-episode difference of two."""

    variant: str
    minus: str | None = None

    @property
    def label(self) -> str:
        """Name used in the detail text."""
        return self.variant if self.minus is None else f"{self.variant} - {self.minus}"


# --------------------------------------------------------------------------- loading


def load_claims(path: str | Path) -> list[dict[str, Any]]:
    """Read ``claims.yaml`` and return its claims with the defaults filled in.

    Args:
        path: Path of the YAML file.

    Returns:
        One dict per claim.

    Raises:
        ValueError: On a missing key, duplicate id, unknown test or bad value.

    """
    with open(path, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh) or {}
    return normalise_claims(doc)


REQUIRED_PARAMS = {
    "per_n": ("against",),
    "learning_onset": ("paper_value", "tolerance"),
    "slope_vs_variants": ("variants",),
    "acceleration": ("knot",),
}
KNOWN_KEYS = {
    "id", "text", "source", "tasks", "table", "variant", "metric", "test", "direction", "alpha",
    "sizes", "family", "controls", "against", "alternative", "require", "threshold",
    "normalise", "verdict_basis", "knot", "knot_reason", "paper_value", "tolerance", "window",
    "threshold_fraction", "smooth", "sensitivity", "mid_window", "late_window", "variants",
    "baselines",
}


def normalise_claims(doc: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Validate a parsed claims document and fill in ``defaults``.

    Args:
        doc: The parsed YAML (keys ``defaults`` and ``claims``).

    Returns:
        One dict per claim.

    Raises:
        ValueError: Naming the claim and the key that is wrong.

    """
    defaults = dict(doc.get("defaults") or {})
    raw = doc.get("claims")
    if not isinstance(raw, list) or not raw:
        raise ValueError("claims: expected a non-empty list of claims")
    out, seen = [], set()
    for i, c in enumerate(raw):
        claim = {**defaults, **c}
        cid = claim.get("id", f"#{i}")
        for key in ("id", "text", "tasks", "table", "metric", "test", "direction"):
            if key not in claim:
                raise ValueError(f"claims[{cid}].{key}: required key missing")
        unknown = set(claim) - KNOWN_KEYS
        if unknown:
            raise ValueError(f"claims[{cid}]: unknown key(s) {sorted(unknown)}")
        if cid in seen:
            raise ValueError(f"claims[{cid}].id: duplicate id")
        seen.add(cid)
        if claim["test"] not in TESTS:
            raise ValueError(
                f"claims[{cid}].test: unknown test {claim['test']!r}; known: {sorted(TESTS)}"
            )
        _check_claim(claim)
        if isinstance(claim["tasks"], str):
            claim["tasks"] = [claim["tasks"]]
        claim["alpha"] = float(claim.get("alpha", 0.05))
        claim["family"] = str(claim.get("family", cid))
        claim["text"] = " ".join(str(claim["text"]).split())
        out.append(claim)
    return out


def _check_claim(claim: Mapping[str, Any]) -> None:
    cid, test = claim["id"], claim["test"]
    want = ("equivalent",) if test == "learning_onset" else ("less", "greater")
    if claim["direction"] not in want:
        raise ValueError(f"claims[{cid}].direction: expected one of {want} for test {test}, "
                         f"got {claim['direction']!r}")
    for key in REQUIRED_PARAMS.get(test, ()):
        if key not in claim:
            raise ValueError(f"claims[{cid}].{key}: required by test {test}")
    if claim.get("normalise", "none") not in (None, "none", "sqrt_n"):
        raise ValueError(f"claims[{cid}].normalise: expected none | sqrt_n")
    if claim.get("alternative", "one-sided") not in ("one-sided", "two-sided"):
        raise ValueError(f"claims[{cid}].alternative: expected one-sided | two-sided")
    if "require" in claim:
        if test != "per_n":
            raise ValueError(f"claims[{cid}].require: only the per_n test holds across sizes")
        if claim["require"] not in ("all_sizes", "any_size"):
            raise ValueError(f"claims[{cid}].require: expected all_sizes | any_size, "
                             f"got {claim['require']!r}")
    if claim.get("controls") not in (None, "geometry"):
        raise ValueError(f"claims[{cid}].controls: expected geometry or absent")
    if claim.get("controls") and test not in ("trend_over_n", "acceleration"):
        raise ValueError(f"claims[{cid}].controls: only trends over N have a crowding control")
    if test == "per_n":
        against = claim["against"] or {}
        if len({"variant", "column", "threshold"} & set(against)) != 1:
            raise ValueError(f"claims[{cid}].against: needs exactly one of variant, column, "
                             "threshold")
    if not 0 < float(claim.get("alpha", 0.05)) < 1:
        raise ValueError(f"claims[{cid}].alpha: must be in (0, 1)")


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


def _n_train(tables: Mapping[str, pd.DataFrame]) -> int:
    for name in ("eval", "train"):
        df = tables.get(name)
        if df is not None and "n_train" in df.columns and df["n_train"].notna().any():
            return int(df["n_train"].dropna().mode().iloc[0])
    return DEFAULT_N_TRAIN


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
    training runs even when they happen to agree (then the seed part is 0).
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
    deterministic = baseline and len(seeds) > 1 and bool(np.all(y == y[:1]))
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


def _fmt(x: float, digits: int = 3) -> str:
    if x is None:
        return "nan"
    x = float(x)
    if np.isinf(x):
        return "never" if x > 0 else "-inf"
    return "nan" if not np.isfinite(x) else f"{x:.{digits}g}"


def _p(x: float) -> str:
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
    return "inf" if np.isinf(x) else _fmt(x, 2)


def _variance_note(res: stats.CrossedResult) -> str:
    parts = {k: v for k, v in res.components.items() if v > 0}
    total = sum(parts.values())
    if total <= 0:
        return "zero variance"
    share = ", ".join(f"{k.replace('_', ' ')} {100 * v / total:.0f}%" for k, v in parts.items())
    return f"variance from {share}"


# --------------------------------------------------------------------------- pure tests
# The array-level core of each test: the claims below and tests/test_calibration.py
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
    """curves: array (n_seeds, n); per seed log(detrended SD in ``late`` / in ``mid``)."""
    out = []
    for row in np.asarray(curves, float):
        a = stats.detrended_sd(episodes[mid], row[mid])
        b = stats.detrended_sd(episodes[late], row[late])
        if np.isfinite(a) and np.isfinite(b) and a > 0 and b > 0:
            out.append(math.log(b / a))
    return np.array(out, float)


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
    rows, results = [], []
    for j, n in enumerate(cube.sizes):
        ya = cube.y[:, j, :]
        if shift is not None:
            ya = ya - (shift[:, j, :] if np.ndim(shift) == 3 else shift)
        if ref_cube is None:
            if ya.shape[0] < 2 and ya.shape[1] < 2:
                raise NotTestedError("one seed and one episode: no variance to test against")
            res = stats.crossed_contrast([ya])
        else:
            if min(ya.shape[0], ref_cube.y.shape[0]) < 2:
                raise NotTestedError(f"comparing two learned policies needs >= 2 seeds each "
                                     f"(have {ya.shape[0]} and {ref_cube.y.shape[0]})")
            res = stats.crossed_contrast([ya, ref_cube.y[:, j, :]])
        p_c, p_o = _directional(res, direction, two_sided)
        lo, hi = res.ci(LEVEL)
        results.append(res)
        rows.append(dict(n_agents=n, against=ref_name, statistic=res.t, df=res.df, p_value=p_c,
                         p_opposite=p_o, effect=res.estimate, effect_ci_low=lo,
                         effect_ci_high=hi, unit=cube.unit, n_units=cube.n_units))
    pc = np.array([r["p_value"] for r in rows])
    po = np.array([r["p_opposite"] for r in rows])
    if require == "all_sizes":  # intersection-union: no adjustment for the claim
        adj_c, adj_o = pc.copy(), stats.holm(po)[0]
        p_claim, p_opp = float(pc.max()), float(adj_o.min())
        worst = int(np.argmax(pc))
    else:  # union: Holm for the claim, intersection-union for the opposite
        adj_c, adj_o = stats.holm(pc)[0], po.copy()
        p_claim, p_opp = float(adj_c.min()), float(po.max())
        worst = int(np.argmin(adj_c))
    for r, c, o in zip(rows, adj_c, adj_o, strict=True):
        r["p_adjusted"], r["p_opposite_adjusted"] = float(c), float(o)
    w, res = rows[worst], results[worst]
    alpha = claim["alpha"]
    n_sig = int(np.sum(adj_c < alpha))
    n_opp = int(np.sum(adj_o < alpha))
    word = {"less": "below", "greater": "above"}[direction]
    label = claim["metric"] + (" / sqrt(N)" if claim.get("normalise") == "sqrt_n" else "")
    per_n = "; ".join(f"N={r['n_agents']}: {_fmt(r['effect'])} [{_fmt(r['effect_ci_low'])}, "
                      f"{_fmt(r['effect_ci_high'])}]" for r in rows)
    how = ("two-sample, independent seeds, shared episodes" if ref_cube is not None
           else "one-sample on the paired difference")
    rule = ("the claim must hold at every N: its p is the largest per-N p (intersection-union), "
            "failing at some N is Holm-adjusted across N" if require == "all_sizes"
            else "the claim needs one N: Holm across N")
    detail = (
        f"{subject.label} {label} minus {ref_name} is significantly {word} zero at {n_sig} of "
        f"{len(rows)} sizes and significantly the other way at {n_opp} "
        f"({'two' if two_sided else 'one'}-sided t-test per N over {_units(cube, ref_cube)} x "
        f"{len(cube.episodes)} episodes, crossed seeds x episodes variance, {how}; {rule}). "
        f"Least favourable N={w['n_agents']}: {_fmt(w['effect'])} (95% CI "
        f"{_fmt(w['effect_ci_low'])} to {_fmt(w['effect_ci_high'])}, t = {_fmt(w['statistic'])},"
        f" df = {_df(w['df'])}, {_variance_note(res)}). Mean difference per N: {per_n}."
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


def _test_trend_over_n(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    cube = _trend_cube(claim, task, tables, ctx, subject, min_sizes=3)
    res = slope_result([cube.y], cube.sizes)
    p_c, p_o = _directional(res, direction, False)
    lo, hi = res.ci(LEVEL)
    label = claim["metric"] + (" / sqrt(N)" if claim.get("normalise") == "sqrt_n" else "")
    means = cube.y.mean(axis=(0, 2))
    detail = (
        f"{subject.label}: OLS slope of {label} on N over N={cube.sizes[0]}..{cube.sizes[-1]} "
        f"({len(cube.sizes)} sizes) = {_fmt(res.estimate)} per agent (95% CI {_fmt(lo)} to "
        f"{_fmt(hi)}; t = {_fmt(res.t)}, df = {_df(res.df)}, one-sided p = {_p(p_c)}) over "
        f"{_units(cube)} x {len(cube.episodes)} paired episodes; crossed variance "
        f"({_variance_note(res)}, the shared per-N part from the lack of fit of a line). "
        "Mean per N: " + ", ".join(f"{n}: {_fmt(m)}" for n, m in zip(cube.sizes, means,
                                                                     strict=True)) + "."
    )
    return Outcome(res.t, res.df, p_c, p_o, res.estimate, lo, hi,
                   f"slope of {label} per agent ({subject.label})", cube.unit, cube.n_units,
                   detail, crossed=res)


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
    decide = ("" if p_c < claim["alpha"] or p_o < claim["alpha"] else
              " At this precision the data cannot tell an acceleration at the knot from a "
              "smooth convex trend.")
    detail = (
        f"{subject.label}: in {claim['metric']} ~ 1 + N + N^2 + max(0, N - {knot:g}) over "
        f"N={cube.sizes[0]}..{cube.sizes[-1]}, the slope change at N={knot:g} beyond what a "
        f"smooth quadratic explains is {_fmt(res.estimate)} per agent (95% CI {_fmt(lo)} to "
        f"{_fmt(hi)}; t = {_fmt(res.t)}, df = {_df(res.df)}, one-sided p = {_p(p_c)}; "
        f"{_units(cube)} x {len(cube.episodes)} paired episodes, {_variance_note(res)}). "
        f"Without the quadratic term (slope above minus below the knot, a description) "
        f"{_fmt(pw.estimate)} (95% CI {_fmt(pw_lo)} to {_fmt(pw_hi)}).{decide}"
    )
    if claim.get("knot_reason"):
        detail += f" Knot: {' '.join(str(claim['knot_reason']).split())}"
    return Outcome(res.t, res.df, p_c, p_o, res.estimate, lo, hi,
                   f"hinge beyond quadratic at N={knot:g} ({subject.label})", cube.unit,
                   cube.n_units, detail, crossed=res)


def _test_slope_vs_variants(claim, task, tables, ctx, subject: Subject) -> Outcome:
    direction = _one_sided(claim["direction"])
    base = _trend_cube(claim, task, tables, ctx, subject, min_sizes=3)
    rows, results = [], []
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
    detail = (
        f"Slope of {claim['metric']} on N of each variant minus {subject.label}'s (two-sample, "
        f"independent seeds, shared episodes, crossed variance): "
        + "; ".join(f"{r['against']} {_fmt(r['effect'])} (95% CI {_fmt(r['effect_ci_low'])} to "
                    f"{_fmt(r['effect_ci_high'])}, {r['n_units']} vs {base.n_units} seeds, "
                    f"p_Holm {_p(r['p_adjusted'])})" for r in rows)
        + ". The claim needs one variant that degrades more slowly (Holm across variants); "
          "'not reproduced' needs every one to degrade faster (intersection-union)."
    )
    return Outcome(float(b["statistic"]), float(b["df"]), float(adj_c.min()), float(po.max()),
                   float(b["effect"]), float(b["effect_ci_low"]), float(b["effect_ci_high"]),
                   f"slope of {b['against']} minus slope of {subject.label} per agent",
                   "seeds", base.n_units, detail, n_units_reference=int(b["n_units"]),
                   rows=rows, crossed=res)


# --------------------------------------------------------------------------- train tests


def _train_matrix(df: pd.DataFrame, metric: str) -> tuple[np.ndarray, np.ndarray, list[int]]:
    mat = df.groupby(["seed", "episode"])[metric].mean().unstack("episode").sort_index(axis=1)
    keep = mat.notna().any(axis=0)
    mat = mat.loc[:, keep]
    return mat.to_numpy(float), mat.columns.to_numpy(float), [int(s) for s in mat.index]


def _sign_floor_note(n: int) -> str:
    return f"smallest attainable one-sided p with {n} seeds = {_p(stats.sign_test_floor(n))}"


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
        + ", ".join(f"seed {s}: {_fmt(o, 4)}" for s, o in zip(seeds, per_seed, strict=True))
        + f". Median {_fmt(med, 4)} (CI {_fmt(ci_lo, 4)} to {_fmt(ci_hi, 4)}, exact coverage "
        f"{cover:.2f}); {int(inside)} of {onsets.size} seeds inside the band [{lo_b:g}, "
        f"{hi_b:g}]{clipped} around the paper's ~{paper:g}. Equivalence by two exact sign tests "
        f"on the median: p = {_p(p_equiv)} ({_sign_floor_note(onsets.size)}); outside the "
        f"band: p = {_p(p_out)}. 'never' = no onset within training. Sensitivity over window "
        f"and threshold: claims_detail.parquet."
    )
    return Outcome(inside, np.nan, p_equiv, p_out, med, ci_lo, ci_hi, "median onset episode",
                   "seeds", int(onsets.size), detail,
                   min_p=stats.sign_test_floor(int(onsets.size)), rows=rows)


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
        f"{episodes.size} episodes: " + ", ".join(_fmt(r, 2) for r in rhos)
        + f"; {int(res.statistic) if direction == 'greater' else rhos.size - int(res.statistic)}"
        f" of {rhos.size} seeds in the claim's direction. Exact sign test over seeds p = "
        f"{_p(res.p_value)} ({_sign_floor_note(rhos.size)}); median rho {_fmt(med, 2)} "
        f"(CI {_fmt(lo, 2)} to {_fmt(hi, 2)}, exact coverage {cover:.2f})."
    )
    return Outcome(res.statistic, np.nan, res.p_value, opp.p_value, med, lo, hi,
                   f"median per-seed Spearman rho ({claim['metric']} vs episode)", "seeds",
                   int(rhos.size), detail, min_p=stats.sign_test_floor(int(rhos.size)))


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
        raise NotTestedError("no seed has a finite, non-zero SD in both windows")
    res = stats.sign_test(ratios, direction)
    opp = stats.sign_test(ratios, _opposite(direction))
    med, lo, hi, cover = stats.median_ci_exact(np.exp(ratios), LEVEL)
    sd_mid = np.nanstd(mat[:, mid], axis=0, ddof=1).mean() if mat.shape[0] > 1 else np.nan
    sd_late = np.nanstd(mat[:, late], axis=0, ddof=1).mean() if mat.shape[0] > 1 else np.nan
    detail = (
        f"Per seed, the SD of {claim['metric']} around its linear trend in the late window "
        f"(points {late.start}-{late.stop - 1} of {n}) over that in the mid-training window "
        f"(points {mid.start}-{mid.stop - 1}): " + ", ".join(_fmt(r, 2) for r in np.exp(ratios))
        + f". Median ratio {_fmt(med, 2)} (CI {_fmt(lo, 2)} to {_fmt(hi, 2)}, exact coverage "
        f"{cover:.2f}); exact sign test over seeds on the log ratio p = {_p(res.p_value)} "
        f"({_sign_floor_note(ratios.size)}). One number per seed and window, so the "
        f"autocorrelation of a curve cannot inflate the evidence. Across-seed SD per point, "
        f"mean over the window (a description): {_fmt(sd_mid)} mid vs {_fmt(sd_late)} late."
    )
    return Outcome(res.statistic, np.nan, res.p_value, opp.p_value, med, lo, hi,
                   "median per-seed SD ratio late / mid", "seeds", int(ratios.size), detail,
                   min_p=stats.sign_test_floor(int(ratios.size)))


TESTS: dict[str, Callable[..., Outcome]] = {
    "per_n": _test_per_n,
    "trend_over_n": _test_trend_over_n,
    "acceleration": _test_acceleration,
    "slope_vs_variants": _test_slope_vs_variants,
    "learning_onset": _test_learning_onset,
    "trend_over_episodes": _test_trend_over_episodes,
    "variability_shrinks": _test_variability_shrinks,
}


# --------------------------------------------------------------------------- driver


def _roles(claim: Mapping[str, Any]) -> list[tuple[str, Subject]]:
    variant = claim.get("variant", "dgql")
    if claim.get("controls") == "geometry":
        return [("claim", Subject(variant)), ("negative control", Subject(CONTROL_VARIANT)),
                ("difference", Subject(variant, CONTROL_VARIANT))]
    return [("claim", Subject(variant))]


def _run(claim, task, tables, ctx, role, subject) -> tuple[dict[str, Any], Outcome | None]:
    rec = dict(claim_id=claim["id"], task=task, role=role, family=claim["family"],
               claim=claim["text"], test=claim["test"], metric=claim["metric"],
               variant=subject.label, alpha=claim["alpha"], source=str(claim.get("source", "")),
               reference=_reference_name(claim, subject))
    try:
        out = TESTS[claim["test"]](claim, task, tables, ctx, subject)
    except NotTestedError as exc:
        logger.info("claim %s (%s, %s) not tested: %s", claim["id"], task, role, exc)
        rec["detail"] = f"Not tested: {exc}."
        return rec, None
    except (ValueError, np.linalg.LinAlgError) as exc:  # degenerate data, not a crash
        logger.warning("claim %s (%s, %s) failed on this data: %s", claim["id"], task, role, exc)
        rec["detail"] = f"Not tested: the test failed on this data ({exc})."
        return rec, None
    return rec, out


def _reference_name(claim: Mapping[str, Any], subject: Subject) -> str:
    against = claim.get("against") or {}
    if "variant" in against:
        return str(against["variant"])
    if "column" in against:
        return str(against["column"])
    if "threshold" in against:
        return f"threshold {against['threshold']}"
    if claim["test"] == "slope_vs_variants":
        return ", ".join(claim["variants"])
    if claim["test"] == "learning_onset":
        return f"{claim['paper_value']} +- {claim['tolerance']} episodes"
    return ""


def _adjust_families(records: list[dict[str, Any]], outcomes: list[Outcome | None]) -> None:
    """Holm per family, both directions; the floor check; the row outcomes."""
    fams: dict[str, list[int]] = {}
    for i, (rec, out) in enumerate(zip(records, outcomes, strict=True)):
        if out is not None:
            fams.setdefault(rec["family"], []).append(i)
    for idx in fams.values():
        pc = np.array([outcomes[i].p_claim for i in idx], float)
        po = np.array([outcomes[i].p_opposite for i in idx], float)
        adj_c, adj_o = stats.holm(pc)[0], stats.holm(po)[0]
        for k, i in enumerate(idx):
            rec, out = records[i], outcomes[i]
            alpha = rec["alpha"]
            rec.update(p_adjusted=float(adj_c[k]), p_opposite_adjusted=float(adj_o[k]),
                       family_size=len(idx))
            if adj_c[k] < alpha:
                rec["outcome"] = OUTCOMES[0]
            elif adj_o[k] < alpha:
                rec["outcome"] = OUTCOMES[1]
            else:
                rec["outcome"] = OUTCOMES[2]
            rec["_floor_blocks"] = bool(out.min_p > alpha / len(idx))
            rec["_alpha_family"] = alpha / len(idx)


def _verdict(rec: dict[str, Any], out: Outcome, control: dict | None,
             difference: dict | None) -> tuple[str, str, int | None]:
    """(verdict, sentence, seeds needed) of a claim row from its own and its controls' rows."""
    alpha = rec["alpha"]
    sig = rec["p_adjusted"] < alpha
    opp = rec["p_opposite_adjusted"] < alpha
    tested = [r for r in (control, difference) if r is not None and "p_adjusted" in r]
    if sig:
        if control is not None and difference is not None and len(tested) == 2:
            # the control is judged at the unadjusted alpha: a false alarm there can only
            # make the verdict more cautious, a miss would let geometry pass as learning
            c_sig = control["p_value"] < alpha
            d_sig = difference["p_adjusted"] < alpha
            if c_sig and not d_sig:
                return ("explained by geometry",
                        "The effect holds for the policy, but the greedy baseline (no learned "
                        "coordination) shows it too (unadjusted p < alpha) and the paired "
                        "difference does not: the crowding of the start grid and the goal "
                        "explains it.", None)
            why = ("the paired difference to greedy shows it as well" if d_sig
                   else "the greedy baseline does not show it, even unadjusted")
            return "reproduced", f"Reproduced beyond geometry: {why}.", None
        note = (" The crowding control could not run in full (see its rows), so geometry is "
                "not ruled out." if rec.get("_has_controls") else "")
        return "reproduced", f"Significant in the paper's direction.{note}", None
    if opp:
        return "not reproduced", "Significant in the opposite direction.", None
    if rec["_floor_blocks"]:
        need = stats.sign_test_seeds_needed(rec["_alpha_family"], out.two_sided)
        return ("underpowered by design",
                f"Underpowered by design (smallest attainable p = {_p(out.min_p)} > alpha / "
                f"{rec['family_size']} = {_p(rec['_alpha_family'])}): at least {need} seeds "
                "would be needed.", need)
    need = None
    if out.crossed is not None:
        need = out.crossed.seeds_needed(rec["_alpha_family"])
    plan = (f" With the observed effect and spread, about {need} seeds would give 80% power "
            f"at alpha / {rec['family_size']}." if need else "")
    return "inconclusive", f"Not significant either way.{plan}", need


def evaluate_claims(
    claims: list[dict[str, Any]] | Mapping[str, Any] | str | Path,
    tables: Mapping[str, pd.DataFrame],
    n_train: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Evaluate every claim on every task it names.

    Args:
        claims: Claims as returned by :func:`load_claims`, a parsed claims
            document, or the path of ``claims.yaml``.
        tables: ``{"train": df, "eval": df}`` with the swarmscale column contract;
            a missing table makes its claims "not tested".
        n_train: Training swarm size; default from the ``n_train`` column, else 10.

    Returns:
        ``(summary, detail)``: one row per (claim, task, role) with
        :data:`SUMMARY_COLUMNS`, and one row per (claim, task, role, N or
        compared variant or sensitivity cell) with :data:`DETAIL_COLUMNS`.

    """
    if isinstance(claims, (str, Path)):
        claims = load_claims(claims)
    elif isinstance(claims, Mapping):
        claims = normalise_claims(claims)
    baselines = tuple(claims[0].get("baselines", DEFAULT_BASELINES)) if claims else ()
    ctx = Context(int(n_train) if n_train else _n_train(tables), baselines)
    records, outcomes, details = [], [], []
    for claim in claims:
        for task in claim["tasks"]:
            for role, subject in _roles(claim):
                rec, out = _run(claim, task, tables, ctx, role, subject)
                rec["_has_controls"] = claim.get("controls") == "geometry"
                records.append(rec)
                outcomes.append(out)
                for r in (out.rows if out is not None else []):
                    details.append(dict(claim_id=claim["id"], task=task, role=role, **r))
    _adjust_families(records, outcomes)
    by_key = {(r["claim_id"], r["task"], r["role"]): r for r in records}
    for rec, out in zip(records, outcomes, strict=True):
        if out is None:
            rec.update(outcome="not tested", verdict="not tested" if rec["role"] == "claim"
                       else None)
            continue
        rec.update(statistic=out.statistic, df=out.df, p_value=out.p_claim,
                   p_opposite=out.p_opposite, min_attainable_p=out.min_p, effect=out.effect,
                   effect_ci_low=out.ci_low, effect_ci_high=out.ci_high,
                   effect_name=out.effect_name, unit=out.unit, n_units=out.n_units,
                   n_units_reference=out.n_units_reference)
    for rec, out in zip(records, outcomes, strict=True):
        if out is None:
            continue
        tail = (f" Family {rec['family']!r} ({rec['family_size']} rows, Holm): p = "
                f"{_p(rec['p_adjusted'])}, opposite direction p = "
                f"{_p(rec['p_opposite_adjusted'])}.")
        if rec["role"] != "claim":
            rec.update(verdict=None, detail=f"{out.detail}{tail}")
            continue
        key = (rec["claim_id"], rec["task"])
        control = by_key.get((*key, "negative control"))
        difference = by_key.get((*key, "difference"))
        verdict, why, need = _verdict(rec, out, control, difference)
        combo = ""
        if rec["_has_controls"]:
            combo = " " + " ".join(
                f"{r['role'].capitalize()} ({r['variant']}): {r['outcome']}"
                + (f", {_fmt(r.get('effect', np.nan))} (95% CI {_fmt(r.get('effect_ci_low'))} "
                   f"to {_fmt(r.get('effect_ci_high'))}, p = {_p(r['p_adjusted'])})."
                   if r.get("p_adjusted") is not None else ".")
                for r in (control, difference) if r is not None)
        rec.update(verdict=verdict, seeds_needed=need,
                   detail=f"{why} {out.detail}{combo}{tail}")
    summary = pd.DataFrame(records).reindex(columns=SUMMARY_COLUMNS)
    for col in ("statistic", "df", "p_value", "p_opposite", "p_adjusted", "p_opposite_adjusted",
                "min_attainable_p", "effect", "effect_ci_low", "effect_ci_high", "alpha"):
        summary[col] = summary[col].astype(float)
    for col in ("n_units", "n_units_reference", "family_size", "seeds_needed"):
        summary[col] = summary[col].astype("Int64")
    summary["verdict"] = summary["verdict"].astype("string")
    detail = pd.DataFrame(details).reindex(columns=DETAIL_COLUMNS)
    detail["n_agents"] = detail["n_agents"].astype("Int64")
    detail["n_units"] = detail["n_units"].astype("Int64")
    return summary, detail


def write_claims(
    claims_path: str | Path,
    tables: Mapping[str, pd.DataFrame],
    out_parquet: str | Path,
    detail_parquet: str | Path | None = None,
    metadata: Mapping[str, str] | None = None,
) -> pd.DataFrame:
    """Evaluate ``claims_path`` on ``tables`` and write ``claims.parquet`` (and the detail).

    Args:
        claims_path: Path of ``claims.yaml``.
        tables: ``{"train": df, "eval": df}``.
        out_parquet: Output path of the summary (``results/stats/claims.parquet``).
        detail_parquet: Optional output path of the per-N detail table.
        metadata: Key-value metadata stored in the Parquet files, e.g.
            :func:`swarmscale.io.provenance` of the run config.

    Returns:
        The summary table.

    """
    from swarmscale.io import write_parquet

    summary, detail = evaluate_claims(claims_path, tables)
    meta = dict(metadata or {})
    write_parquet(summary, out_parquet, meta)
    if detail_parquet is not None:
        write_parquet(detail, detail_parquet, meta)
    counts = summary.loc[summary["role"] == "claim", "verdict"].value_counts().to_dict()
    logger.info("wrote %s: %s", out_parquet, counts)
    return summary
