"""Evaluate the paper's claims (``config/claims.yaml``) on the result tables.

The unit of replication is the training seed. Every test that compares
learned policies or asks how a learned policy changes with N works on the
evaluation cube ``y[seed, N, episode]`` (episode e starts from the same swarm
centre at every N, for every policy and seed) with
:func:`swarmscale.analysis.stats.crossed_contrast`: seeds and episodes are crossed
random factors, and contrasts over N also carry a shared per-N part, so an
effect every seed shares at one start or one size cannot pass for a trend.
A policy whose seeds give identical rows (the deterministic ``greedy``
baseline) has only its episodes as units and says so (``unit = episodes``).
Tests on one number per seed (onsets, trends over training) are exact sign
tests; their floor ``0.5 ** n_seeds`` is what makes a row "underpowered by
design". The tests themselves (:data:`TESTS`) live in
:mod:`swarmscale.analysis.claim_tests`.

**Crowding controls** (``controls: geometry``): a claim about change with N
gets four rows per task, ``role`` = ``claim`` (the test as the paper states
it, on ``variant``), ``negative control`` (the same test on the greedy
baseline, which has no learned coordination), ``difference`` (the same test
on the paired per-episode difference ``variant - greedy``) and
``equivalence`` (two one-sided tests that the difference lies inside
``+- margin``, the claim's stated physical margin). When the claim holds:

* **reproduced** (beyond geometry) needs the difference itself significant in
  the paper's direction;
* **explained by geometry** needs the greedy control to show the effect
  (after Holm) *and* the difference to be equivalent to 0 within the margin
  (after Holm over the family's equivalence rows): absence is shown by an
  equivalence test, never by a difference that is merely not significant;
* **less than geometry**: the difference is significant in the opposite
  direction and not equivalent (the policy shows less of the effect than
  greedy does);
* otherwise **geometry not ruled out**, with the seeds either outcome would
  need at the stated effect.

**Robust companions and diverged seeds.** Every row carries a robust
companion of its test (per-seed sign test or Mann-Whitney,
:mod:`swarmscale.analysis.robust`), Holm-adjusted like the main test, so a
reader sees whether one seed decides the verdict. Seeds whose run diverged
are flagged by the rule of ``diverged_seeds`` in claims.yaml; they stay in
every test (no seed is dropped), each row names the flagged seeds it
contains, and ``verdict_without_flagged`` gives the verdict the same tests
reach without them.

**Power at a stated effect.** Each claim states ``min_effect``, the smallest
effect worth detecting, with its reason; ``seeds_needed`` is the number of
seeds (per group) that would give power 0.8 at that effect at the family's
strictest Holm level, from the study's own variance
(:mod:`swarmscale.analysis.power`), never at the observed effect.

Multiplicity: Holm within each family (``family`` in claims.yaml: one per
paper claim, across its tasks and roles; the checks beyond the paper share
the ``exploratory`` family), separately for the paper's direction
("reproduced") and the opposite one ("not reproduced"), and once more for the
family's equivalence rows. A row whose smallest attainable p exceeds
``alpha / m`` (m tested rows in its family) and that is not significant is
"underpowered by design", with the seeds it would need.

Reruns are bit-identical: the only randomness (the per-N bootstrap) draws from
a Generator keyed by the report seed and the row's identity.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from swarmscale.analysis import robust, stats
from swarmscale.analysis.claim_tests import (
    DEFAULT_BASELINES,
    TESTS,
    Companion,
    Context,
    NotTestedError,
    Outcome,
    Subject,
    equivalence_outcome,
    fmt,
    fmt_p,
)
from swarmscale.analysis.figures.registry import FIGURES
from swarmscale.tables import n_train_of

logger = logging.getLogger(__name__)

__all__ = [
    "SUMMARY_COLUMNS",
    "DETAIL_COLUMNS",
    "VERDICTS",
    "OUTCOMES",
    "ROLES",
    "TESTS",
    "NotTestedError",
    "SeedRule",
    "load_claims",
    "load_seed_rule",
    "normalise_claims",
    "flag_diverged_seeds",
    "geometry_verdict",
    "evaluate_claims",
    "write_claims",
]

VERDICTS = ("reproduced", "not reproduced", "explained by geometry", "less than geometry",
            "geometry not ruled out", "inconclusive", "underpowered by design", "not tested")
"""Verdicts of a claim row (``role == "claim"``); other roles have no verdict."""
OUTCOMES = ("effect in the claim's direction", "effect in the opposite direction",
            "no significant effect", "equivalent within the margin", "not shown equivalent",
            "not tested")
"""Outcome of every row's own test after the family's Holm step (the last two: equivalence rows)."""
ROLES = ("claim", "negative control", "difference", "equivalence")
SUMMARY_COLUMNS = [
    "claim_id", "task", "role", "family", "kind", "claim", "test", "method", "metric",
    "variant", "reference", "unit", "n_units", "n_units_reference", "statistic", "df",
    "p_value", "p_opposite", "p_adjusted", "p_opposite_adjusted", "min_attainable_p",
    "family_size", "effect", "effect_ci_low", "effect_ci_high", "effect_name", "alpha",
    "margin", "outcome", "verdict", "robust_test", "robust_p_value", "robust_p_opposite",
    "robust_p_adjusted", "robust_p_opposite_adjusted", "robust_effect", "robust_ci_low",
    "robust_ci_high", "robust_outcome", "flagged_seeds", "verdict_without_flagged",
    "min_effect", "seeds_needed", "seeds_needed_4x_episodes", "undecided_why", "verdict_nested",
    "detail", "source",
]
"""Columns of ``claims.parquet``, one row per (claim, task, role); see docs/METRICS.md."""
DETAIL_COLUMNS = [
    "claim_id", "task", "role", "n_agents", "against", "statistic", "df", "p_value",
    "p_opposite", "p_adjusted", "p_opposite_adjusted", "effect", "effect_ci_low",
    "effect_ci_high", "unit", "n_units",
]
"""Columns of ``claims_detail.parquet``: per N, per compared variant, or per sensitivity cell."""
CONTROL_VARIANT = "greedy"
PLAN_EPISODE_FACTOR = 4
"""``seeds_needed_4x_episodes`` plans for this many times the evaluation episodes."""
FIGURES_BY_NAME = {f.name: f for f in FIGURES}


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
    return normalise_claims(_read(path))


def _read(path: str | Path) -> dict[str, Any]:
    with open(path, encoding="utf-8") as fh:
        return yaml.safe_load(fh) or {}


@dataclass(frozen=True)
class SeedRule:
    """The rule that flags a seed whose run diverged (``diverged_seeds`` in claims.yaml).

    Attributes:
        metric: Evaluation column (per seed: its mean over the episodes at ``sizes``).
        sizes: ``train`` (the training size N_train) or ``all`` evaluated sizes.
        threshold: Modified z-score above which a seed is flagged (Iglewicz-Hoaglin: 3.5).
        min_gap: It must also lie at least this far from the median seed (metric units).
        direction: ``greater``: a larger value is worse (e.g. terminal distance).
        reason: Why this rule, in words (quoted in the report).
    """

    metric: str
    sizes: str
    threshold: float
    min_gap: float
    direction: str
    reason: str

    def describe(self) -> str:
        """The rule in one sentence."""
        where = "at the training size" if self.sizes == "train" else "over every evaluated N"
        worse = "higher" if self.direction == "greater" else "lower"
        return (f"mean {self.metric} {where} with a modified z-score above "
                f"{self.threshold:g} ({worse} than the other seeds of its task and variant) and "
                f"at least {self.min_gap:g} from their median")


def load_seed_rule(doc: Mapping[str, Any] | str | Path) -> SeedRule | None:
    """The ``diverged_seeds`` rule of a claims document (or its path); None when absent.

    Raises:
        ValueError: Naming the key that is missing or wrong.
    """
    if isinstance(doc, (str, Path)):
        doc = _read(doc)
    raw = doc.get("diverged_seeds")
    if raw is None:
        return None
    if not isinstance(raw, Mapping):
        raise ValueError("diverged_seeds: expected a mapping")
    known = {"metric", "sizes", "threshold", "min_gap", "direction", "reason"}
    unknown = set(raw) - known
    if unknown:
        raise ValueError(f"diverged_seeds: unknown key(s) {sorted(unknown)}")
    for key in ("metric", "threshold", "reason"):
        if key not in raw:
            raise ValueError(f"diverged_seeds.{key}: required key missing")
    sizes = str(raw.get("sizes", "train"))
    if sizes not in ("train", "all"):
        raise ValueError(f"diverged_seeds.sizes: expected train | all, got {sizes!r}")
    direction = str(raw.get("direction", "greater"))
    if direction not in ("greater", "less"):
        raise ValueError(f"diverged_seeds.direction: expected greater | less, got {direction!r}")
    threshold = float(raw["threshold"])
    if not threshold > 0:
        raise ValueError(f"diverged_seeds.threshold: must be > 0, got {threshold}")
    gap = float(raw.get("min_gap", 0.0))
    if gap < 0:
        raise ValueError(f"diverged_seeds.min_gap: must be >= 0, got {gap}")
    return SeedRule(str(raw["metric"]), sizes, threshold, gap, direction,
                    " ".join(str(raw["reason"]).split()))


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
    "baselines", "figures", "min_effect", "min_effect_reason", "margin", "margin_reason", "kind",
    "inference",
}
KINDS = ("observation", "inference")


def normalise_claims(doc: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Validate a parsed claims document and fill in ``defaults``.

    Args:
        doc: The parsed YAML (keys ``defaults``, ``claims`` and optionally
            ``diverged_seeds``).

    Returns:
        One dict per claim.

    Raises:
        ValueError: Naming the claim and the key that is wrong.

    """
    defaults = dict(doc.get("defaults") or {})
    raw = doc.get("claims")
    if not isinstance(raw, list) or not raw:
        raise ValueError("claims: expected a non-empty list of claims")
    load_seed_rule(doc)  # a bad rule fails here, with the claims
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
        claim["figures"] = _check_figures(cid, claim.get("figures", []))
        out.append(claim)
    return out


