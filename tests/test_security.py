"""Security, tested: the configs of deploy/ with real processes on 127.0.0.1 and free ports.

- TLS with client certificates (mTLS): a learner, a task manager and a worker train through a
  TLS router; a client with no certificate and a worker with a certificate of another CA are
  refused, and the learner and the task manager never hear of them.
- User-password: a wrong password and no user are refused, the right one gets in.
- The ACL router (router-acl.json5), one user per role: an asynchronous run trains through it
  (the learner's `taken` reaches the worker); a `worker` user cannot put weights, tracks or
  `taken`, a `status` user cannot put anything nor ask the task manager for slots, and no
  service acts on what was refused, while what a worker may put arrives.
- A config naming a missing certificate or credentials file stops a service at start (exit
  2, one line naming the file).

The certificates are made here with the openssl commands deploy/README.md gives. The deploy
files are used as shipped, with only the paths, the host and the passwords replaced.
"""
from __future__ import annotations

import json
import re
import secrets
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from procs import ROOT, Procs, child_env, cli, free_port

CONFIG = ROOT / "tests" / "configs" / "cluster_tiny.yaml"
RUN = "cluster_tiny"
DEPLOY = ROOT / "deploy"
ROLES = ("learner", "task-manager", "worker", "status")
LOGIN_LOG = "warn,zenoh_transport::unicast::establishment::accept=debug"   # RUST_LOG of the usrpwd router

pytestmark = pytest.mark.slow


# ------------------------------------------------------------------------------ certificates
def openssl(cwd: Path, *args: str) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def make_ca(d: Path, name: str) -> None:
    openssl(d, "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "365",
            "-subj", f"/CN=agileflight-{name}", "-keyout", f"{name}-key.pem", "-out", f"{name}.pem")


def make_cert(d: Path, name: str, ca: str, ext: str) -> None:
    """A key and a certificate signed by `ca`. The extensions are needed: without an extfile
    openssl signs an X.509 v1 certificate, and rustls (Zenoh's TLS) takes only v3 ones with a
    subjectAltName for the host."""
    (d / f"{name}.ext").write_text(ext)
    openssl(d, "req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
            "-subj", f"/CN={name}", "-keyout", f"{name}-key.pem", "-out", f"{name}.csr")
    openssl(d, "x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}-key.pem", "-CAcreateserial",
            "-days", "365", "-extfile", f"{name}.ext", "-out", f"{name}.pem")


@pytest.fixture(scope="module")
def pki(tmp_path_factory) -> Path:
    """ca.pem; router.pem for 127.0.0.1 and localhost; client.pem by ca; foreign.pem by another CA."""
    if shutil.which("openssl") is None:
        pytest.skip("the openssl command is needed to make the test certificates")
    d = tmp_path_factory.mktemp("tls")
    make_ca(d, "ca")
    make_ca(d, "foreign-ca")
    make_cert(d, "router", "ca", "subjectAltName=DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth\n")
    make_cert(d, "client", "ca", "extendedKeyUsage=clientAuth\n")
    make_cert(d, "foreign", "foreign-ca", "extendedKeyUsage=clientAuth\n")
    return d


# ------------------------------------------------------------------------------ configs
def deploy_config(name: str, out: Path, replace: dict[str, str]) -> str:
    """deploy/<name> with `replace` applied, written to `out`. Every text replaced must be
    there: a changed deploy file fails here rather than silently testing something else."""
    text = (DEPLOY / name).read_text()
    for old, new in replace.items():
        assert old in text, f"deploy/{name} no longer contains {old!r}"
        text = text.replace(old, new)
    out.write_text(text)
    return str(out)


def credentials(d: Path) -> tuple[Path, dict[str, str]]:
    """credentials.txt (credentials.txt.example's users, fresh passwords) and the passwords."""
    users = [line.split(":")[0] for line in (DEPLOY / "credentials.txt.example").read_text().split()]
    assert sorted(users) == sorted(ROLES)
    passwords = {u: secrets.token_hex(8) for u in users}
    f = d / "credentials.txt"
    f.write_text("".join(f"{u}:{p}\n" for u, p in passwords.items()))
    return f, passwords


def usrpwd_router(d: Path, name: str, creds: Path) -> str:
    return deploy_config(name, d / name, {"/etc/agileflight/credentials.txt": str(creds),
                                          "CHANGE-ME-router": secrets.token_hex(8)})


def usrpwd_client(d: Path, user: str, password: str) -> str:
    return deploy_config("client-usrpwd.json5", d / f"client-{user}.json5", {
        'user: "worker", password: "CHANGE-ME-worker"': f'user: "{user}", password: "{password}"',
        "ROUTER_HOST": "127.0.0.1"})


