"""Write a `DeployedPolicy` as TorchScript or ONNX, and load either back as a numpy callable.

ONNX goes through torch's torch.export-based exporter (the default since torch 2.9; the
TorchScript-based one is deprecated), which needs the `onnx` and `onnxscript` packages:
`pip install agileflight[export]`. The graph has one input `obs` [batch, obs_dim] float32 (40
values for the paper's observation) and one output `action` [batch, 4]; ONNX Runtime itself
rejects any other shape or dtype.
"""
from __future__ import annotations

import contextlib
import logging
import warnings
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from agileflight.export.policy import DeployedPolicy

FORMATS = ("onnx", "torchscript")
INPUT, OUTPUT = "obs", "action"
EXTRA_HINT = "pip install agileflight[export]"

Runner = Callable[[np.ndarray], np.ndarray]


@contextlib.contextmanager
def _quiet_exporter():
    """torch's exporters warn about their own deprecations and about torchvision ops not
    registered; none of it concerns a policy MLP."""
    logger = logging.getLogger("torch.onnx")
    level = logger.level
    logger.setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            yield
        finally:
            logger.setLevel(level)


def export_torchscript(policy: DeployedPolicy, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _quiet_exporter():
        # scripted, not traced: the shape check stays in the program
        torch.jit.script(policy).save(str(path))
    return path


def export_onnx(policy: DeployedPolicy, path: str | Path) -> Path:
    for module in ("onnx", "onnxscript"):
        try:
            __import__(module)
        except ImportError:
            raise RuntimeError(f"ONNX export needs the {module!r} package: {EXTRA_HINT}") from None
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    example = torch.zeros(1, policy.obs_dim)
    with _quiet_exporter():
        program = torch.onnx.export(
            policy, (example,), dynamo=True, input_names=[INPUT], output_names=[OUTPUT],
            dynamic_shapes={"obs": {0: torch.export.Dim("batch", min=1)}}, optimize=True, verbose=False,
        )
        program.save(str(path), external_data=False)  # one self-contained file for the flight computer
    return path


def export(policy: DeployedPolicy, fmt: str, path: str | Path) -> Path:
    if fmt == "onnx":
        return export_onnx(policy, path)
    if fmt == "torchscript":
        return export_torchscript(policy, path)
    raise ValueError(f"unknown export format {fmt!r} (known: {', '.join(FORMATS)})")


def load_torchscript(path: str | Path) -> Runner:
    with _quiet_exporter():  # torch.jit.load's deprecation notice, on every load
        module = torch.jit.load(str(path), map_location="cpu").eval()

    def run(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return module(torch.from_numpy(obs)).numpy()

    return run


def load_onnx(path: str | Path, threads: int = 1) -> Runner:
    try:
        import onnxruntime as ort
    except ImportError:
        raise RuntimeError(f"running an ONNX policy needs the 'onnxruntime' package: {EXTRA_HINT}") from None
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = threads
    session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])

    def run(obs: np.ndarray) -> np.ndarray:
        return session.run([OUTPUT], {INPUT: obs})[0]

    return run


def eager_runner(policy: DeployedPolicy) -> Runner:
    def run(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return policy(torch.from_numpy(obs)).numpy()

    return run