def _check_figures(cid: str, names: Any) -> list[str]:
    """The ``figures:`` of a claim: a list of names of the figure registry."""
    if isinstance(names, str) or not isinstance(names, list):
        raise ValueError(f"claims[{cid}].figures: expected a list of figure names")
    unknown = [n for n in names if n not in FIGURES_BY_NAME]
    if unknown:
        raise ValueError(f"claims[{cid}].figures: unknown figure(s) {unknown}; known: "
                         f"{sorted(FIGURES_BY_NAME)}")
    return list(names)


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
    # the smallest effect worth detecting, stated with its reason (learning_onset: its band)
    if test != "learning_onset":
        for key in ("min_effect", "min_effect_reason"):
            if key not in claim:
                raise ValueError(f"claims[{cid}].{key}: required (the smallest effect worth "
                                 "detecting and why; it sets seeds_needed)")
    if "min_effect" in claim:
        eff = claim["min_effect"]
        if not isinstance(eff, (int, float)) or isinstance(eff, bool) or not eff > 0:
            raise ValueError(f"claims[{cid}].min_effect: expected a number > 0, got {eff!r}")
        if test == "variability_shrinks" and not eff < 1:
            raise ValueError(f"claims[{cid}].min_effect: a late / mid variability ratio below "
                             f"1, got {eff!r}")
    if claim.get("controls") == "geometry":
        for key in ("margin", "margin_reason"):
            if key not in claim:
                raise ValueError(f"claims[{cid}].{key}: required with controls: geometry (the "
                                 "equivalence margin of the difference to greedy and its "
                                 "physical reason)")
        m = claim["margin"]
        if not isinstance(m, (int, float)) or isinstance(m, bool) or not m > 0:
            raise ValueError(f"claims[{cid}].margin: expected a number > 0, got {m!r}")
    elif "margin" in claim:
        raise ValueError(f"claims[{cid}].margin: only claims with controls: geometry have one")
    if claim.get("kind") not in (None, *KINDS):
        raise ValueError(f"claims[{cid}].kind: expected one of {KINDS}, got {claim['kind']!r}")


