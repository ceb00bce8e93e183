"""The vision agent: the CNN actor and its asymmetric critic, the env's images, PPO from pixels,
a DAgger iteration, and a vision checkpoint flown by `agileflight eval`."""
import json

import pytest
import torch

from agileflight.cli import main
from agileflight.config import ConfigError, to_dict
from agileflight.envs.observation import PROPRIO_DIM
from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.eval.evaluate import evaluate, load_policy, make_ppo
from agileflight.render.gates import GateRenderer
from agileflight.rl.checkpoint import load_checkpoint
from agileflight.rl.networks import NetworkConfig
from agileflight.rl.ppo import PPOConfig
from agileflight.rl.vision import Keypoints, VisionActor
from agileflight.tracks.library import resolve_tracks
from agileflight.training.config import DAggerConfig, DistillConfig, TasksConfig, TrainConfig, ValidationConfig
from agileflight.training.dagger import GateProbe, Replay, Samples, fly_mixture, imitation_loss, regress
from agileflight.training.distill import Distiller
from agileflight.training.rollout import EpisodeStats, collect
from agileflight.training.trainer import Trainer

VISION_PPO = PPOConfig(epochs=1, minibatch=32, network=NetworkConfig(actor="cnn", actor_hidden=[32], critic_hidden=[32]))


def vision_env(n=4, seed=0, **kw):
    return RacingEnv(EnvConfig(observation="vision", **kw), resolve_tracks(["splits"]) * n, seed=seed)


def test_cnn_actor_sees_image_and_twelve_values_and_the_critic_the_state():
    torch.manual_seed(0)
    ppo = make_ppo(VISION_PPO, EnvConfig(observation="vision"))
    assert isinstance(ppo.actor, VisionActor) and ppo.vision
    assert ppo.actor.state_dim == PROPRIO_DIM == 12
    conv = [m for m in ppo.actor.encoder if isinstance(m, torch.nn.Conv2d)]
    assert [c.out_channels for c in conv] == [16, 32, 32]
    assert ppo.actor.embed(torch.zeros(3, 84, 84, dtype=torch.uint8)).shape == (3, 128)
    assert ppo.critic.net[0].in_features == 40
    obs = torch.randn(5, 40)
    img = torch.randint(0, 256, (5, 84, 84), dtype=torch.uint8)
    mean, log_std = ppo.actor(obs, img)
    assert mean.shape == log_std.shape == (5, 4)
    later = obs.clone()
    later[:, 12:] += 5.0  # gate vectors and the previous action: the critic's, not the actor's
    assert torch.equal(ppo.actor(later, img)[0], mean)
    assert not torch.allclose(ppo.critic(later), ppo.critic(obs))
    first = obs.clone()
    first[:, 6:9] += 1.0  # the velocity is the actor's
    assert not torch.allclose(ppo.actor(first, img)[0], mean)
    assert not torch.allclose(ppo.actor(obs, 255 - img)[0], mean)
    with pytest.raises(TypeError, match="images"):
        ppo.act(obs)
    with pytest.raises(ValueError, match="84"):
        ppo.actor.embed(torch.zeros(2, 64, 64, dtype=torch.uint8))


def test_with_cnn_previous_action_the_actor_also_sees_the_four_action_values():
    torch.manual_seed(0)
    net = NetworkConfig(actor="cnn", actor_hidden=[32], critic_hidden=[32], cnn_previous_action=True)
    ppo = make_ppo(PPOConfig(network=net), EnvConfig(observation="vision"))
    assert ppo.actor.state_dim == 16
    obs = torch.randn(5, 40)
    img = torch.randint(0, 256, (5, 84, 84), dtype=torch.uint8)
    mean = ppo.actor(obs, img)[0]
    action = obs.clone()
    action[:, 12:16] += 1.0  # the previous action
    assert not torch.allclose(ppo.actor(action, img)[0], mean)
    gates = obs.clone()
    gates[:, 16:] += 5.0  # the gate vectors stay the critic's
    assert torch.equal(ppo.actor(gates, img)[0], mean)


