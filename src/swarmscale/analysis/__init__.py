"""From tables to verdicts: statistics, claims, ablations, figures, report, publishing.

Statistics, the paper's claims as tests, ablation comparisons, figures,
report text and the citable artefacts.

``analysis`` reads tables only; it never imports :mod:`swarmscale.learn` or
:mod:`swarmscale.sim`.
"""