# --------------------------------------------------------------------------- driver


def _roles(claim: Mapping[str, Any]) -> list[tuple[str, Subject]]:
    variant = claim.get("variant", "dgql")
    if claim.get("controls") == "geometry":
        return [("claim", Subject(variant)), ("negative control", Subject(CONTROL_VARIANT)),
                ("difference", Subject(variant, CONTROL_VARIANT))]
    return [("claim", Subject(variant))]


def _base_record(claim, task, role, subject: Subject) -> dict[str, Any]:
    return dict(claim_id=claim["id"], task=task, role=role, family=claim["family"],
                table=claim["table"],
                kind=str(claim.get("kind") or ""), claim=claim["text"], test=claim["test"],
                metric=claim["metric"], variant=subject.label, alpha=claim["alpha"],
                source=str(claim.get("source", "")), reference=_reference_name(claim, subject),
                _has_controls=claim.get("controls") == "geometry")


def _run(claim, task, tables, ctx, role, subject) -> tuple[dict[str, Any], Outcome | None]:
    rec = _base_record(claim, task, role, subject)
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


def _equivalence(claim, task, diff: Outcome | None) -> tuple[dict[str, Any], Outcome | None]:
    """The equivalence row of a controlled claim, from its difference row's result."""
    subject = Subject(claim.get("variant", "dgql"), CONTROL_VARIANT)
    rec = _base_record(claim, task, "equivalence", subject)
    margin = float(claim["margin"])
    rec["reference"] = f"+-{margin:g} ({' '.join(str(claim['margin_reason']).split())})"
    if diff is None or diff.crossed is None:
        rec["detail"] = "Not tested: the difference to greedy could not be tested."
        return rec, None
    return rec, equivalence_outcome(diff, margin, claim["alpha"])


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


def _group_key(rec: Mapping[str, Any]) -> tuple[str, bool]:
    """Holm groups: a family's tests of an effect, and separately its equivalence rows."""
    return rec["family"], rec["role"] == "equivalence"