def test_keypoints_find_where_a_channel_peaks_and_feed_the_embedding():
    kp = Keypoints(7, 7)
    x = torch.zeros(2, 3, 7, 7)
    x[0, 0, 1, 5] = 30.0  # one sharp peak: row 1, column 5 -> x = 2*5/6 - 1, y = 2*1/6 - 1
    x[1, 2, 3, 3] = 30.0  # the centre
    out = kp(x)
    flat, xs, ys, mean = out[:, :147], out[:, 147:150], out[:, 150:153], out[:, 153:]
    assert out.shape == (2, 3 * 49 + 9) and torch.equal(flat, x.flatten(1))
    assert xs[0, 0].item() == pytest.approx(2 * 5 / 6 - 1, abs=1e-4) and ys[0, 0].item() == pytest.approx(2 / 6 - 1, abs=1e-4)
    assert xs[1, 2].item() == pytest.approx(0.0, abs=1e-4) and ys[1, 2].item() == pytest.approx(0.0, abs=1e-4)
    assert xs[0, 1].item() == pytest.approx(0.0, abs=1e-6)  # a flat channel: the mean of the grid
    assert mean[0, 0].item() == pytest.approx(30.0 / 49)
    torch.manual_seed(0)
    cfg = NetworkConfig(actor="cnn", cnn_keypoints=True)
    enc = make_ppo(PPOConfig(network=cfg), EnvConfig(observation="vision")).actor.encoder
    assert isinstance(enc[-3], Keypoints) and enc[-2].in_features == 32 * 49 + 3 * 32
    img = torch.zeros(1, 1, 84, 84)
    img[..., 10:20, 60:70] = 1.0
    assert enc(img).shape == (1, 128)
    assert not torch.allclose(enc(img), enc(img.roll(30, -1)))


def test_the_env_renders_the_image_of_the_returned_observation_and_keeps_the_state_path():
    state, vision = RacingEnv(EnvConfig(), resolve_tracks(["splits"]) * 3, seed=2), vision_env(3, seed=2)
    assert state.image is None and state.renderer is None
    obs_s, obs_v = state.reset(), vision.reset()
    assert torch.equal(obs_s, obs_v)
    renderer = GateRenderer(vision.cfg.image)
    for _ in range(40):  # long enough for crashes and resets
        a = torch.rand(3, 4) * 2 - 1
        obs_s, r_s, term_s, *_ = state.step(a)
        obs_v, r_v, term_v, *_ = vision.step(a)
        assert torch.equal(obs_s, obs_v) and torch.equal(r_s, r_v)
        s = vision.sim.state
        assert vision.image.dtype == torch.uint8 and vision.image.shape == (3, 84, 84)
        assert torch.equal(vision.image, renderer.render(s.pos, s.quat, vision.gates, vision.next_gate))
    vision.reset(training=False)
    assert int(vision.image.gt(0).sum()) > 0  # from the start the first gate is in view


def test_a_cnn_actor_without_the_vision_observation_is_a_config_error():
    with pytest.raises(ConfigError, match="observation"):
        TrainConfig(ppo=VISION_PPO)
    with pytest.raises(ConfigError, match="observation"):
        TrainConfig(env=EnvConfig(observation="vision"))