# ------------------------------------------------------------------------------ observing
def status(endpoint: str, zenoh_config: str) -> dict | None:
    r = cli("status", "--json", "--router", endpoint, "--run", RUN, "--timeout", "3", "--zenoh-config", zenoh_config)
    return json.loads(r.stdout) if r.returncode == 0 else None


def wait_status(procs: Procs, endpoint: str, zenoh_config: str, what: str, pred, timeout: float = 90.0) -> dict:
    def fn():
        s = status(endpoint, zenoh_config)
        return s if s is not None and s["learner"] and s["task_manager"] and pred(s) else None
    return procs.wait(what, fn, timeout, every=0.5)


def start_cluster(procs: Procs, endpoint: str, router_cfg: str, client_cfg: dict[str, str], worker_envs: int,
                  *overrides: str) -> None:
    """Router, learner, task manager and one worker `w0`, each with its own Zenoh config.
    RUST_LOG=warn: the router logs the handshakes and logins it refuses."""
    procs.start("router", "services.router", "--listen", endpoint, "--zenoh-config", router_cfg, RUST_LOG="warn")
    common = ["--config", str(CONFIG), "--router", endpoint, "--runs-dir", str(procs.logs.parent / "runs")]
    procs.start("learner", "services.learner", *common, "--zenoh-config", client_cfg["learner"], *overrides)
    procs.start("task-manager", "services.task_manager", *common, "--zenoh-config", client_cfg["task-manager"],
                *overrides)
    procs.start("w0", "services.worker", "--router", endpoint, "--id", "w0", "--lease-ms", "1000",
                "--envs", str(worker_envs), "--zenoh-config", client_cfg["worker"])


@pytest.fixture
def procs(tmp_path):
    p = Procs(tmp_path / "logs")
    try:
        yield p
    finally:
        p.close()


# ------------------------------------------------------------------------------ mTLS
def test_mtls_trains_and_refuses_clients_without_a_certificate_of_the_ca(pki, procs, tmp_path):
    endpoint = f"tls/127.0.0.1:{free_port()}"
    tls = {"/etc/agileflight/tls/": f"{pki}/"}
    router_cfg = deploy_config("router-tls.json5", tmp_path / "router.json5", tls)
    client_cfg = deploy_config("client-tls.json5", tmp_path / "client.json5", {**tls, "ROUTER_HOST": "127.0.0.1"})
    # another CA's certificate, still trusting our router: only its own certificate is wrong
    foreign_cfg = deploy_config("client-tls.json5", tmp_path / "foreign.json5", {
        **tls, "ROUTER_HOST": "127.0.0.1", f"{pki}/client": f"{pki}/foreign"})
    no_cert = re.sub(r"\n\s*connect_(certificate|private_key):[^\n]*", "", Path(client_cfg).read_text())
    no_cert_cfg = tmp_path / "no-cert.json5"
    no_cert_cfg.write_text(no_cert.replace("enable_mtls: true", "enable_mtls: false"))
    assert "connect_certificate" not in no_cert_cfg.read_text()

    start_cluster(procs, endpoint, router_cfg, dict.fromkeys(ROLES, client_cfg), 4)
    # started with the others: it has tried all along by the time the cluster has trained
    procs.start("intruder", "services.worker", "--router", endpoint, "--id", "intruder", "--zenoh-config", foreign_cfg)
    s = wait_status(procs, endpoint, client_cfg, "updates over mTLS",
                    lambda s: s["learner"]["version"] >= 2 and s["learner"]["workers"].get("w0", {}).get("accepted"))
    L, T = s["learner"], s["task_manager"]
    assert L["env_steps"] >= 2 * 20 * 4  # two updates of w0's 4 slots x 20 steps
    assert set(L["workers"]) == {"w0"} and set(T["workers"]) == {"w0"}
    assert "intruder" not in s["alive"].get("worker", [])

    # the foreign worker never got a session: still waiting, nothing asked or sent
    assert procs.alive("intruder")
    log = procs.log("intruder")
    assert "waiting for the router" in log and "waiting for weights" not in log and "assigned" not in log
    # a client without a certificate cannot even open a session
    r = cli("status", "--json", "--router", endpoint, "--run", RUN, "--timeout", "3",
            "--zenoh-config", str(no_cert_cfg))
    assert r.returncode == 1 and "cannot reach the router" in r.stderr and not r.stdout, r.stderr
    router_log = procs.log("router")
    assert "peer sent no certificates" in router_log, router_log[-2000:]
    assert "UnknownIssuer" in router_log, router_log[-2000:]


