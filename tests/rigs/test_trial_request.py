"""A trial travels to its worker as it is: the loaded scenario and prototype pickled (the prototype
by its file, overrides and values hash, loaded once per worker), and a spec file changed since the
campaign checked it is refused rather than flown."""

from __future__ import annotations

import pickle
import shutil

import pytest

from arq_bench.campaign import Engine, ResultStore
from arq_bench.cli import main
from arq_bench.errors import ArqError
from arq_bench.rigs.run import Prototype, ScenarioCampaign, TrialRequest, fly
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


def _changed(spec):
    text = spec.read_text()
    spec.write_text(text.replace('damping_n_s_m = { value = 15.0, source = "assumed", note = "oil damper',
                                 'damping_n_s_m = { value = 16.0, source = "assumed", note = "oil damper', 1))


def test_a_spec_file_changed_after_the_campaign_started_is_refused_in_the_worker(tmp_path):
    """Unpickling never raises (an exception there kills a pool's worker, not its trial): the prototype
    arrives refused, and flying it raises the one line."""
    (tmp_path / MARKER).write_text("")
    (tmp_path / "cad").mkdir()
    spec = tmp_path / "cad" / "arq.toml"
    shutil.copy(packaged().default_spec, spec)
    prototype = Prototype.of(Workspace(tmp_path), spec=spec)
    sent = pickle.dumps(TrialRequest("0000", 1, load_scenario("wall_one_arm"), {}, prototype, {}))
    _changed(spec)
    got = pickle.loads(sent)
    assert "changed since the campaign started" in got.prototype.refused
    with pytest.raises(ArqError, match="changed since the campaign started"):
        fly(got)
    spec.unlink()
    assert "no longer loads" in pickle.loads(sent).prototype.refused


def test_a_changed_spec_is_stored_as_an_error_per_trial_and_the_pool_survives(tmp_path):
    assert main(["init", str(tmp_path / "ws")]) == 0
    ws = Workspace(tmp_path / "ws")
    prototype = Prototype.of(ws)
    campaign = ScenarioCampaign.of(load_scenario("wall_one_arm", {}, ws), {}, prototype, 3)
    _changed(ws.spec_path(None))
    with ResultStore(tmp_path / "results.sqlite") as store, Engine(workers=2, progress=False) as engine:
        done = campaign.run(store, engine)
    assert [t.outcome for t in done.trials] == ["error"] * 3
    assert all("changed since the campaign started" in t.result["error"] for t in done.trials)