def _outcome_word(equivalence: bool, adj_c: float, adj_o: float, alpha: float) -> str:
    if equivalence:
        return OUTCOMES[3] if adj_c < alpha else OUTCOMES[4]
    if adj_c < alpha:
        return OUTCOMES[0]
    if adj_o < alpha:
        return OUTCOMES[1]
    return OUTCOMES[2]


def _adjust_families(records: list[dict[str, Any]], outcomes: list[Outcome | None]) -> None:
    """Holm per family (and per family's equivalence rows), both directions; robust too."""
    groups: dict[tuple[str, bool], list[int]] = {}
    for i, (rec, out) in enumerate(zip(records, outcomes, strict=True)):
        if out is not None:
            groups.setdefault(_group_key(rec), []).append(i)
    for (_, is_eq), idx in groups.items():
        def adj(values):
            return stats.holm(np.array(values, float))[0]

        adj_c = adj([outcomes[i].p_claim for i in idx])
        adj_o = adj([outcomes[i].p_opposite for i in idx])
        rob = [outcomes[i].robust for i in idx]
        radj_c = adj([np.nan if r is None else r.p_claim for r in rob])
        radj_o = adj([np.nan if r is None else r.p_opposite for r in rob])
        for k, i in enumerate(idx):
            rec, out = records[i], outcomes[i]
            alpha = rec["alpha"]
            rec.update(p_adjusted=float(adj_c[k]), p_opposite_adjusted=float(adj_o[k]),
                       family_size=len(idx))
            rec["outcome"] = _outcome_word(is_eq, adj_c[k], adj_o[k], alpha)
            if out.robust is not None:
                rec.update(robust_p_adjusted=float(radj_c[k]),
                           robust_p_opposite_adjusted=float(radj_o[k]),
                           robust_outcome=_outcome_word(is_eq, radj_c[k], radj_o[k], alpha))
            rec["_floor_blocks"] = bool(out.min_p > alpha / len(idx))
            rec["_alpha_family"] = alpha / len(idx)
            if out.seeds_for is not None:
                rec["seeds_needed"] = out.seeds_for(rec["_alpha_family"])
                if rec["table"] == "eval":
                    rec["seeds_needed_4x_episodes"] = out.seeds_for(
                        rec["_alpha_family"], episode_factor=PLAN_EPISODE_FACTOR)


def geometry_verdict(control_shows: bool | None, difference_same: bool | None,
                     difference_opposite: bool | None, equivalent: bool | None) -> str:
    """The verdict of a controlled claim that holds, from its control rows (None: not tested).

    * ``reproduced``: the difference to greedy is significant in the paper's direction;
    * ``explained by geometry``: greedy shows the effect and the difference is
      equivalent to 0 within the margin;
    * ``less than geometry``: the difference is significant the other way and not
      equivalent;
    * ``geometry not ruled out``: anything else (neither significant nor
      equivalent, a control that does not show the effect, a control missing).
    """
    if difference_same is None:
        return "geometry not ruled out"
    if difference_same:
        return "reproduced"
    if equivalent and control_shows:
        return "explained by geometry"
    if difference_opposite and not equivalent:
        return "less than geometry"
    return "geometry not ruled out"


def _seeds_text(n: int | None, with_4x: int | None = None, table: str = "eval") -> str:
    if n is not None:
        return f"about {n} seeds"
    if table != "eval":
        return "no number of seeds"
    more = (f"; with 4x the evaluation episodes about {with_4x} seeds" if with_4x is not None
            else "; not with 4x the evaluation episodes either")
    return f"no number of seeds at these episodes (the episode and per-N parts alone are too " \
           f"large{more})"


def _geometry_sentence(verdict: str, control, difference, equivalence, claim) -> str:
    margin = float(claim["margin"])
    if verdict == "reproduced":
        return ("Reproduced beyond geometry: the paired difference to greedy is significant in "
                "the paper's direction.")
    if verdict == "explained by geometry":
        return (f"Explained by geometry: the greedy baseline (no learned coordination) shows the "
                f"effect, and the paired difference to it is equivalent to 0 within +-{margin:g} "
                f"(two one-sided tests, Holm p = {fmt_p(equivalence['p_adjusted'])}).")
    if verdict == "less than geometry":
        return ("Less than geometry: the effect holds, but the paired difference to greedy is "
                "significant in the opposite direction: the greedy baseline shows more of it "
                "than the policy does.")
    if difference is None or "p_adjusted" not in difference:
        return ("Geometry not ruled out: the crowding control could not run in full (see its "
                "rows).")
    parts = []
    if control is not None and control.get("outcome") != OUTCOMES[0]:
        parts.append("the greedy baseline does not show the effect significantly (more episodes, "
                     "not seeds, would sharpen it)")
    eq = equivalence or {}
    eff = claim.get("min_effect")
    parts.append(
        f"the difference to greedy is neither significant nor equivalent within +-{margin:g}; "
        f"{_seeds_text(difference.get('seeds_needed'), difference.get('seeds_needed_4x_episodes'))}"
        f" would detect a difference of {fmt(eff)} (the stated smallest effect) with power "
        f"0.8, and {_seeds_text(eq.get('seeds_needed'), eq.get('seeds_needed_4x_episodes'))} "
        f"would show equivalence with power 0.8 if the true difference were 0")
    return "Geometry not ruled out: " + "; ".join(parts) + "."


