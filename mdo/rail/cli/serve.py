"""``railmdo serve RUN_DIR``: the live dashboard of a run folder (finished or running).

Prints the address, then serves until Ctrl-C. Read-only: nothing in the run folder or its
store is written. Loopback by default; ``--host`` opens it wider, with a warning line (the
page shows the study's data to whoever reaches the port; there is no login).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from railmdo.mdo.rail.cli.common import CliError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="the live dashboard of a run folder: runs, convergence, criteria plots, designs",
    )
    p.add_argument("folder", type=Path, help="the run folder (may belong to a running study)")
    p.add_argument(
        "--port",
        type=int,
        default=8765,
        help="TCP port (0-65535; 0: any free port; default 8765)",
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1, this machine only; 0.0.0.0: every "
        "interface, with a warning)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.dashboard import is_loopback, make_server

    if not 0 <= args.port <= 65535:
        raise CliError(f"--port: must be within [0, 65535] (got {args.port})")
    try:
        server = make_server(args.folder, args.host, args.port)
    except ImportError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(
            f"--host {args.host} --port {args.port}: cannot listen there "
            f"({exc.strerror or exc}); choose another --port (0: any free one)"
        ) from None
    if not is_loopback(args.host):
        print(
            f"railmdo: warning: --host {args.host}: the dashboard is reachable from other "
            "machines, without a login; it shows this study's data to anyone who reaches the "
            "port",
            file=sys.stderr,
            flush=True,
        )
    print(f"railmdo: dashboard of {server.reader.folder} at {server.url}", flush=True)
    print("railmdo: read-only; Ctrl-C stops it", file=sys.stderr, flush=True)
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return 0
