"""`agileflight bench train` times `Trainer.train()` itself: one record per iteration of the
real loop, the first dropped as warm-up."""
import argparse

from agileflight.bench import train as bench_train
from agileflight.training import trainer as trainer_mod


def test_bench_train_times_the_trainers_own_loop(monkeypatch):
    calls = []
    real = trainer_mod.Trainer.train

    def counted(self):
        calls.append(self.cfg.total_env_steps)
        return real(self)

    monkeypatch.setattr(trainer_mod.Trainer, "train", counted)
    args = argparse.Namespace(config="configs/experiments/generalist_state.yaml", iterations=3, json=True,
                              overrides=["num_envs=32", "rollout_steps=10", "ppo.minibatch=80", "threads=1",
                                         "validation.every=0", "env.sim.compile=false"])
    (r,) = bench_train.run(args)
    assert calls == [32 * 10 * 4]  # the real loop ran once, for the warm-up and the 3 timed iterations
    assert r["iterations"] == 3 and r["num_envs"] == 32 and r["threads"] == 1
    assert 0 < r["env_steps_per_s_min"] <= r["env_steps_per_s"] <= r["env_steps_per_s_max"]
    assert r["env_steps_per_s_overall"] > 0
    assert 0 < r["collect_frac"] < 1
    assert abs(r["sim_frac_of_collect"] + r["inference_frac_of_collect"] - 1) < 1e-9
