"""``hla-mj campaign``: run a campaign file on Dask (:mod:`hla_mj.experiments.campaign`)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

__all__ = ["register_cli"]


# ---------------------------------------------------------------------------- command line
def _cmd_campaign(args) -> int:
    from hla_mj.cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_STOPPED
    from hla_mj.experiments.campaign import run_campaign
    from hla_mj.experiments.examples import resolve_input
    campaign = resolve_input(args.campaign, "campaign")
    from hla_mj.core.outputs import check_folder_kind
    check_folder_kind(args.out, "campaign")

    def say(msg: str) -> None:
        print(f"hla-mj campaign: {msg}" if msg.startswith("warning") else f"hla-mj campaign: dashboard {msg}",
              file=sys.stderr)
    try:
        rep = run_campaign(campaign, args.out, workers=args.workers, scheduler=args.scheduler,
                           max_runs=args.max_runs, restart=args.restart, retry_failed=args.retry_failed,
                           histories=True if args.histories else None,
                           progress=False if args.no_progress else None,
                           connect_timeout=args.connect_timeout, host=args.host, announce=say)
    except KeyboardInterrupt:       # Ctrl-C or SIGTERM: the finished rows were written
        print("hla-mj campaign: interrupted; the finished runs are kept, the same command resumes",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.json:
        print(json.dumps(rep))
    else:
        from hla_mj.cli import print_result
        print_result({**rep, "summary": str(Path(rep["out"]) / "summary.md")}, False)
    return EXIT_STOPPED if rep["failed"] else EXIT_OK


def register_cli(sub) -> None:
    """Add ``campaign`` to the ``hla-mj`` command line."""
    p = sub.add_parser("campaign", help="run a campaign file (sweep, Monte Carlo) on Dask: runs.parquet, "
                       "summary.md; resumable")
    p.add_argument("campaign", help="campaign TOML file or installed example name (hla-mj examples)")
    p.add_argument("--out", required=True, help="output folder (the same folder resumes)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes of the embedded Dask cluster (default: cores)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler, tcp://host:port")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for --scheduler before giving up")
    p.add_argument("--host", default="127.0.0.1",
                   help="address every listener of the embedded cluster binds to, dashboard included "
                        "(0.0.0.0 opens them to the network)")
    p.add_argument("--max-runs", type=int, default=None, help="run at most N of the unfinished runs now, "
                   "sample by sample across the sweep points")
    p.add_argument("--restart", action="store_true", help="discard the folder's runs (a changed campaign)")
    p.add_argument("--retry-failed", action="store_true", help="run the failed runs again")
    p.add_argument("--histories", action="store_true", help="keep each run's channels under OUT/runs/")
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")
    p.add_argument("--json", action="store_true", help="print one JSON line")
    p.set_defaults(func=_cmd_campaign)
