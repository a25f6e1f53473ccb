"""``python -m hla_mj.cli``: the same as ``hla-mj``."""
from hla_mj.cli import main

raise SystemExit(main())
