"""`agileflight export --checkpoint CKPT --format onnx|torchscript --out FILE`: a policy for onboard inference."""
from __future__ import annotations


def _export(args) -> int:
    from agileflight.config import ConfigError
    from agileflight.export.bundle import export_checkpoint

    try:
        model, layout = export_checkpoint(args.checkpoint, args.format, args.out)
    except ValueError as e:  # a checkpoint this format cannot carry (a CNN or LSTM actor): one line, exit 2
        raise ConfigError(f"{args.checkpoint}: {e}") from None
    import json

    inputs = json.loads(layout.read_text())["input"]["shape"][1]
    print(f"wrote {model} (obs [batch, {inputs}] float32 -> action [batch, 4] in [-1, 1]) and its layout {layout}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "export", help="export a checkpoint's deterministic policy to ONNX or TorchScript",
        description="One model from the raw state observation (40 values; 16 + 12 per gate with env.gates_observed) to the action in [-1, 1]^4: observation "
        "normalization, the actor's mean and the clamp folded in. The observation and action layout goes "
        "beside it, to FILE with a .json suffix.")
    p.add_argument("--checkpoint", required=True, help="a checkpoint file (.pt) from train or pull")
    p.add_argument("--format", required=True, choices=("onnx", "torchscript"),
                   help="onnx (needs `pip install agileflight[export]`) or torchscript")
    p.add_argument("--out", required=True, metavar="FILE", help="the model file to write, e.g. policy.onnx")
    p.set_defaults(func=_export)