# ------------------------------------------------------------------------------ user-password
def test_usrpwd_refuses_a_wrong_password_and_no_user(procs, tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    creds, passwords = credentials(tmp_path)
    # a refused login is logged at debug level only, by the handshake's accepting side
    procs.start("router", "services.router", "--listen", endpoint, "--zenoh-config",
                usrpwd_router(tmp_path, "router-usrpwd.json5", creds), RUST_LOG=LOGIN_LOG)

    def ask(zenoh_config: str) -> subprocess.CompletedProcess:
        return cli("status", "--json", "--router", endpoint, "--timeout", "3", "--zenoh-config", zenoh_config)
    # the right password reaches the router, which serves no run: "no run answered"
    r = procs.wait("the router", lambda: (r := ask(usrpwd_client(tmp_path, "status", passwords["status"])))
                   and "no agileflight run answered" in r.stderr and r, timeout=60)
    assert r.returncode == 1
    wrong = ask(usrpwd_client(tmp_path, "status", passwords["status"] + "x"))
    assert wrong.returncode == 1 and "cannot reach the router" in wrong.stderr, wrong.stderr
    nobody = ask(deploy_config("client.json5", tmp_path / "client-nobody.json5", {"ROUTER_HOST": "127.0.0.1"}))
    assert nobody.returncode == 1 and "cannot reach the router" in nobody.stderr, nobody.stderr
    assert "Invalid password" in procs.log("router"), procs.log("router")[-2000:]


# ------------------------------------------------------------------------------ ACL
def forged_rollout(worker: str, version: int, learner_life: str) -> bytes:
    """A rollout/1 the learner would accept (the run's shapes, its learner life and version)."""
    import torch

    from agileflight.cluster import wire as M
    from agileflight.rl.ppo import Rollout

    T, N, D, A = 20, 2, 40, 4
    z = torch.zeros(T, N, dtype=torch.bool)
    r = Rollout(torch.zeros(T, N, D), torch.zeros(T, N, A), torch.zeros(T, N), torch.zeros(T, N), z, z.clone(),
                torch.zeros(N, D), torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long),
                torch.zeros(0, D), version)
    return M.encode_rollout(r, worker, 0, learner_life, [0, 1], [0, 0])


def put_as(endpoint: str, zenoh_config: str, puts: list[tuple[str, bytes]]) -> None:
    """One session as the config's user puts `puts`, then asks the learner's status: the answer
    comes after the puts have left (one link, in order), so a put refused is a put sent."""
    from services.common import BLOCK, Keys, open_session, query

    s = open_session("client", endpoint, config_file=zenoh_config, wait_s=30)
    try:
        for key, data in puts:
            s.put(key, data, congestion_control=BLOCK)
        assert any(ok for _, _, ok in query(s, Keys(RUN).learner_status, timeout=10)), "no status answer"
    finally:
        s.close()


def ask_slots_as(endpoint: str, zenoh_config: str, worker: str) -> list:
    """A worker's hello query to the task manager, as the config's user: the replies."""
    from agileflight.cluster import wire as M
    from services.common import Keys, open_session, query

    s = open_session("client", endpoint, config_file=zenoh_config, wait_s=30)
    try:
        return query(s, Keys(RUN).tasks_assign(worker), payload=M.encode_hello(worker, 2), timeout=5)
    finally:
        s.close()


