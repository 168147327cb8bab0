"""``describe``: the report does not depend on the start pose it is built at (no pose of its own)."""

from __future__ import annotations

import json

from bunker.cli import main
from bunker.model.describe import describe
from bunker.spec import load_setup


def test_report_is_the_same_at_every_start_pose():
    s15, s21 = load_setup("fig15"), load_setup("fig21")
    e15, e21 = s15.experiment, s21.experiment
    assert abs(e15.start_rp[0] - e21.start_rp[0]) > 1.0 and e15.yaw != e21.yaw  # two different poses
    a = describe(s15.vehicle, s15.terrain, e15.start_rp, e15.yaw)
    b = describe(s15.vehicle, s15.terrain, e21.start_rp, e21.yaw)
    assert a == b


def test_cli_describes_at_fig15s_start(capsys):
    assert main(["describe", "--variant", "corrected"]) == 0
    d = json.loads(capsys.readouterr().out)
    s = load_setup("fig15", "corrected")
    # the model's description, then which parameter files and layers it came from (bunker.spec.layers)
    extra = {k: d.pop(k) for k in ("params", "available", "bunker")}
    assert d == describe(s.vehicle, s.terrain, s.experiment.start_rp, s.experiment.yaw)
    assert extra["params"] == s.params_info()
    assert d["variant"] == "corrected" and d["dof"] == 994