def _verdict(rec: dict[str, Any], out: Outcome, control: dict | None,
             difference: dict | None, equivalence: dict | None,
             claim: Mapping[str, Any]) -> tuple[str, str]:
    """(verdict, sentence) of a claim row from its own and its control rows."""
    alpha = rec["alpha"]
    sig = rec["p_adjusted"] < alpha
    opp = rec["p_opposite_adjusted"] < alpha
    if sig:
        if rec["_has_controls"]:
            tested = difference is not None and "p_adjusted" in difference
            eq_ok = (equivalence is not None and "p_adjusted" in equivalence
                     and equivalence["outcome"] == OUTCOMES[3])
            c_ok = (control is not None and "p_adjusted" in control
                    and control["outcome"] == OUTCOMES[0])
            verdict = geometry_verdict(
                c_ok if control is not None and "p_adjusted" in control else None,
                difference["outcome"] == OUTCOMES[0] if tested else None,
                difference["outcome"] == OUTCOMES[1] if tested else None,
                eq_ok)
            return verdict, _geometry_sentence(verdict, control, difference, equivalence, claim)
        return "reproduced", "Significant in the paper's direction."
    if opp:
        return "not reproduced", "Significant in the opposite direction."
    need = rec.get("seeds_needed")
    if rec["_floor_blocks"]:
        floor_need = stats.sign_test_seeds_needed(rec["_alpha_family"], out.two_sided)
        plan = (f"; at the stated smallest effect, {_seeds_text(need)} would give power 0.8"
                if need is not None else "")
        rec["seeds_needed"] = max(floor_need, need or 0)
        return ("underpowered by design",
                f"Underpowered by design (smallest attainable p = {fmt_p(out.min_p)} > alpha / "
                f"{rec['family_size']} = {fmt_p(rec['_alpha_family'])}): at least {floor_need} "
                f"seeds would be needed for the test to reach it{plan}.")
    plan = ""
    if out.seeds_for is not None:
        eff = claim.get("min_effect")
        what = (f"the stated smallest effect ({fmt(eff)})" if eff is not None
                else "the paper's value")
        seeds = _seeds_text(need, rec.get("seeds_needed_4x_episodes"), rec["table"])
        plan = f" At {what}, {seeds} would give power 0.8 at alpha / {rec['family_size']}."
    return "inconclusive", f"Not significant either way.{plan}"


UNDECIDED = ("inconclusive", "geometry not ruled out", "underpowered by design")


def _undecided_why(rec: Mapping[str, Any], difference: Mapping[str, Any] | None,
                   equivalence: Mapping[str, Any] | None) -> str | None:
    """Why a claim row is undecided (None for a decided row).

    Too few seeds, a design that seeds cannot fix, or an effect smaller than the
    one the row is powered for.
    """
    if rec.get("verdict") not in UNDECIDED:
        return None
    have = rec.get("n_units")
    if rec["verdict"] == "underpowered by design":
        return (f"too few seeds: the test's smallest p cannot reach alpha / "
                f"{rec['family_size']} with {have}; about {rec.get('seeds_needed')} needed")
    rows = [rec]
    if rec["verdict"] == "geometry not ruled out" and difference is not None:
        rows = [r for r in (difference, equivalence) if r is not None and "p_adjusted" in r]
        if not rows:
            return "the crowding control could not run"
        # the row's own seeds_needed is its claim test's; what is undecided is the control's
        return (f"geometry, not the claim's own test (DGQL - greedy: neither different nor "
                f"equivalent within the margin): {_why_from(rows, have, rec.get('table'))}")
    return _why_from(rows, have, rec.get("table"))


