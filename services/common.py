"""What every service shares: the key expressions, the Zenoh session, signals, logging.

One Zenoh session per process, opened from an explicit config (multicast scouting off,
explicit endpoints: routers listen, everything else connects), everything declared once,
and undeclared and closed explicitly at the end (`Declared.close`): a process that still
held a subscriber with a callback was seen to hang at exit.
"""
from __future__ import annotations

import collections
import faulthandler
import json
import logging
import os
import re
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import zenoh

from agileflight.cluster.config import DEFAULT_ROUTER

log = logging.getLogger("agileflight")


# ------------------------------------------------------------------------------ keys
class Keys:
    """The key expressions of one run (docs/design.md, "Wire")."""

    def __init__(self, run: str) -> None:
        self.run = run
        self.root = f"agileflight/{run}"
        self.weights = f"{self.root}/weights"
        self.taken = f"{self.root}/taken"  # taken/1: the rollouts an update takes
        self.rollouts_all = f"{self.root}/rollouts/*"
        self.returns_all = f"{self.root}/returns/*"
        self.tasks_all = f"{self.root}/tasks/**"
        self.tasks_status = f"{self.root}/tasks/status"
        self.learner_all = f"{self.root}/learner/**"
        self.learner_status = f"{self.root}/learner/status"
        self.learner_config = f"{self.root}/learner/config"
        self.learner_checkpoint = f"{self.root}/learner/checkpoint"
        self.alive_all = f"{self.root}/alive/**"
        self.alive_workers = f"{self.root}/alive/worker/*"

    def rollouts(self, worker: str) -> str:
        return f"{self.root}/rollouts/{worker}"

    def returns(self, worker: str) -> str:
        return f"{self.root}/returns/{worker}"

    def assign(self, worker: str) -> str:
        return f"{self.root}/assign/{worker}"

    def tasks_assign(self, worker: str) -> str:
        return f"{self.root}/tasks/assign/{worker}"

    def alive(self, role: str, ident: str) -> str:
        return f"{self.root}/alive/{role}/{ident}"

    @staticmethod
    def last(key) -> str:
        return str(key).rsplit("/", 1)[-1]

    @staticmethod
    def run_of(key) -> str:
        """The run name of a key `agileflight/<run>/...`."""
        parts = str(key).split("/")
        return parts[1] if len(parts) > 1 else ""


def local_router(runs_dir: str | Path = "runs") -> tuple[str, str | None]:
    """(router endpoint, run) of the run `make up` started last here (runs/.current), else
    the default endpoint and no run. A router that listens on 0.0.0.0 is reached locally too."""
    current = Path(runs_dir) / ".current"
    try:
        run = current.read_text().strip()
        import yaml

        cfg = yaml.safe_load((Path(runs_dir) / run / "config.yaml").read_text())
        return str(cfg["cluster"]["router"]), run
    except (OSError, KeyError, TypeError, ValueError):
        return DEFAULT_ROUTER, None


def default_id(role: str) -> str:
    """<role>-<host>-<pid>: unique on a machine, readable in status."""
    host = re.sub(r"[^A-Za-z0-9_.\-]", "-", socket.gethostname())[:40] or "host"
    return f"{role}-{host}-{os.getpid()}"


# ------------------------------------------------------------------------------ session
# The settings of a Zenoh config that name files (TLS certificates and keys, the usrpwd
# dictionary, pubkey auth keys). Zenoh reads them only as a link opens: a missing one then
# reads as "Unable to connect" (a client would wait for the router forever) or as a router
# that cannot listen, without naming the file.
ZENOH_FILE_KEYS = frozenset({
    "root_ca_certificate", "listen_certificate", "listen_private_key", "connect_certificate",
    "connect_private_key", "dictionary_file", "public_key_file", "private_key_file", "known_keys_file",
})


