"""Stage 3, the executive: one vehicle in MuJoCo with every hla_mj force
injected in MuJoCo's control callback, stepped and read in the paper's terms.

This stage is MuJoCo glue and holds no physics of its own: the adapter
(:mod:`~hla_mj.simulation.airship`), the callback (:mod:`~hla_mj.simulation.kernel`:
frames, sums, cables' generalized forces; its records :mod:`~hla_mj.simulation.kernel_layout`,
its MuJoCo symbols :mod:`~hla_mj.simulation.kernel_native`, its set-up
:mod:`~hla_mj.simulation.kernel_packing`), the mass-matrix patch
(:mod:`~hla_mj.simulation.apparent_mass`), the physical range (:mod:`~hla_mj.simulation.limits`).
Every force and wind model it calls is the one of :mod:`hla_mj.forces` and
:mod:`hla_mj.atmosphere`.

Takes in: a :class:`~hla_mj.vehicle.Vehicle`, a configuration, a
:class:`~hla_mj.atmosphere.wind.WindField`, inputs on the ctrl channels
(six mixer commands, 16 direct controls, six gust channels).
The forces of each evaluation come from the one compiled evaluation
(:func:`~hla_mj.simulation.kernel.evaluate`), called by MuJoCo's control callback as
native code or, selectable per vehicle (``kernel="python"``), from a Python callback.
Gives out: :class:`~hla_mj.simulation.airship.Airship` (``step``, ``flight_state``,
``loads``, states for ``mjd_transitionFD``) and the operating-point application
that analysis and control share (:mod:`~hla_mj.simulation.operating_point`).
May import: :mod:`hla_mj.vehicle`, :mod:`hla_mj.forces`, :mod:`hla_mj.atmosphere`,
:mod:`hla_mj.core`.
"""