def test_acl_lets_each_role_put_only_its_own_keys(procs, tmp_path):
    from services.common import Keys

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    creds, passwords = credentials(tmp_path)
    cfg = {u: usrpwd_client(tmp_path, u, p) for u, p in passwords.items()}
    # asynchronous, one worker holding all 8 slots: a rollout fills a batch, the learner puts
    # `taken` as its update starts, and the worker collects meanwhile with the weights it has
    router_cfg = usrpwd_router(tmp_path, "router-acl.json5", creds)
    start_cluster(procs, endpoint, router_cfg, cfg, 8, "cluster.max_policy_lag=1")
    # lag-1 samples exist only if `taken` passed the ACL (else every rollout waits for new weights)
    s = wait_status(procs, endpoint, cfg["status"], "lag-1 samples through the ACL router",
                    lambda s: s["learner"]["lag_histogram"].get("1") and s["learner"]["version"] >= 2)
    L0, T0 = s["learner"], s["task_manager"]
    assert set(L0["workers"]) == {"w0"} and T0["num_slots"] == 8

    k = Keys(RUN)
    garbage0 = T0.get("invalid", {}).get("garbage", 0)
    dropped0 = next(w["dropped"] for w in s["workers"] if w["id"] == "w0")
    # the status user: a valid rollout, returns, weights, tracks, taken: all refused
    life = L0["learner_life"]
    put_as(endpoint, cfg["status"], [(k.rollouts("by-status"), forged_rollout("by-status", L0["version"], life)),
                                     (k.returns("by-status"), b"garbage returns"),
                                     (k.weights, b"garbage weights"), (k.assign("w0"), b"garbage tracks"),
                                     (k.taken, b"garbage taken")])
    # nor may it ask the task manager for slots (only workers may)
    assert ask_slots_as(endpoint, cfg["status"], "by-status") == []
    # the worker user: weights, tracks and taken refused; a rollout and returns (its own keys) arrive
    put_as(endpoint, cfg["worker"], [(k.weights, b"garbage weights"), (k.assign("w0"), b"garbage tracks"),
                                     (k.taken, b"garbage taken"),
                                     (k.rollouts("by-worker"), forged_rollout("by-worker", L0["version"], life)),
                                     (k.returns("by-worker"), b"garbage returns")])
    # the learner user may put `taken`: w0 counts this garbage one, as it would count any that got through
    put_as(endpoint, cfg["learner"], [(k.taken, b"garbage taken")])

    def arrived(s):
        L, T = s["learner"], s["task_manager"]
        w0 = next((w for w in s["workers"] if w["id"] == "w0"), {})
        return ("by-worker" in L["workers"] and T.get("invalid", {}).get("garbage", 0) > garbage0
                and w0.get("dropped", 0) > dropped0
                and L["workers"]["w0"]["rollouts"] >= L0["workers"]["w0"]["rollouts"] + 2)
    s = wait_status(procs, endpoint, cfg["status"], "what the worker and learner users may put", arrived)
    L, T = s["learner"], s["task_manager"]
    assert "by-status" not in L["workers"]                            # no rollout of the status user
    assert L.get("invalid", {}) == L0.get("invalid", {})
    assert T.get("invalid", {}).get("garbage", 0) == garbage0 + 1     # the worker user's returns, not the status user's
    assert set(T["workers"]) == {"w0"} and T["num_slots"] == 8        # no slots for the status user's hello
    w0 = next(w for w in s["workers"] if w["id"] == "w0")
    assert w0["dropped"] == dropped0 + 1                              # the learner user's taken: no weights, tracks
    # or taken of the worker or status users reached w0, which goes on with the learner's weights
    assert L["version"] > L0["version"] and L["workers"]["w0"]["accepted"] > L0["workers"]["w0"]["accepted"]
    assert all(procs.alive(n) for n in ("router", "learner", "task-manager", "w0"))


# ------------------------------------------------------------------------------ missing files
def test_a_config_naming_a_missing_file_fails_at_start(pki, tmp_path):
    creds, passwords = credentials(tmp_path)
    missing_key = tmp_path / "gone" / "client-key.pem"
    tls_cfg = deploy_config("client-tls.json5", tmp_path / "tls.json5", {
        "/etc/agileflight/tls/client-key.pem": str(missing_key), "/etc/agileflight/tls/": f"{pki}/",
        "ROUTER_HOST": "127.0.0.1"})
    missing_dict = tmp_path / "gone" / "credentials.txt"
    # dictionary_file is a router setting; a learner given that file checks it the same way
    pwd_cfg = usrpwd_router(tmp_path, "router-usrpwd.json5", missing_dict)
    endpoint = f"tcp/127.0.0.1:{free_port()}"

    def start(module: str, zenoh_config: str) -> subprocess.Popen:
        # the log to a file: stderr is then what the user sees of the error
        return subprocess.Popen([sys.executable, "-m", module, "--config", str(CONFIG), "--router", endpoint,
                                 "--runs-dir", str(tmp_path / "runs"), "--zenoh-config", zenoh_config,
                                 "--log-file", str(tmp_path / f"{module}.log")], cwd=ROOT,
                                env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # both at once (a learner and a task manager): no router runs, so only the check can stop them
    started = [(start("services.task_manager", tls_cfg), "connect_private_key", missing_key),
               (start("services.learner", pwd_cfg), "dictionary_file", missing_dict)]
    try:
        for p, key, missing in started:
            out, err = p.communicate(timeout=90)
            lines = err.strip().splitlines()
            assert p.returncode == 2, err
            assert len(lines) == 1 and lines[0].startswith("error: "), err
            assert key in lines[0] and str(missing) in lines[0] and "does not exist" in lines[0], err
    finally:
        for p, _, _ in started:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
