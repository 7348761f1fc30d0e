"""Determinism: the same seed gives bit-identical metrics, in one process and across processes."""

import json
import subprocess
import sys

from hasctl import registry
from hasctl.model.parameters import upgraded
from hasctl.model.roads import iso8608
from hasctl.simulation.closedloop import simulate


def test_same_seed_same_metrics_in_process():
    d = registry.design("lqg", upgraded())                   # noisy sensors: the seed matters
    plant, ctrl = d.build_plant(), d.controller
    road = iso8608("C", speed=60 / 3.6, duration=3.0, seed=4)
    noise = d.sensor_noise
    a = simulate(plant, ctrl, road, noise=noise, seed=9).metrics
    b = simulate(plant, ctrl, road, noise=noise, seed=9).metrics
    c = simulate(plant, ctrl, road, noise=noise, seed=10).metrics
    assert a == b
    assert a["body_acc_rms"] != c["body_acc_rms"]


def test_same_seed_same_metrics_across_processes():
    cmd = [sys.executable, "-m", "hasctl.cli", "simulate", "--design", "lqg", "--params", "upgraded",
           "--duration", "2", "--seed", "5", "--json"]
    runs = [json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)["metrics"]
            for _ in range(2)]
    assert runs[0] == runs[1]
