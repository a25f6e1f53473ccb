"""Stage 7, the paper: *Heavy-Lift Airship Dynamics* (J. Aircraft, 1983)
reproduced: its published values, Table 2's comparison and tolerances,
Fig. 2 and 4 to 8, the calibrated-parameter list and ``hla-mj reproduce``.

Takes in: the general tools below and ``published_values.toml`` (paper units).
Gives out: the report (``report.md``, ``report.json``, figures).
May import: every stage below. Nothing below imports it: a user studying
their own vehicle never loads the paper.
"""
