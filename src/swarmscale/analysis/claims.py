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
design".

The tests themselves (:data:`TESTS`) live in :mod:`swarmscale.analysis.claim_tests`.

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
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from swarmscale.analysis import stats
from swarmscale.analysis.claim_tests import (
    DEFAULT_BASELINES,
    TESTS,
    Context,
    NotTestedError,
    Outcome,
    Subject,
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
CONTROL_VARIANT = "greedy"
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
    "baselines", "figures",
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
                f"Underpowered by design (smallest attainable p = {fmt_p(out.min_p)} > alpha / "
                f"{rec['family_size']} = {fmt_p(rec['_alpha_family'])}): at least {need} seeds "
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
        n_train: Training swarm size; default from the tables' ``n_train`` column.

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
    ctx = Context(int(n_train) if n_train else n_train_of(tables), baselines)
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
                f"{fmt_p(rec['p_adjusted'])}, opposite direction p = "
                f"{fmt_p(rec['p_opposite_adjusted'])}.")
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
                + (f", {fmt(r.get('effect', np.nan))} (95% CI {fmt(r.get('effect_ci_low'))} "
                   f"to {fmt(r.get('effect_ci_high'))}, p = {fmt_p(r['p_adjusted'])})."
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
    from swarmscale.tables import write_parquet

    summary, detail = evaluate_claims(claims_path, tables)
    meta = dict(metadata or {})
    write_parquet(summary, out_parquet, meta)
    if detail_parquet is not None:
        write_parquet(detail, detail_parquet, meta)
    counts = summary.loc[summary["role"] == "claim", "verdict"].value_counts().to_dict()
    logger.info("wrote %s: %s", out_parquet, counts)
    return summary
