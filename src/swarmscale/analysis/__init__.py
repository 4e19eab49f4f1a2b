"""From tables to verdicts: statistics, the paper's claims as tests, ablation
comparisons, figures, report text and publishing.

``analysis`` reads tables only; it never imports :mod:`swarmscale.learn` or
:mod:`swarmscale.sim`.
"""