def _file_settings(node, path: str = ""):
    """(key path, value) of every ZENOH_FILE_KEYS setting in a Zenoh config's JSON tree."""
    if isinstance(node, dict):
        for key, value in node.items():
            where = f"{path}/{key}" if path else key
            if key in ZENOH_FILE_KEYS and isinstance(value, str):
                yield where, value
            else:
                yield from _file_settings(value, where)
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _file_settings(value, f"{path}/{i}")


def check_config_files(conf: zenoh.Config, config_file: str) -> None:
    """Raise ConfigError naming the setting and the file when a file the config names is not
    a readable file (relative paths are taken from the working directory, as Zenoh does)."""
    from agileflight.config import ConfigError

    for key, value in _file_settings(json.loads(str(conf))):
        f = Path(value).expanduser()
        if not f.is_file() or not os.access(f, os.R_OK):
            why = "is not a readable file" if f.exists() else "does not exist"
            raise ConfigError(f"{config_file}: {key}: {value} {why}")


def zenoh_config(mode: str, endpoint: str, lease_ms: int = 5000, config_file: str = "") -> zenoh.Config:
    """An explicit Zenoh config: routers listen on `endpoint`, clients connect to it. Files the
    config names must exist (ConfigError otherwise)."""
    from agileflight.config import ConfigError

    if config_file and not Path(config_file).is_file():
        raise ConfigError(f"zenoh config {config_file}: no such file")
    try:
        conf = zenoh.Config.from_file(config_file) if config_file else zenoh.Config()
    except zenoh.ZError as e:  # not json5, or a key Zenoh does not know
        raise ConfigError(f"zenoh config {config_file}: {' '.join(str(e).split(' at /')[0].split())}") from None
    check_config_files(conf, config_file)
    conf.insert_json5("mode", json.dumps(mode))
    if mode == "router":
        conf.insert_json5("listen/endpoints", json.dumps([endpoint]))
    else:
        conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    return conf


def open_session(mode: str, endpoint: str, lease_ms: int = 5000, config_file: str = "",
                 wait_s: float | None = None, stop: "Stop | None" = None) -> zenoh.Session:
    """Open the process's session; a client retries until the router answers (forever when
    wait_s is None, or until `stop`), then raises ConnectionError."""
    # Zenoh's own log (a refused TLS handshake, a wrong password) only with RUST_LOG set
    zenoh.try_init_log_from_env()
    t0 = time.monotonic()
    warned = False
    delay = 0.2
    while True:
        try:  # a ConfigError (a file the config names is missing) is not retried
            return zenoh.open(zenoh_config(mode, endpoint, lease_ms, config_file))
        except zenoh.ZError as e:
            if mode == "router" or (wait_s is not None and time.monotonic() - t0 >= wait_s):
                raise ConnectionError(f"cannot {'listen on' if mode == 'router' else 'reach the router at'} "
                                      f"{endpoint}: {str(e).split(' at ')[0]}") from None
            if stop is not None and stop.is_set():
                raise ConnectionError(f"stopped while waiting for the router at {endpoint}") from None
            if not warned:
                log.info("waiting for the router at %s ...", endpoint)
                warned = True
            time.sleep(delay)
            delay = min(delay * 1.5, 2.0)


class Declared:
    """Everything a process declared on its session, undeclared in reverse order on close."""

    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self._items: list = []

    def add(self, item):
        self._items.append(item)
        return item

    def undeclare(self, item) -> None:
        """Undeclare one of them now (a publisher no longer needed); close() then skips it."""
        self._items.remove(item)
        item.undeclare()

    def close(self) -> None:
        for item in reversed(self._items):
            try:
                item.undeclare()
            except Exception as e:  # noqa: BLE001 - best effort at shutdown
                log.debug("undeclare failed: %s", e)
        self._items.clear()
        try:
            self.session.close()
        except Exception as e:  # noqa: BLE001
            log.debug("session close failed: %s", e)


