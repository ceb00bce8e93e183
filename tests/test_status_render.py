"""`agileflight status` as people read it: the panel shows what the snapshot holds."""
import time

from rich.console import Console

from services.status import render


def test_the_status_panel_shows_the_learner_life_and_the_counters():
    snapshot = {
        "run": "demo", "router": "tcp/127.0.0.1:7447", "workers": [],
        "learner": {"version": 12, "env_steps": 1_228_800, "total_env_steps": 5_000_000, "env_steps_per_s": 30_500.0,
                    "max_policy_lag": 0, "learner_life": "3f9c2a71b0de", "losses": {"policy_loss": -0.01},
                    "episodes": {"episodes": 40}, "checkpoint": {"version": 10, "time": time.time() - 5},
                    "lag_histogram": {"0": 12}, "dropped": {}, "invalid": {}, "batch": {"rollouts": 1}},
        "task_manager": None,
    }
    console = Console(record=True, width=160)
    console.print(render(snapshot))
    text = console.export_text()
    assert "3f9c2a71b0de" in text and "1,228,800 / 5,000,000" in text and "30,500" in text
    assert "no answer" in text  # the task manager did not answer


def test_the_task_manager_panel_shows_the_replay_buffer_when_replay_is_on():
    tm = {"num_slots": 8, "unowned_slots": [], "tracks_generated": 40, "switches": 30, "tasks_seen": 38,
          "p_switch": {"mean": 0.1, "max": 0.9}, "stale_returns": 0, "slots": []}
    panels = []
    for replay in (None, {"size": 5, "crash_rate_mean": 6.25, "replayed": 7, "dropped": 2}):
        snapshot = {"run": "demo", "router": "tcp/127.0.0.1:7447", "workers": [], "learner": None,
                    "task_manager": {**tm, **({"replay": replay} if replay else {})}}
        console = Console(record=True, width=160)
        console.print(render(snapshot))
        panels.append(console.export_text())
    assert "replay buffer" not in panels[0]
    assert "5 tracks, 6.25 crashes/1000 steps" in panels[1] and "7 / 2" in panels[1]
