"""``hla-mj vehicle show``: a vehicle file resolved (``extends`` followed, derived values
filled in), each value marked given, inherited or derived.
"""
from __future__ import annotations

__all__ = ["register_cli"]

_EPILOG = """\
example:
  hla-mj vehicle show my_airship.toml          # every value, marked given / inherited / derived
  hla-mj vehicle show my_airship.toml --only derived
  hla-mj vehicle show my_airship.toml --json   # {"values": {key: {"value", "status"}}}

A vehicle file may start with  extends = "bqr"  (or a path) and give only what
changes; see the README's "Your own airship".
"""


def _cmd_show(args) -> int:
    import json

    from hla_mj.experiments.examples import resolve_input
    from hla_mj.vehicle.definition import load_vehicle
    from hla_mj.vehicle.derive import flatten
    v = load_vehicle(resolve_input(args.file, "vehicle"))
    values = flatten(v.toml)
    rows = {k: {"value": val, "status": v.provenance.get(k, "given")} for k, val in values.items()}
    if args.only:
        rows = {k: r for k, r in rows.items() if r["status"].startswith(args.only)}
    am = v.components["apparent_mass"]
    if args.json:
        print(json.dumps({"vehicle": v.name, "file": str(v.path), "apparent_mass_method": am.method,
                          "apparent_mass_coupling": am.coupling,
                          "tail_munk_couple": am.tail_munk_couple,
                          "values": rows, "warnings": v.file_warnings}, indent=2))
        return 0
    print(f"{v.name}  ({v.path})")
    print(f"apparent mass: hull by {am.method}; tail panels {'on' if am.tail.any() else 'off'}, "
          f"payload container {'on' if am.payload_own.any() else 'off'} ([added_mass] tail, payload); "
          f"in the step: {'the full 6 x 6' if am.coupling == 'full' else 'its diagonal'} "
          f"([added_mass] coupling = {am.coupling!r}); the tail plates' Munk couple "
          f"{'once, in their lift' if am.tail_plates_in_step()[3] else 'in their lift and in Kirchhoff terms'} "
          f"([added_mass] tail_munk_couple = {am.tail_munk_couple!r})")
    width = max((len(k) for k in rows), default=10)
    table = None
    for k, r in rows.items():
        t = k.split(".")[0]
        if t != table:
            print(f"[{t}]")
            table = t
        status, how = _status(r["status"])
        print(f"  {k:<{width}}  {_show_value(r['value']):<28} {status}" + (f"  ({how})" if how else ""))
    counts: dict[str, int] = {}
    for r in rows.values():
        s = _status(r["status"])[0].split(" ")[0]
        counts[s] = counts.get(s, 0) + 1
    print(", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    return 0


def _status(st: str) -> tuple[str, str]:
    """(status, how) of a provenance entry; an inherited value kept although what it depends
    on changed reads ``inherited`` with the warning as its how."""
    from hla_mj.vehicle.derive import KEPT
    if st.startswith(KEPT):
        return "inherited", "WARNING: " + st.split("; ", 1)[1]
    status, _, how = st.partition(": ")
    return status, how


def _show_value(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_show_value(x) for x in v) + "]"
    return repr(v) if isinstance(v, str) else str(v)


def register_cli(sub) -> None:
    """Add ``hla-mj vehicle`` to the command line."""
    from hla_mj.cli import HelpFormatter
    p = sub.add_parser("vehicle", help="vehicle files: show one resolved, each value given/inherited/derived",
                       description=__doc__.strip(), epilog=_EPILOG, formatter_class=HelpFormatter)
    vs = p.add_subparsers(dest="vehicle_command", required=True)
    s = vs.add_parser("show", help="print the resolved vehicle", description=__doc__.strip(),
                      epilog=_EPILOG, formatter_class=HelpFormatter)
    s.add_argument("file", help="vehicle TOML file (may extend another) or installed example name "
                   "(hla-mj examples)")
    s.add_argument("--only", choices=("given", "inherited", "derived"), default=None,
                   help="show only the values of this status")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=_cmd_show)
