"""What a new user trips over (issue 27 item 12): a scenario of another plant, a tuned set
copied with another law's config, and the boundary-layer check for any law with a boundary
layer (benchmarks/config_checks.py, vmsctl.sim.recorder.boundary_layer_eps)."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.config_checks import config_warnings, scenario_plant_warning, tuned_set_warning
from benchmarks.tune.study import compose_experiment
from vmsctl.control.laws import HierarchicalLaw, make_law
from vmsctl.sim.recorder import boundary_layer_eps


def test_a_scenario_of_another_plant_warns():
    c = compose_experiment(["plant=uvms", "scenario=short"])
    w = scenario_plant_warning(c)
    assert w.startswith("config: scenario=short was made for mjcf/aiauv/aiauv.xml, not plant=uvms")
    assert "this plant's: scenario=uvms, scenario=uvms_short" in w
    for over in (["plant=uvms", "scenario=uvms_short"], ["scenario=short"],
                 ["plant=aiauv_linear", "scenario=paper"], ["plant=space", "scenario=space"]):
        assert scenario_plant_warning(compose_experiment(over)) is None, over


def test_a_tuned_set_without_a_study_of_this_law_warns(tmp_path):
    c = compose_experiment(["controller=csma", "controller.gain_set=tuned"])
    assert tuned_set_warning(c) is None  # benchmarks/tuned/aiauv-csma/best.yaml: csma's
    mine = dict(c, controller=dict(c["controller"], name="mylaw"))  # csma.yaml copied
    w = tuned_set_warning(mine)
    assert w.startswith("config: gain set tuned_aiauv of controller=mylaw on plant=aiauv has "
                        "no study of mylaw behind it (benchmarks/tuned/aiauv-mylaw/best.yaml "
                        "missing)")
    d = tmp_path / "benchmarks" / "tuned" / "aiauv-mylaw"
    d.mkdir(parents=True)
    (d / "best.yaml").write_text("controller: csma\n")
    assert "names controller=csma" in tuned_set_warning(mine, tmp_path / "benchmarks" / "tuned")
    (d / "best.yaml").write_text("controller: mylaw\n")
    assert tuned_set_warning(mine, tmp_path / "benchmarks" / "tuned") is None
    assert config_warnings(compose_experiment(["controller=csma"])) == []  # the paper set


class _Tanh(HierarchicalLaw):
    name = "tanh_test"

    def sliding_term(self, s):
        return np.tanh(np.asarray(s) / self.eps)


def test_the_boundary_layer_of_any_law_is_found():
    assert boundary_layer_eps(make_law("csma", eps=0.02)) == 0.02
    assert boundary_layer_eps(_Tanh(eps=0.02)) == pytest.approx(0.02, rel=1e-9)
    for name in ("standard", "hydrodynamic", "smc"):  # no term, or sgn: no boundary layer
        assert boundary_layer_eps(make_law(name, eps=0.02)) is None, name
