"""``rammer-mj view``: the browser viewer's subcommand.

Registered by ``rammer_mj.cli`` through its plugin hook.  viser and the app
are imported inside the command only, so ``rammer-mj trial`` never loads them.
"""

from __future__ import annotations

import argparse
import errno
import ipaddress
import logging
import os
import signal
import socket
import sys

from rammer_mj.config import ConfigError

__all__ = ["register", "cmd_view", "free_port"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
PORT_TRIES = 50


def register(subparsers: argparse._SubParsersAction) -> None:
    from rammer_mj.cli import add_config_options

    p = subparsers.add_parser(
        "view", help="open the browser viewer: watch, replay and question a ram",
        description="Serve the viewer (viser) until Ctrl-C: set the inputs, press Ram, watch "
                    "the shell go in beside the velocity and pressure curves.")
    add_config_options(p)
    p.add_argument("--host", default=DEFAULT_HOST,
                   help="address to listen on (default 127.0.0.1: this machine only; "
                        "0.0.0.0 opens the viewer to the network)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT,
                   help="port (default 8080; if busy, the next free one, said aloud)")
    p.set_defaults(func=cmd_view)


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def free_port(host: str, port: int, tries: int = PORT_TRIES) -> int:
    """``port`` if it can be bound on ``host``, else the next free one (ConfigError if none).

    viser itself moves silently to the next port when one is taken (and, for a
    host that is not an address of this machine, tries 1000 ports and hangs),
    so the choice is made here, where it can be said.
    """
    if not 0 <= port <= 65535:
        raise ConfigError(f"--port {port} is not a port; use 1-65535 "
                          "(or 0 for any free port)")
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError):
        raise ConfigError(f"--host {host!r} is not a known address; use 127.0.0.1 "
                          "(this machine only) or 0.0.0.0 (all interfaces)") from None
    family, _type, _proto, _canon, sockaddr = infos[0]
    last = min(port + tries, 65536) if port else 1
    for p in range(port, last):
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as asyncio's server does
            try:
                s.bind((sockaddr[0], p, *sockaddr[2:]))
                return s.getsockname()[1] if port == 0 else p
            except OSError as err:
                if err.errno == errno.EADDRINUSE:
                    continue
                if err.errno == errno.EACCES:
                    raise ConfigError(f"port {p} needs privileges on {host}; "
                                      "use a port ≥ 1024, e.g. --port 8080") from None
                raise ConfigError(f"cannot listen on {host}:{p} ({err.strerror}); use "
                                  "--host 127.0.0.1 or an address of this machine") from None
    raise ConfigError(f"ports {port}-{last - 1} on {host} are all busy; "
                      "choose another with --port")


def cmd_view(args: argparse.Namespace) -> int:
    from rammer_mj import check_timestep
    from rammer_mj.cli import config_from_args

    from .fields import check_viewer_limits

    cfg = config_from_args(args)
    check_timestep(cfg)            # refuse before anything is served, as `trial` does
    check_viewer_limits(cfg)       # and what the viewer will not run in seconds
    host = args.host
    port = free_port(host, args.port)

    from .app import ViewerApp  # viser only now

    # A connection that is not a websocket (a port probe, a half-open socket) makes
    # websockets log a traceback; the viewer has nothing to say about it.
    logging.getLogger("websockets.server").setLevel(logging.CRITICAL)

    app = ViewerApp(cfg, host=host, port=port)
    old_term = None
    stopped = True

    def _terminate(signum, frame):  # SIGTERM: the same clean stop as Ctrl-C
        raise KeyboardInterrupt

    try:
        try:
            old_term = signal.signal(signal.SIGTERM, _terminate)
        except ValueError:  # not the main thread (an embedding program): leave signals be
            old_term = None
        if args.port and app.port != args.port:
            print(f"rammer-mj view: port {args.port} is busy; using port {app.port} instead",
                  flush=True)
        shown = "127.0.0.1" if host in ("0.0.0.0", "::", "") else host
        if ":" in shown:
            shown = f"[{shown}]"
        print(f"rammer-mj view: serving on http://{shown}:{app.port}/  (Ctrl-C to stop)",
              flush=True)
        if not _is_loopback(host):
            print(f"rammer-mj view: listening on {host}: other machines can reach this viewer",
                  flush=True)
        app.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        try:
            stopped = app.close()
        except KeyboardInterrupt:  # a second Ctrl-C while stopping: stop harder
            stopped = False
    if not stopped:
        # A ram that would not stop: leave now, before the interpreter's teardown
        # frees what MuJoCo is still using in that thread.
        print("rammer-mj view: stopped (a ram was still running)", file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(0)
    said = " (the running ram cancelled)" if app.cancelled_on_close else ""
    print(f"rammer-mj view: stopped{said}", file=sys.stderr, flush=True)
    return 0
