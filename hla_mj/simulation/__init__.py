"""Stage 3, the executive: one vehicle in MuJoCo with every hla_mj force
injected in MuJoCo's control callback, stepped and read in the paper's terms.

Takes in: a :class:`~hla_mj.vehicle.Vehicle`, a configuration, a
:class:`~hla_mj.atmosphere.wind.WindField`, inputs on the ctrl channels
(six mixer commands, 16 direct controls, six gust channels).
The forces of each evaluation come from the compiled kernel
(:mod:`~hla_mj.simulation.kernel`, MuJoCo's control callback as native code) or,
selectable per vehicle, from the numpy reference in ``Airship._callback``.
Gives out: :class:`~hla_mj.simulation.airship.Airship` (``step``, ``flight_state``,
``loads``, states for ``mjd_transitionFD``) and the operating-point application
that analysis and control share (:mod:`~hla_mj.simulation.operating_point`).
May import: :mod:`hla_mj.vehicle`, :mod:`hla_mj.forces`, :mod:`hla_mj.atmosphere`,
:mod:`hla_mj.core`.
"""