def query(session: zenoh.Session, selector: str, payload: bytes | None = None, timeout: float = 5.0):
    """All replies to a query: list of (key, bytes, ok)."""
    out = []
    kwargs = {"timeout": timeout, "target": zenoh.QueryTarget.ALL}
    if payload is not None:
        kwargs["payload"] = payload
    for reply in session.get(selector, **kwargs):
        if reply.ok is not None:
            out.append((str(reply.ok.key_expr), reply.ok.payload.to_bytes(), True))
        else:
            out.append(("", reply.err.payload.to_bytes(), False))
    return out


BLOCK = zenoh.CongestionControl.BLOCK


def fetch_config(session: zenoh.Session, run: str, log: logging.Logger):
    """The run's resolved ClusterRunConfig, asked of its learner once; None when no learner answers
    with a valid one (a bad reply is logged and skipped)."""
    from agileflight.cluster import wire

    for _, data, ok in query(session, Keys(run).learner_config, timeout=2.0):
        if ok:
            try:
                return wire.decode_config(data)[1]
            except wire.MessageError as e:
                log.warning("bad config reply: %s", e)
    return None


# ------------------------------------------------------------------------------ process
class Stop(threading.Event):
    """Set by SIGTERM or SIGINT: the service finishes cleanly."""

    def install(self) -> "Stop":
        def handler(signum, frame):
            if self.is_set() and signum == signal.SIGINT:
                raise KeyboardInterrupt
            log.info("signal %s: stopping", signal.Signals(signum).name)
            self.set()
        signal.signal(signal.SIGTERM, handler)
        signal.signal(signal.SIGINT, handler)
        faulthandler.register(signal.SIGUSR1, all_threads=True)  # `kill -USR1 PID`: stacks to the log
        return self


class Inbox:
    """A bounded queue filled by Zenoh callbacks (which only copy bytes) and drained by the
    main thread. Bounded by item count (`maxsize`) and, for items `(key, bytes, ...)`, by the
    bytes held (`max_bytes`); when full the oldest items are dropped and counted. Every put
    sets `wake` (an event that several inboxes may share): the main loop waits on it, clears
    it, drains."""

    def __init__(self, maxsize: int = 0, wake: threading.Event | None = None, max_bytes: int = 0) -> None:
        self.items: collections.deque = collections.deque()
        self.lock = threading.Lock()
        self.maxsize = maxsize
        self.max_bytes = max_bytes
        self.bytes = 0
        self.overflow = 0
        self.wake = wake or threading.Event()

    @staticmethod
    def _size(item) -> int:
        if isinstance(item, (bytes, bytearray)):
            return len(item)
        if isinstance(item, tuple) and len(item) > 1 and isinstance(item[1], (bytes, bytearray)):
            return len(item[1])
        return 0

    def put(self, item) -> None:
        n = self._size(item)
        with self.lock:
            self.items.append(item)
            self.bytes += n
            while len(self.items) > 1 and ((self.maxsize and len(self.items) > self.maxsize)
                                           or (self.max_bytes and self.bytes > self.max_bytes)):
                self.bytes -= self._size(self.items.popleft())
                self.overflow += 1
        self.wake.set()

    def drain(self) -> list:
        with self.lock:
            out = list(self.items)
            self.items.clear()
            self.bytes = 0
        return out


def setup_logging(name: str, level: str = "INFO", log_file: str | None = None) -> logging.Logger:
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_file:
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        handlers = [logging.FileHandler(log_file)]
    logging.basicConfig(level=getattr(logging, level.upper(), logging.INFO), handlers=handlers, force=True,
                        format=f"%(asctime)s {name} %(levelname)s %(message)s", datefmt="%H:%M:%S")
    return logging.getLogger(f"agileflight.{name}")


