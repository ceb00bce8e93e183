"""Racetracks: the Track type and its files, the spline and uniform generators, checks,
the human-designed library, the test set and batching for the simulator.

Modules (imported on use, so that `import agileflight.tracks` stays cheap):
  track     the Track dataclass               io        YAML files, UZH import
  spline    the paper's informed generator    uniform   the ablation's uniform baseline
  generate  seeded generators, seed streams   validate  named checks (CheckResult)
  library   configs/tracks/, track specs      testset   the 40-track evaluation set
  batch     padded Gates tensors for sim      plot      top/side-view pictures
"""
from agileflight.tracks.track import Track

__all__ = ["Track"]
