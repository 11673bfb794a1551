"""A campaign's name stands for its trials: two configurations whose stored trials would differ
(in any param a worker reads) never share a name, so a later campaign never finds another's
trial under its key ("stored trial '0000' has a different seed or params than now")."""

from __future__ import annotations

import itertools
import json

import pytest

from arq_bench.rigs.run import Prototype, campaign_config, campaign_name, campaign_trials
from arq_bench.rigs.scenario import load_scenario
from arq_bench.workspace import packaged


def _params(trials):
    return json.dumps([(t.key, t.seed, t.params) for t in trials], sort_keys=True)


@pytest.fixture(scope="module")
def configurations(built):
    ws = packaged()
    scenario = load_scenario("wall_one_arm", {}, ws)
    nominal = Prototype.of(ws, scenario)
    spec = nominal.spec
    same_k = {"springs.stiffness_n_m": spec.springs.stiffness_n_m}  # a design search's baseline: the spec's value
    copy = Prototype.of(ws, scenario, spec=built / "cad" / "arq.toml")  # the same values, another file and URDFs
    out = {"nominal": (scenario, {}, nominal),
           "baseline candidate": (scenario, {}, Prototype(spec, nominal.urdf_dir, dict(same_k))),
           "uncertain": (scenario, {}, nominal.under_uncertainty()),
           "copy of the spec": (scenario, {}, copy),
           "overridden scenario": (load_scenario("wall_one_arm", {"conditions.height_m": 1.2}, ws),
                                   {"conditions.height_m": 1.2}, nominal)}
    assert copy.digest == nominal.digest  # (the same values: only the file differs)
    return out


def test_campaigns_share_a_name_only_when_their_trials_are_the_same(configurations):
    names, params = {}, {}
    for label, (scenario, overrides, proto) in configurations.items():
        names[label] = campaign_name("envelope/wall_one_arm/speed_m_s=2.58", proto,
                                     campaign_config(scenario, overrides, proto))
        params[label] = _params(campaign_trials(scenario, overrides, proto, 3))
    for a, b in itertools.combinations(configurations, 2):
        assert (names[a] == names[b]) == (params[a] == params[b]), (a, b)
    # The reported case: the design search's baseline (a candidate whose numbers equal the spec's,
    # so the same spec values) used to get the envelope's name with other trial params.
    assert names["baseline candidate"] != names["nominal"]


def test_a_campaign_name_is_stable(configurations):
    scenario, overrides, proto = configurations["nominal"]
    a = campaign_name("x", proto, campaign_config(scenario, overrides, proto))
    b = campaign_name("x", proto, campaign_config(load_scenario("wall_one_arm", {}, packaged()), {}, proto))
    assert a == b


def test_the_recorded_trial_is_in_the_configuration(configurations):
    scenario, overrides, proto = configurations["nominal"]
    config = campaign_config(scenario, overrides, proto)
    trials = campaign_trials(scenario, overrides, proto, 3)
    recorded = [int(t.key) for t in trials if t.params["record"]]
    assert recorded == [config["trial"]["recorded"]]
    shared = {k: v for k, v in trials[0].params.items() if k not in ("record", "variation")}
    assert shared == {k: v for k, v in config["trial"].items() if k != "recorded"}