def passive_openmp() -> None:
    """Idle OpenMP threads sleep instead of spinning (unless OMP_WAIT_POLICY is set). Call it
    before torch is imported. A cluster machine runs several busy processes; with spinning
    threads, torch with 2 threads on 2 cores slowed down 50x here whenever another process
    held a core (a spinning thread waits at every parallel region for one that cannot run)."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


SYNC_SPINCOUNT = "100000"  # a synchronous learner's OpenMP spin before its threads sleep


def learner_openmp(max_policy_lag: int) -> None:
    """The learner's OpenMP wait policy (unless OMP_WAIT_POLICY or GOMP_SPINCOUNT is set);
    call it before torch is imported. Synchronous, its workers wait while it updates, so its
    threads spin briefly between parallel regions, then sleep: with PASSIVE threads its update
    took 1.64x as long (2.29 s against 1.40 s for 102,400 samples on 2 threads, `bench
    cluster num_envs=1024 --workers 2 --lags 0`). Asynchronous, its workers collect on the
    same cores meanwhile: PASSIVE, as every other service."""
    if max_policy_lag == 0 and "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        os.environ["OMP_WAIT_POLICY"] = "ACTIVE"
        os.environ["GOMP_SPINCOUNT"] = SYNC_SPINCOUNT
    passive_openmp()


def peek_max_policy_lag(args) -> int:
    """cluster.max_policy_lag of the run the service arguments name (--config and overrides,
    else runs/<run>/config.yaml), read as YAML without torch; 0 where it cannot be read (the
    real load reports the error)."""
    from agileflight.config import ConfigError, apply_overrides, load_config_data

    config = args.config or saved_config(args)
    try:
        data = apply_overrides(load_config_data(config), list(args.overrides or [])) if config else {}
        return int(((data.get("cluster") or {}).get("max_policy_lag")) or 0)
    except (ConfigError, OSError, TypeError, ValueError, AttributeError):
        return 0


def limit_threads(n: int = 1) -> None:
    """One compute thread (workers): set before torch starts its pools."""
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, str(n))
    import torch

    torch.set_num_threads(n)
    try:
        torch.set_num_interop_threads(n)
    except RuntimeError:
        pass


def add_service_arguments(p, config_help: str, fresh_help: str) -> None:
    """The command-line arguments the learner and the task manager share."""
    p.add_argument("--config", help=config_help)
    p.add_argument("overrides", nargs="*", help="key=value overrides of the config")
    p.add_argument("--run", help="run name (default: the config's)")
    p.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    p.add_argument("--router", help="router endpoint (default: the config's cluster.router)")
    p.add_argument("--zenoh-config", default=None, help="json5 with more Zenoh settings (default: cluster.zenoh_config)")
    p.add_argument("--fresh", action="store_true", help=fresh_help)
    p.add_argument("--log-file", default=None)
    p.add_argument("--log-level", default="INFO")


def saved_config(args) -> Path | None:
    """runs/<run>/config.yaml of the run --run names (it may not exist yet); None without --run."""
    return Path(args.runs_dir) / args.run / "config.yaml" if args.run else None


def config_from_arguments(args, config: str | Path | None = None):
    """The ClusterRunConfig of `config` (default: --config) with the key=value overrides and
    --run; None when there is no config file to read."""
    from agileflight.cluster.run_config import load_cluster_run_config

    config = config or args.config
    if not config:
        return None
    return load_cluster_run_config(config, list(args.overrides or []) + ([f"run={args.run}"] if args.run else []))


def service_main(module: str, description: str, add_arguments, run, argv: list[str] | None = None,
                 prog: str | None = None) -> int:
    """`python -m <module>` (or `prog`, e.g. `agileflight learner`): parse arguments, run, and
    turn a config error into one line and exit status 2."""
    import argparse

    from agileflight.config import ConfigError

    p = argparse.ArgumentParser(prog=prog or f"python -m {module}", description=description)
    add_arguments(p)
    try:
        return run(p.parse_args(argv))
    except ConfigError as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
