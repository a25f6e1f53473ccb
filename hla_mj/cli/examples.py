"""``hla-mj examples``: the example files installed with the package, listed or copied to edit."""
from __future__ import annotations

__all__ = ["register_cli"]


def _cmd_examples(args) -> int:
    from hla_mj.cli import print_result
    from hla_mj.experiments.examples import copy_examples, examples_dir, list_examples
    if args.examples_command == "copy":
        written = copy_examples(args.dir, overwrite=args.overwrite)
        print_result({"copied": len(written), "to": str(args.dir),
                      "try": f"hla-mj simulate {args.dir}/experiments/fig8_open_loop.toml --out runs/fig8"},
                     args.json)
        return 0
    listing = list_examples()
    if args.json:
        print_result({"folder": str(examples_dir()), **listing}, True)
        return 0
    print(f"installed examples ({examples_dir()}); each name runs as it is, "
          f"e.g. 'hla-mj simulate fig8_open_loop --out runs/fig8':")
    for kind, names in listing.items():
        print(f"  {kind}: " + ", ".join(names))
    print("'hla-mj examples copy DIR' copies them into DIR to edit.")
    return 0


def register_cli(sub) -> None:
    """Add ``examples`` (list) and ``examples copy DIR`` to the ``hla-mj`` command line."""
    p = sub.add_parser("examples", help="list the installed example experiments, campaigns and vehicles; "
                       "'examples copy DIR' copies them to edit")
    p.add_argument("--json", action="store_true", help="print JSON")
    es = p.add_subparsers(dest="examples_command", required=False, metavar="{copy}")
    c = es.add_parser("copy", help="copy every example into DIR (experiments/, campaigns/, vehicles/, scripts)")
    c.add_argument("dir", help="destination folder (created if needed)")
    c.add_argument("--overwrite", action="store_true", help="replace example files already in DIR")
    c.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_examples)
