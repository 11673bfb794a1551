"""``--set`` and ``--vary`` values are read against the scenario field's type: a word field takes
any word as written (``faults.kind=nan``, as the README writes it), a number field refuses
``nan`` and ``inf``, an unknown field is blamed on the flag (not on the scenario file), and an
override a loaded scenario refuses is blamed on the override."""

from __future__ import annotations

import dataclasses
import math
import typing

import pytest

from arq_bench.rigs.scenario import Scenario, ScenarioError, load_scenario, parse_override
from arq_bench.studies.envelope import Axis


def _fields(cls=Scenario, prefix=""):
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.metadata.get("internal"):
            continue
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            yield from _fields(tp, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", tp


def _literal_words(tp):
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if typing.get_origin(tp) is typing.Literal:
        return list(typing.get_args(tp))
    if args and typing.get_origin(args[0]) is typing.Literal:
        return list(typing.get_args(args[0]))
    return None


FIELDS = dict(_fields())


@pytest.mark.parametrize("key", [k for k, tp in FIELDS.items() if _literal_words(tp) or tp is str])
def test_a_word_field_takes_every_word_it_allows_as_written(key):
    words = _literal_words(FIELDS[key]) or ["nan", "inf", "1", "true", "heavy"]
    for word in words:
        assert parse_override(f"{key}={word}") == (key, word)


def test_faults_kind_nan_is_the_fault_not_a_number():
    key, value = parse_override("faults.kind=nan")
    assert value == "nan" and isinstance(value, str)
    assert load_scenario("wall_one_arm", {key: value}).faults.kind == "nan"


NUMBER_FIELDS = [k for k, tp in FIELDS.items() if float in typing.get_args(tp) or tp is float]


@pytest.mark.parametrize("key", NUMBER_FIELDS)
@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "NaN"])
def test_a_number_field_refuses_what_is_not_a_finite_number_naming_the_flag_and_field(key, text):
    with pytest.raises(ScenarioError) as exc:
        parse_override(f"{key}={text}")
    msg = str(exc.value)
    assert msg.startswith(f"--set {key}={text}:") and "\n" not in msg


def test_a_number_is_read_as_its_field_type():
    assert parse_override("conditions.speed_m_s=2") == ("conditions.speed_m_s", 2)
    assert parse_override("trials.count=3") == ("trials.count", 3)
    assert parse_override("vehicle.recovery=false") == ("vehicle.recovery", False)
    with pytest.raises(ScenarioError, match=r"--set trials.count=2.5: must be a whole number"):
        parse_override("trials.count=2.5")


@pytest.mark.parametrize("text,says", [
    ("conditions.sped_m_s=3", "unknown field 'sped_m_s' of conditions"),
    ("condition.speed_m_s=3", "unknown field 'condition' of the scenario"),
    ("conditions=3", "conditions is a section, not a field"),
    ("conditions.speed_m_s.x=1", "conditions.speed_m_s is a field, not a section"),
    ("speed_m_s=3", "expected section.field=value"),
])
def test_an_unknown_field_is_blamed_on_the_flag(text, says):
    with pytest.raises(ScenarioError) as exc:
        parse_override(text)
    msg = str(exc.value)
    assert msg.startswith(f"--set {text}:") and says in msg and "testbench" not in msg


def test_an_override_the_scenario_refuses_is_blamed_on_the_override_not_the_file():
    # (internal callers pass overrides without parse_override: an envelope's axis, a study's seed)
    with pytest.raises(ScenarioError) as exc:
        load_scenario("wall_one_arm", {"conditions.sped_m_s": 3.0})
    assert str(exc.value).startswith("override conditions.sped_m_s=3.0: ") and ".toml" not in str(exc.value)
    with pytest.raises(ScenarioError) as exc:
        load_scenario("wall_one_arm", {"conditions.speed_m_s": math.nan})
    assert str(exc.value).startswith("override conditions.speed_m_s=nan: ")


def test_vary_reads_values_as_set_does():
    assert Axis.parse("faults.kind=nan,dropped").values == ("nan", "dropped")
    assert Axis.parse("trials.count=1:3:1").values == (1, 2, 3)
    with pytest.raises(ScenarioError, match=r"^--vary conditions.speed_m_s=nan: must be finite"):
        Axis.parse("conditions.speed_m_s=2,nan")
    with pytest.raises(ScenarioError, match=r"^--vary conditions.sped_m_s=2:3: unknown field 'sped_m_s'"):
        Axis.parse("conditions.sped_m_s=2:3")
