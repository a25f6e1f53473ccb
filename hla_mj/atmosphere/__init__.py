"""Stage 1b, the air the vehicle flies through: steady wind, discrete gusts
(one-minus-cosine, with uniform, penetration and four-point spatial modes) and
Dryden turbulence (JSBSim's ``models/atmosphere``).

Takes in: times (s) and points in earth axes (m); gust and turbulence
parameters (SI).
Gives out: :class:`~hla_mj.atmosphere.wind.WindField`, whose evaluators return
the wind velocity at many points at once (earth axes, m/s), and the gust and
turbulence disturbances it sums.
The models are written once, compiled (:mod:`~hla_mj.atmosphere.field`: the
one-minus-cosine profile, penetration, the four-point field, the Dryden field's lookup,
the wind shift, their sum at a vehicle's points); the classes are their set-up and Python
API, evaluated through those same functions, as the compiled step evaluates them.
May import: :mod:`hla_mj.core`. Not the force models, the vehicle or anything above.
"""