def test_ppo_update_on_a_tiny_vision_rollout_trains_the_encoder():
    torch.manual_seed(0)
    env = vision_env(4)
    ppo = make_ppo(VISION_PPO, env.cfg)
    obs = env.reset()
    roll, obs, _ = collect(env, ppo, obs, 8, EpisodeStats())
    assert roll.images.shape == (8, 4, 84, 84) and roll.images.dtype == torch.uint8
    assert roll.images.gt(0).any()
    before = [p.detach().clone() for p in ppo.actor.encoder.parameters()]
    critic_before = [p.detach().clone() for p in ppo.critic.parameters()]
    out = ppo.update(roll)
    assert out["version"] == 1 and all(v == v for v in out.values())
    assert any(not torch.equal(a, b) for a, b in zip(before, ppo.actor.encoder.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(critic_before, ppo.critic.parameters()))


def test_the_replay_keeps_the_newest_samples_only():
    rep = Replay(5)
    batch = lambda lo, n: Samples(torch.full((n, 2, 2), lo, dtype=torch.uint8), torch.arange(lo, lo + n).float()[:, None],  # noqa: E731
                                  torch.zeros(n, 4), torch.arange(lo, lo + n).float()[:, None] + 0.5)
    rep.add(batch(0, 3))
    rep.add(batch(3, 3))
    assert len(rep) == 5
    assert sorted(rep.gather(torch.arange(5)).obs[:, 0].tolist()) == [1, 2, 3, 4, 5]
    rep.add(batch(10, 7))
    assert sorted(rep.gather(torch.arange(5)).obs[:, 0].tolist()) == [12, 13, 14, 15, 16]
    kept = rep.gather(torch.arange(5))  # every field of a sample stays with it
    assert torch.equal(kept.teacher_obs[:, 0], kept.obs[:, 0] + 0.5) and torch.equal(kept.images[:, 0, 0].float(), kept.obs[:, 0] * 0 + 10)


def teacher_ppo():
    torch.manual_seed(1)
    teacher = make_ppo(PPOConfig(network=NetworkConfig(actor_hidden=[32], critic_hidden=[32])), EnvConfig())
    with torch.no_grad():  # a teacher whose actions differ from state to state
        teacher.actor.net[-1].weight.mul_(50.0)
    return teacher


def test_a_dagger_iteration_lowers_the_imitation_loss_on_its_data():
    torch.manual_seed(0)
    env = vision_env(4)
    teacher = teacher_ppo()
    student = make_ppo(VISION_PPO, env.cfg)
    student.norm.load_state_dict(teacher.norm.state_dict())
    gen = torch.Generator().manual_seed(0)
    obs = env.reset()
    data, obs, rewards, share = fly_mixture(env, student, teacher, obs, 10, beta=1.0, gen=gen, stats=EpisodeStats())
    assert share == 0.0 and len(data) == 40 and rewards.shape == (10, 4)
    # the labels are the teacher's deterministic actions on the states flown, clamped
    assert torch.allclose(data.labels, teacher.act(data.obs, deterministic=True)[0].clamp(-1, 1))
    assert data.labels.std(0).min() > 0.02
    replay = Replay(400)
    replay.add(data)
    start = {k: v.clone() for k, v in student.actor.state_dict().items()}
    before = imitation_loss(student, data)
    regress(student, replay, DAggerConfig(gradient_steps=60, minibatch=40, lr=1e-3), gen)
    after = imitation_loss(student, data)
    assert after < 0.5 * before
    # in bfloat16 the same regression learns as well, its weights kept in float32
    student.actor.load_state_dict(start)
    regress(student, replay, DAggerConfig(gradient_steps=60, minibatch=40, lr=1e-3, bf16=True), gen)
    assert all(p.dtype == torch.float32 for p in student.actor.parameters())
    assert imitation_loss(student, data) < 0.5 * before
    _, _, _, share = fly_mixture(env, student, teacher, obs, 5, beta=0.0, gen=gen, stats=EpisodeStats())
    assert share == 1.0


def test_the_gate_probe_regresses_the_teachers_normalized_gate_vectors_from_the_embedding():
    torch.manual_seed(0)
    env = vision_env(4)
    teacher = teacher_ppo()
    teacher.norm.update(torch.randn(500, 40) * 3.0 + 1.0)  # statistics that the target must apply
    student = make_ppo(VISION_PPO, env.cfg)
    gen = torch.Generator().manual_seed(0)
    data, *_ = fly_mixture(env, student, teacher, env.reset(), 10, beta=1.0, gen=gen, stats=EpisodeStats())
    assert torch.equal(data.teacher_obs, data.obs)  # a teacher of the student's own view saw what it saw
    probe = GateProbe(teacher, VISION_PPO.network.embedding, weight=1.0, lr=1e-3)
    assert probe.head.out_features == 24
    assert torch.allclose(probe.target(data.teacher_obs), teacher.norm(data.teacher_obs).float()[:, 16:])
    replay = Replay(400)
    replay.add(data)
    with torch.no_grad():
        before = float(probe.loss(student.actor.embed(data.images), data.teacher_obs))
    encoder = [p.detach().clone() for p in student.actor.encoder.parameters()]
    out = regress(student, replay, DAggerConfig(gradient_steps=60, minibatch=40, lr=1e-3), gen, probe=probe)
    with torch.no_grad():
        after = float(probe.loss(student.actor.embed(data.images), data.teacher_obs))
    assert set(out) == {"train_loss", "probe_loss"} and after < 0.5 * before
    assert any(not torch.equal(a, b) for a, b in zip(encoder, student.actor.encoder.parameters()))
    # without a probe the regression reports the action loss alone
    assert set(regress(student, replay, DAggerConfig(gradient_steps=2, minibatch=8), gen)) == {"train_loss"}


def tiny_distillation(tmp_path, gradient_steps: int = 2, teacher_env: EnvConfig | None = None, **kw) -> DistillConfig:
    """A distillation of teacher_ppo() (saved as a checkpoint in tmp_path, with `teacher_env`)
    on SplitS, 4 slots x 10 steps."""
    torch.manual_seed(0)
    teacher = teacher_ppo()
    teacher_path = tmp_path / "teacher.pt"
    torch.save({"ppo": teacher.state_dict(),
                "config": {"env": to_dict(teacher_env or EnvConfig()), "ppo": to_dict(teacher.cfg)}}, teacher_path)
    return DistillConfig(run="student", teacher=str(teacher_path), threads=1, num_envs=4, rollout_steps=10,
                         ppo=VISION_PPO, env=EnvConfig(observation="vision"),
                         dagger=DAggerConfig(gradient_steps=gradient_steps, minibatch=16, replay_iterations=2),
                         tasks=TasksConfig(tracks=["splits"]), log_every_s=0.0, **kw)


def test_distilled_and_ppo_vision_checkpoints_fly_in_eval(tmp_path):
    cfg = tiny_distillation(tmp_path, gradient_steps=5, total_env_steps=80)
    d = Distiller(cfg, runs_dir=tmp_path, quiet=True)
    summary = d.train()
    assert d.env_steps == 80 and summary["dataset"] == 80  # two iterations of 40 kept
    assert summary["beta"] == 0.5
    student = load_policy(str(d.store.path("latest")))
    assert student.ppo.vision and student.env_cfg.observation == "vision"
    for k, v in d.student.actor.state_dict().items():
        assert torch.equal(student.ppo.actor.state_dict()[k], v)
    res = evaluate(student, resolve_tracks(["splits"]), runs=2, steps=20)
    assert res["runs"] == 2 and len(res["tracks"]) == 1

    tcfg = TrainConfig(run="ppo", threads=1, num_envs=4, rollout_steps=8, total_env_steps=32, tensorboard=False,
                       env=EnvConfig(observation="vision"), ppo=VISION_PPO, tasks=TasksConfig(tracks=["splits"]))
    trainer = Trainer(tcfg, runs_dir=tmp_path, quiet=True)
    trainer.train()
    out = tmp_path / "eval.json"
    rc = main(["eval", "--checkpoint", str(trainer.store.path("latest")), "--tracks", "splits", "--runs", "2",
               "--steps", "20", "--json", str(out), "-q"])
    assert rc == 0
    assert json.loads(out.read_text())["runs"] == 2


def test_the_regression_rate_falls_linearly_to_lr_final(tmp_path):
    assert DAggerConfig(lr=3e-4).lr_at(0.7) == 3e-4  # no lr_final: constant
    cfg = DAggerConfig(lr=4e-4, lr_final=1e-4)
    assert [cfg.lr_at(p) for p in (0.0, 0.5, 1.0, 2.0)] == pytest.approx([4e-4, 2.5e-4, 1e-4, 1e-4])
    with pytest.raises(ValueError, match="dagger.lr_final"):
        DAggerConfig(lr=1e-4, lr_final=2e-4)
    with pytest.raises(ValueError, match="dagger.probe_weight"):
        DAggerConfig(probe_weight=-0.1)
    run = tiny_distillation(tmp_path, total_env_steps=160)
    run.dagger.lr, run.dagger.lr_final = 4e-4, 0.0
    d = Distiller(run, runs_dir=tmp_path, quiet=True)
    d.train()
    rows = [json.loads(s) for s in (tmp_path / "student" / "metrics.jsonl").read_text().splitlines()]
    # each iteration's rate is the one at the env-steps done after its flight
    assert [r["lr"] for r in rows] == pytest.approx([3e-4, 2e-4, 1e-4, 0.0])
    assert d.student.optimizer.param_groups[0]["lr"] == 0.0


def test_distillation_validates_the_student_and_keeps_its_best(tmp_path):
    cfg = tiny_distillation(tmp_path, total_env_steps=80,
                            validation=ValidationConfig(every=1, tracks=["oval"], runs=1, steps=20))
    d = Distiller(cfg, runs_dir=tmp_path, quiet=True)
    d.train()
    rows = [json.loads(s) for s in (tmp_path / "student" / "metrics.jsonl").read_text().splitlines()]
    val = [r for r in rows if "val_score" in r]
    assert [r["iteration"] for r in val] == [1, 2]
    assert all("val_track_oval_success" in r for r in val)
    best = load_checkpoint(tmp_path / "student" / "checkpoints" / "best_val.pt")
    assert best["kind"] == "agileflight-distill"
    assert best["iteration"] == next(r["iteration"] for r in val if r["val_score"] == max(v["val_score"] for v in val))


def test_a_resumed_distillation_continues_the_student_the_slots_and_the_counters(tmp_path):
    cfg = tiny_distillation(tmp_path, total_env_steps=40, checkpoint_every=1)
    first = Distiller(cfg, runs_dir=tmp_path, quiet=True)
    first.train()
    saved = first.env.state_dict()
    with pytest.raises(FileExistsError, match="--resume"):
        Distiller(cfg, runs_dir=tmp_path, quiet=True)
    cfg.total_env_steps = 80
    again = Distiller(cfg, runs_dir=tmp_path, quiet=True, resume=True)
    assert (again.env_steps, again.iteration) == (40, 1)
    for k, v in first.student.actor.state_dict().items():
        assert torch.equal(again.student.actor.state_dict()[k], v)
    assert torch.equal(again.env.observation(), saved["obs"]) and torch.equal(again.env.image, first.env.image)
    assert len(again.replay) == 0  # the dataset refills after a resume
    again.train()
    rows = [json.loads(s) for s in (tmp_path / "student" / "metrics.jsonl").read_text().splitlines()]
    # the first record after the resume rates the env-steps of this process only
    last = rows[-1]
    assert last["env_steps"] == 80 and last["env_steps_per_s"] * (last["collect_s"] + last["update_s"]) < 41
    again.train()
    assert again.env_steps == 80 and again.iteration == 2


def test_a_resumed_distillation_keeps_its_gate_probe(tmp_path):
    cfg = tiny_distillation(tmp_path, total_env_steps=40, checkpoint_every=1)
    cfg.dagger.probe_weight = 0.5
    first = Distiller(cfg, runs_dir=tmp_path, quiet=True)
    first.train()
    row = json.loads((tmp_path / "student" / "metrics.jsonl").read_text().splitlines()[-1])
    assert row["probe_loss"] > 0
    again = Distiller(cfg, runs_dir=tmp_path, quiet=True, resume=True)
    for k, v in first.probe.head.state_dict().items():
        assert torch.equal(again.probe.head.state_dict()[k], v)
    # the student's own checkpoint (what eval reads) has no probe in its networks
    assert not any("probe" in k for k in load_checkpoint(str(first.store.path("latest")))["ppo"])


def test_encoder_pretraining_flies_the_teacher_and_trains_only_the_encoder_on_the_probe(tmp_path):
    cfg = tiny_distillation(tmp_path, gradient_steps=5, total_env_steps=120)
    cfg.dagger.pretrain_iterations = 2  # probe_weight stays 0: the probe serves the pretraining only
    assert [cfg.dagger.beta(i) for i in range(4)] == [1.0, 1.0, 1.0, 0.5]  # the schedule starts after it
    d = Distiller(cfg, runs_dir=tmp_path, quiet=True)
    assert d.probe is not None
    head = {k: v.clone() for k, v in d.student.actor.head.state_dict().items()}
    encoder = {k: v.clone() for k, v in d.student.actor.encoder.state_dict().items()}
    obs, stats = d.env.reset(), EpisodeStats()
    for _ in range(2):
        obs, record = d.iterate(obs, stats)
        assert record["pretraining"] and record["beta"] == 1.0 and record["student_share"] == 0.0
        assert record["lr"] == cfg.dagger.pretrain_lr and record["probe_loss"] > 0
    for k, v in d.student.actor.head.state_dict().items():
        assert torch.equal(v, head[k])  # no action loss while pretraining
    assert any(not torch.equal(v, encoder[k]) for k, v in d.student.actor.encoder.state_dict().items())
    obs, record = d.iterate(obs, stats)  # DAgger proper: the action loss, no probe at weight 0
    assert not record["pretraining"] and "probe_loss" not in record
    assert any(not torch.equal(v, head[k]) for k, v in d.student.actor.head.state_dict().items())
    with pytest.raises(ValueError, match="probe_only"):
        regress(d.student, d.replay, cfg.dagger, d.gen, probe=None, probe_only=True)
    with pytest.raises(ValueError, match="dagger.pretrain_iterations"):
        DAggerConfig(pretrain_iterations=-1)


def test_a_body_frame_teacher_labels_the_states_as_its_own_env_shows_them(tmp_path):
    cfg = tiny_distillation(tmp_path, teacher_env=EnvConfig(observation_frame="body"), total_env_steps=40)
    d = Distiller(cfg, runs_dir=tmp_path, quiet=True)
    assert d.teacher_env is not None and d.teacher_env.observation_frame == "body"
    obs = d.env.reset()
    assert torch.equal(d.env.state_observation_as(d.env.cfg), obs)
    seen = d.env.state_observation_as(d.teacher_env)
    assert not torch.allclose(seen, obs)  # the same state, another frame
    data, *_ = fly_mixture(d.env, d.student, d.teacher, obs, 1, beta=1.0, gen=torch.Generator().manual_seed(0),
                           stats=EpisodeStats(), teacher_env=d.teacher_env)
    assert torch.allclose(data.labels, d.teacher.act(seen, deterministic=True)[0].clamp(-1, 1))
    assert not torch.allclose(data.labels, d.teacher.act(obs, deterministic=True)[0].clamp(-1, 1))
    assert torch.equal(data.obs, obs)  # the student keeps its own (world-frame) observation
    # its normalizer is fitted on the first iteration's states, not copied from the teacher
    d.train()
    assert d.student.norm.count == pytest.approx(40, abs=1e-3)
    assert not torch.allclose(d.student.norm.mean, d.teacher.norm.mean)


def test_a_teacher_that_sees_what_the_student_env_shows_lends_its_normalizer(tmp_path):
    d = Distiller(tiny_distillation(tmp_path), runs_dir=tmp_path, quiet=True)
    assert d.teacher_env is None
    assert torch.equal(d.student.norm.mean, d.teacher.norm.mean)


def test_sigterm_ends_a_distillation_after_its_iteration_with_the_checkpoint_saved(tmp_path):
    import os
    import signal

    d = Distiller(tiny_distillation(tmp_path, total_env_steps=400), runs_dir=tmp_path, quiet=True)
    iterate = d.iterate

    def iterate_then_sigterm(obs, stats):
        out = iterate(obs, stats)
        os.kill(os.getpid(), signal.SIGTERM)  # as `kill PID` would, mid-run
        return out

    d.iterate = iterate_then_sigterm
    before = signal.getsignal(signal.SIGTERM)
    d.train()
    assert d.stopped and d.iteration == 1 and d.env_steps == 40
    assert load_checkpoint(d.store.path("latest"))["iteration"] == 1
    assert signal.getsignal(signal.SIGTERM) is before  # the handler is the run's only


def test_render_draws_a_vision_checkpoints_own_camera_unless_told(tmp_path, monkeypatch):
    from agileflight.render import onboard
    from agileflight.render.camera import CameraConfig
    from agileflight.render.gates import GateImageConfig

    env_cfg = EnvConfig(observation="vision", image=GateImageConfig(camera=CameraConfig(hfov_deg=120.0), gates=2))
    ppo = make_ppo(VISION_PPO, env_cfg)
    ckpt = tmp_path / "vision.pt"
    torch.save({"ppo": ppo.state_dict(), "config": {"env": to_dict(env_cfg), "ppo": to_dict(VISION_PPO)}}, ckpt)
    seen = []
    monkeypatch.setattr(onboard, "write_strip", lambda flight, cfg, out, count: seen.append(cfg) or out)
    args = ["render", "--checkpoint", str(ckpt), "--track", "splits", "--out", str(tmp_path / "s.png"),
            "--max-steps", "5", "-q"]
    assert main(args) == 0
    assert seen[-1].camera.hfov_deg == 120.0 and seen[-1].gates == 2
    (tmp_path / "cam.yaml").write_text("hfov_deg: 70.0\n")
    assert main(args + ["--camera", str(tmp_path / "cam.yaml"), "--gates", "3"]) == 0
    assert seen[-1].camera.hfov_deg == 70.0 and seen[-1].gates == 3
