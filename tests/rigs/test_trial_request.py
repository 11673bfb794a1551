"""A trial travels to its worker as it is: the loaded scenario and prototype pickled (the prototype
by its file, overrides and values hash, loaded once per worker), and a spec file changed since the
campaign checked it is refused rather than flown."""

from __future__ import annotations

import pickle
import shutil

import pytest

from arq_bench.errors import ArqError
from arq_bench.rigs.run import Prototype, ScenarioCampaign
from arq_bench.rigs.scenario import load_scenario
from arq_bench.workspace import MARKER, Workspace, packaged


def test_a_trial_request_arrives_with_the_same_scenario_prototype_and_params():
    ws = packaged()
    scenario = load_scenario("wall_one_arm", {"conditions.speed_m_s": 2.0}, ws)
    prototype = Prototype.of(ws, scenario, overrides={"springs.damping_n_s_m": 20.0}).under_uncertainty()
    campaign = ScenarioCampaign.of(scenario, {"conditions.speed_m_s": 2.0}, prototype, 2)
    for sent in campaign.trials:
        got = pickle.loads(pickle.dumps(sent))
        assert got.scenario == sent.scenario and got.variation == sent.variation and got.record == sent.record
        assert (got.prototype.digest, got.prototype.overrides, got.prototype.uncertain, got.prototype.urdf_dir) == \
            (sent.prototype.digest, sent.prototype.overrides, sent.prototype.uncertain, sent.prototype.urdf_dir)
        assert got.prototype.spec.springs.damping_n_s_m == 20.0
        assert got.params == sent.params and got.params["spec_overrides"] == {"springs.damping_n_s_m": 20.0}
    assert [t.record for t in campaign.trials] == [True, False]
    assert [t.weight for t in campaign.trials] == [1.0, 0.0]  # (the recorded trial, which runs longest, first)


def test_a_spec_file_changed_after_the_campaign_started_is_refused_in_the_worker(tmp_path):
    (tmp_path / MARKER).write_text("")
    (tmp_path / "cad").mkdir()
    spec = tmp_path / "cad" / "arq.toml"
    shutil.copy(packaged().default_spec, spec)
    prototype = Prototype.of(Workspace(tmp_path), spec=spec)
    sent = pickle.dumps(prototype)
    text = spec.read_text()
    spec.write_text(text.replace('damping_n_s_m = { value = 15.0, source = "assumed", note = "oil damper',
                                 'damping_n_s_m = { value = 16.0, source = "assumed", note = "oil damper', 1))
    with pytest.raises(ArqError, match="changed since the campaign started"):
        pickle.loads(sent)