def _why_from(rows: Sequence[Mapping[str, Any]], have: Any, table: str | None) -> str:
    """Too few seeds, the design, or the effect, from the power plans of ``rows``."""
    needs = [r.get("seeds_needed") for r in rows]
    if any(n is None or pd.isna(n) for n in needs):
        more = [r.get("seeds_needed_4x_episodes") for r in rows]
        if table == "eval" and all(m is not None and not pd.isna(m) for m in more):
            return (f"the evaluation episodes, not the seeds: no number of seeds reaches power "
                    f"0.8 at the stated effect with these episodes; with 4x the episodes about "
                    f"{max(int(m) for m in more)} seeds would")
        return ("the design, not the seeds: the episode and shared per-N parts of the variance "
                "alone exceed what the stated effect allows")
    need = max(int(n) for n in needs)
    if have is not None and not pd.isna(have) and need > int(have):
        return f"too few seeds: about {need} needed for power 0.8 at the stated effect, {have} run"
    return (f"the effect, not the seeds: {have} seeds give power 0.8 at the stated effect "
            f"(about {need} needed), so the true effect is likely smaller than the stated one")


def nested_tables(tables: Mapping[str, pd.DataFrame], seeds: Sequence[int] | None,
                  episodes: int | None) -> dict[str, pd.DataFrame]:
    """The tables of a study nested in this one: only ``seeds``, only the first ``episodes``.

    Every variant's (and baseline's) rows keep the seeds listed, so a nested
    paper study's random baseline draws are its own; evaluation rows keep the
    episodes ``0 .. episodes - 1`` (episode e has the same start in both studies).
    """
    out = {}
    for name, df in tables.items():
        if df is None or not len(df):
            out[name] = df
            continue
        keep = np.ones(len(df), bool)
        if seeds is not None and "seed" in df.columns:
            keep &= df["seed"].isin(list(seeds)).to_numpy()
        if episodes is not None and name == "eval" and "episode" in df.columns:
            keep &= (df["episode"] < int(episodes)).to_numpy()
        out[name] = df[keep]
    return out


def flag_diverged_seeds(tables: Mapping[str, pd.DataFrame], rule: SeedRule | None,
                        n_train: int, baselines: tuple[str, ...]
                        ) -> dict[tuple[str, str], tuple[int, ...]]:
    """(task, variant) -> the seeds the rule flags, for every learned variant of the eval table.

    Baselines are never flagged (their seeds are not training runs). Nothing is
    dropped here: the flags go into every row that holds those seeds.
    """
    ev = tables.get("eval")
    if rule is None or ev is None or len(ev) == 0 or rule.metric not in ev.columns:
        return {}
    sub = ev if rule.sizes == "all" else ev[ev["n_agents"] == n_train]
    out: dict[tuple[str, str], tuple[int, ...]] = {}
    for (task, variant), g in sub.groupby(["task", "variant"], sort=True):
        if variant in baselines:
            continue
        means = g.groupby("seed")[rule.metric].mean().dropna()
        flags = robust.diverged_seeds(means.to_numpy(float), rule.threshold, rule.min_gap,
                                      rule.direction)
        if flags.any():
            out[(str(task), str(variant))] = tuple(int(s) for s in means.index[flags])
    return out


def _row_variants(claim: Mapping[str, Any], role: str) -> list[str]:
    """The learned variants whose seeds a row's test uses."""
    if role == "negative control":
        return []
    names = [claim.get("variant", "dgql")]
    against = claim.get("against") or {}
    if "variant" in against:
        names.append(str(against["variant"]))
    names += list(claim.get("variants") or [])
    return names


def _flag_text(flags: Mapping[tuple[str, str], tuple[int, ...]], task: str,
               variants: Sequence[str]) -> str:
    return "; ".join(f"{v}: {', '.join(str(s) for s in flags[(task, v)])}"
                     for v in variants if (task, v) in flags)


def _without(tables: Mapping[str, pd.DataFrame],
             flags: Mapping[tuple[str, str], tuple[int, ...]]) -> dict[str, pd.DataFrame]:
    out = {}
    for name, df in tables.items():
        if df is None or not len(df) or not {"task", "variant", "seed"} <= set(df.columns):
            out[name] = df
            continue
        drop = np.zeros(len(df), bool)
        for (task, variant), seeds in flags.items():
            drop |= ((df["task"] == task) & (df["variant"] == variant)
                     & df["seed"].isin(list(seeds))).to_numpy()
        out[name] = df[~drop]
    return out


def _robust_fields(out: Outcome) -> dict[str, Any]:
    r: Companion | None = out.robust
    if r is None:
        return {}
    return dict(robust_test=r.test, robust_p_value=r.p_claim, robust_p_opposite=r.p_opposite,
                robust_effect=r.effect, robust_ci_low=r.ci_low, robust_ci_high=r.ci_high)


def _robust_sentence(rec: Mapping[str, Any]) -> str:
    if not isinstance(rec.get("robust_test"), str):
        return ""
    if "(the main test is already one)" in rec["robust_test"]:
        return ""
    agree = rec.get("robust_outcome") == rec.get("outcome")
    return (f" Robust companion ({rec['robust_test']}): {rec.get('robust_outcome')} (Holm p = "
            f"{fmt_p(rec.get('robust_p_adjusted', np.nan))}), "
            + ("the same outcome." if agree else "a different outcome from the main test: read "
               "the verdict with the per-seed values in mind."))


