"""Export a trained policy for onboard inference: one module from raw observation to action.

`policy.py` folds normalization, the actor's mean and the env's clamp into one module;
`formats.py` writes it as TorchScript or ONNX and loads it back; `layout.py` describes the
inputs (40 for the paper's observation) and 4 outputs for whoever feeds it.
"""
