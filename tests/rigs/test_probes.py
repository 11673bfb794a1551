"""The probe protocol: every hook a no-op by default, the loop calls only those a probe overrides."""

from __future__ import annotations

from arq_bench.rigs.probes import Motion, Probe, common_probes, hooks


class OnlyHall(Probe):
    def __init__(self):
        self.seen = []

    def on_hall(self, d) -> None:
        self.seen.append(d)


def test_a_probe_is_called_only_on_the_hooks_it_overrides():
    p = OnlyHall()
    assert hooks([p], "on_hall") == [p.on_hall]
    for name in Probe.HOOKS:
        if name != "on_hall":
            assert hooks([p], name) == []
    hooks([p], "on_hall")[0]((0.1, 0.0, 0.0, 0.0))
    assert p.seen == [(0.1, 0.0, 0.0, 0.0)]


def test_every_hook_of_the_base_does_nothing():
    p = Probe()
    p.on_arms(None), p.on_hall(()), p.on_contacts((), None), p.on_state(None, None, 0.0), p.on_step(), p.finish()


def test_every_trial_measures_the_motion_and_its_hooks_are_found():
    probes = common_probes([1], 0, (1.0, 0.0, 0.0))
    motion = next(p for p in probes if isinstance(p, Motion))
    assert motion.on_state in hooks(probes, "on_state") and motion.finish in hooks(probes, "finish")