def evaluate_claims(
    claims: list[dict[str, Any]] | Mapping[str, Any] | str | Path,
    tables: Mapping[str, pd.DataFrame],
    n_train: int | None = None,
    *,
    seed: int = Context.seed,
    n_boot: int = Context.n_boot,
    seed_rule: SeedRule | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Evaluate every claim on every task it names.

    Args:
        claims: Claims as returned by :func:`load_claims`, a parsed claims
            document, or the path of ``claims.yaml`` (whose ``diverged_seeds``
            rule is then used unless ``seed_rule`` is given).
        tables: ``{"train": df, "eval": df}`` with the swarmscale column contract;
            a missing table makes its claims "not tested".
        n_train: Training swarm size; default from the tables' ``n_train`` column.
        seed: Base seed of the per-N bootstraps (the study's ``report.seed``).
        n_boot: Bootstrap resamples of the per-N tests (``report.n_boot``).
        seed_rule: The diverged-seed rule (:func:`load_seed_rule`); None flags nothing.

    Returns:
        ``(summary, detail)``: one row per (claim, task, role) with
        :data:`SUMMARY_COLUMNS`, and one row per (claim, task, role, N or
        compared variant or sensitivity cell) with :data:`DETAIL_COLUMNS`.

    """
    if isinstance(claims, (str, Path)):
        doc = _read(claims)
        claims = normalise_claims(doc)
        seed_rule = seed_rule if seed_rule is not None else load_seed_rule(doc)
    elif isinstance(claims, Mapping):
        seed_rule = seed_rule if seed_rule is not None else load_seed_rule(claims)
        claims = normalise_claims(claims)
    baselines = tuple(claims[0].get("baselines", DEFAULT_BASELINES)) if claims else ()
    n_tr = int(n_train) if n_train else n_train_of(tables)
    ctx = Context(n_tr, baselines, int(seed), int(n_boot))
    flags = flag_diverged_seeds(tables, seed_rule, n_tr, baselines)
    records, outcomes, details, claim_of = [], [], [], []
    for claim in claims:
        for task in claim["tasks"]:
            diff_out = None
            for role, subject in _roles(claim):
                rec, out = _run(claim, task, tables, ctx, role, subject)
                records.append(rec)
                outcomes.append(out)
                claim_of.append(claim)
                if role == "difference":
                    diff_out = out
                for r in (out.rows if out is not None else []):
                    details.append(dict(claim_id=claim["id"], task=task, role=role, **r))
            if claim.get("controls") == "geometry":
                rec, out = _equivalence(claim, task, diff_out)
                records.append(rec)
                outcomes.append(out)
                claim_of.append(claim)
    _adjust_families(records, outcomes)
    by_key = {(r["claim_id"], r["task"], r["role"]): r for r in records}
    for rec, out, claim in zip(records, outcomes, claim_of, strict=True):
        rec["flagged_seeds"] = _flag_text(flags, rec["task"], _row_variants(claim, rec["role"]))
        if rec["role"] != "equivalence" and claim.get("min_effect") is not None:
            rec["min_effect"] = abs(float(claim["min_effect"]))
        if claim.get("controls") == "geometry":
            rec["margin"] = float(claim["margin"])
        if out is None:
            rec.update(outcome="not tested", verdict="not tested" if rec["role"] == "claim"
                       else None)
            continue
        rec.update(statistic=out.statistic, df=out.df, p_value=out.p_claim,
                   p_opposite=out.p_opposite, min_attainable_p=out.min_p, effect=out.effect,
                   effect_ci_low=out.ci_low, effect_ci_high=out.ci_high,
                   effect_name=out.effect_name, unit=out.unit, n_units=out.n_units,
                   n_units_reference=out.n_units_reference, method=out.method,
                   **_robust_fields(out))
    for rec, out, claim in zip(records, outcomes, claim_of, strict=True):
        if out is None:
            continue
        tail = (f" Family {rec['family']!r} ({rec['family_size']} rows, Holm): p = "
                f"{fmt_p(rec['p_adjusted'])}, opposite direction p = "
                f"{fmt_p(rec['p_opposite_adjusted'])}.")
        flagged = (f" Seeds flagged as diverged in this row (kept in every test): "
                   f"{rec['flagged_seeds']}." if rec["flagged_seeds"] else "")
        if rec["role"] != "claim":
            rec.update(verdict=None, detail=f"{out.detail}{_robust_sentence(rec)}{flagged}{tail}")
            continue
        key = (rec["claim_id"], rec["task"])
        verdict, why = _verdict(rec, out, by_key.get((*key, "negative control")),
                                by_key.get((*key, "difference")),
                                by_key.get((*key, "equivalence")), claim)
        combo = ""
        if rec["_has_controls"]:
            combo = " " + " ".join(
                f"{r['role'].capitalize()} ({r['variant']}): {r['outcome']}"
                + (f", {fmt(r.get('effect', np.nan))} (CI {fmt(r.get('effect_ci_low'))} "
                   f"to {fmt(r.get('effect_ci_high'))}, Holm p = {fmt_p(r['p_adjusted'])})."
                   if r.get("p_adjusted") is not None else ".")
                for r in (by_key.get((*key, role)) for role in
                          ("negative control", "difference", "equivalence"))
                if r is not None)
        rec.update(verdict=verdict,
                   detail=f"{why} {out.detail}{combo}{_robust_sentence(rec)}{flagged}{tail}")
        rec["undecided_why"] = _undecided_why(rec, by_key.get((*key, "difference")),
                                              by_key.get((*key, "equivalence")))
    if flags:
        again, _ = evaluate_claims(claims, _without(tables, flags), n_tr, seed=seed,
                                   n_boot=n_boot, seed_rule=None)
        other = again.set_index(["claim_id", "task", "role"])["verdict"]
        for rec in records:
            if rec["role"] == "claim" and rec["flagged_seeds"]:
                key = (rec["claim_id"], rec["task"], "claim")
                rec["verdict_without_flagged"] = (str(other[key]) if key in other.index
                                                  else "not tested")
    summary = pd.DataFrame(records).reindex(columns=SUMMARY_COLUMNS)
    for col in ("statistic", "df", "p_value", "p_opposite", "p_adjusted", "p_opposite_adjusted",
                "min_attainable_p", "effect", "effect_ci_low", "effect_ci_high", "alpha",
                "margin", "robust_p_value", "robust_p_opposite", "robust_p_adjusted",
                "robust_p_opposite_adjusted", "robust_effect", "robust_ci_low", "robust_ci_high",
                "min_effect"):
        summary[col] = summary[col].astype(float)
    for col in ("n_units", "n_units_reference", "family_size", "seeds_needed",
                "seeds_needed_4x_episodes"):
        summary[col] = summary[col].astype("Int64")
    for col in ("verdict", "verdict_without_flagged", "robust_test", "robust_outcome",
                "method", "kind", "flagged_seeds", "undecided_why", "verdict_nested"):
        summary[col] = summary[col].astype("string")
    summary["flagged_seeds"] = summary["flagged_seeds"].fillna("")
    summary["kind"] = summary["kind"].fillna("")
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
    *,
    seed: int = Context.seed,
    n_boot: int = Context.n_boot,
    nested_seeds: Sequence[int] | None = None,
    nested_episodes: int | None = None,
) -> pd.DataFrame:
    """Evaluate ``claims_path`` on ``tables`` and write ``claims.parquet`` (and the detail).

    Args:
        claims_path: Path of ``claims.yaml``.
        tables: ``{"train": df, "eval": df}``.
        out_parquet: Output path of the summary (``results/stats/claims.parquet``).
        detail_parquet: Optional output path of the per-N detail table.
        metadata: Key-value metadata stored in the Parquet files, e.g.
            :func:`swarmscale.io.provenance` of the run config.
        seed: Base seed of the per-N bootstraps (``report.seed``).
        n_boot: Bootstrap resamples (``report.n_boot``).
        nested_seeds: Seeds of a study nested in this one (``report.nested_seeds``):
            ``verdict_nested`` is the verdict the same claims reach on them alone.
        nested_episodes: The nested study's evaluation episodes (its first ones).

    Returns:
        The summary table.

    """
    from swarmscale.tables import write_parquet

    summary, detail = evaluate_claims(claims_path, tables, seed=seed, n_boot=n_boot)
    if nested_seeds is not None or nested_episodes is not None:
        small, _ = evaluate_claims(claims_path, nested_tables(tables, nested_seeds,
                                                              nested_episodes),
                                   seed=seed, n_boot=n_boot)
        verdicts = small.set_index(["claim_id", "task", "role"])["verdict"]
        keys = list(zip(summary["claim_id"], summary["task"], summary["role"], strict=True))
        summary["verdict_nested"] = pd.array(
            [verdicts.get(k) if k[2] == "claim" else None for k in keys], dtype="string")
    meta = dict(metadata or {})
    write_parquet(summary, out_parquet, meta)
    if detail_parquet is not None:
        write_parquet(detail, detail_parquet, meta)
    counts = summary.loc[summary["role"] == "claim", "verdict"].value_counts().to_dict()
    logger.info("wrote %s: %s", out_parquet, counts)
    return summary
