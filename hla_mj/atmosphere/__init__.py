"""Stage 1b, the air the vehicle flies through: steady wind, discrete gusts
(one-minus-cosine, with uniform, penetration and four-point spatial modes) and
Dryden turbulence (JSBSim's ``models/atmosphere``).

Takes in: times (s) and points in earth axes (m); gust and turbulence
parameters (SI).
Gives out: :class:`~hla_mj.atmosphere.wind.WindField`, whose evaluators return
the wind velocity at many points at once (earth axes, m/s), and the gust and
turbulence disturbances it sums.
May import: :mod:`hla_mj.core`. Not the force models, the vehicle or anything above.
"""
