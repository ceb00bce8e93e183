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
