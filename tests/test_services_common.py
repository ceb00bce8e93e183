"""services/common.py without a network: what a process declared is undeclared once, in reverse order."""
from __future__ import annotations

from services.common import Declared


class _Thing:
    def __init__(self, name: str, log: list) -> None:
        self.name, self.log = name, log

    def undeclare(self) -> None:
        self.log.append(self.name)


class _Session:
    def __init__(self, log: list) -> None:
        self.log = log

    def close(self) -> None:
        self.log.append("session")


def test_declared_undeclares_one_at_once_and_the_rest_at_close():
    log: list = []
    declared = Declared(_Session(log))
    a, pub, b = (declared.add(_Thing(n, log)) for n in ("a", "pub", "b"))
    assert pub.name == "pub"  # add returns what it was given
    declared.undeclare(pub)  # e.g. the assign publisher of a worker that left
    assert log == ["pub"]
    declared.close()
    assert log == ["pub", "b", "a", "session"]  # pub is not undeclared twice


def test_the_learner_spins_briefly_when_synchronous_and_sleeps_when_not(monkeypatch):
    from services import common

    for var in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT"):
        monkeypatch.delenv(var, raising=False)
    common.learner_openmp(0)
    assert common.os.environ["OMP_WAIT_POLICY"] == "ACTIVE" and common.os.environ["GOMP_SPINCOUNT"] == common.SYNC_SPINCOUNT
    for var in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT"):
        monkeypatch.delenv(var)
    common.learner_openmp(1)
    assert common.os.environ["OMP_WAIT_POLICY"] == "PASSIVE" and "GOMP_SPINCOUNT" not in common.os.environ
    monkeypatch.setenv("OMP_WAIT_POLICY", "PASSIVE")  # the user's choice stands
    common.learner_openmp(0)
    assert common.os.environ["OMP_WAIT_POLICY"] == "PASSIVE" and "GOMP_SPINCOUNT" not in common.os.environ


def test_the_policy_lag_is_read_from_the_yaml_without_torch(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    cfg = tmp_path / "run.yaml"
    cfg.write_text("extends: base.yaml\nrun: r\n")
    (tmp_path / "base.yaml").write_text("cluster: {max_policy_lag: 2}\n")
    (tmp_path / "runs" / "saved").mkdir(parents=True)
    (tmp_path / "runs" / "saved" / "config.yaml").write_text("cluster: {max_policy_lag: 1}\n")

    root = Path(__file__).resolve().parent.parent
    code = ("import sys; from services.common import peek_max_policy_lag as p; import argparse as a\n"
            f"n = lambda c, o=(), r=None: a.Namespace(config=c, overrides=list(o), run=r, runs_dir={str(tmp_path / 'runs')!r})\n"
            f"print(p(n({str(cfg)!r})), p(n({str(cfg)!r}, ['cluster.max_policy_lag=0'])), p(n(None, r='saved')),"
            f" p(n(None, r='missing')), p(n({str(tmp_path / 'nope.yaml')!r})), 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["2", "0", "1", "0", "0", "False"], out.stderr
