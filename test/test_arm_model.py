"""ArmModel: paper defaults, YAML loading and validation."""

from __future__ import annotations

import pytest

from swing_arm_ros.errors import ArmModelError
from swing_arm_ros.model.arm.arm_model import ArmModel, arm_model_from_mapping, load_arm_model


def test_defaults_are_the_papers(arm):
    assert tuple(arm.link_lengths) == (0.2804, 0.3069, 0.5620)
    assert arm.shoulder_height == 1.70
    assert tuple(arm.segment_masses) == (2.17, 1.27, 0.83)
    assert arm.weight_sets['segment_length'][4] == 56.20  # not the misprinted 56.02
    assert arm.neutral_posture_deg == (90.0, 0, 0, 0, 0, 0)


def test_yaml_round_trip(tmp_path):
    import yaml
    path = tmp_path / 'arm.yaml'
    path.write_text(yaml.safe_dump({'upper_arm_length': 0.3, 'weight_sets': {'ones': [1] * 6}}))
    arm = load_arm_model(path)
    assert arm.upper_arm_length == 0.3 and list(arm.weight_sets) == ['ones']
    path.write_text(yaml.safe_dump(arm.to_mapping()))
    assert load_arm_model(path) == arm


@pytest.mark.parametrize('values, message', [
    ({'upper_arm_length': -0.2}, 'upper_arm_length must be positive'),
    ({'hand_racket_mass': 0}, 'hand_racket_mass must be positive'),
    ({'lower_arm_com_fraction': 1.5}, 'lower_arm_com_fraction must be in [0, 1]'),
    ({'shoulder_height': 'tall'}, "shoulder_height must be a number, got 'tall'"),
    ({'shoulder_height': float('nan')}, 'shoulder_height must be finite'),
    ({'neutral_posture_deg': [90, 0]}, 'must have six values'),
    ({'weight_sets': {'x': [1, 1, 1, 1, 1, -1]}}, 'must not be negative'),
    ({'elbow_length': 0.3}, 'unknown arm parameter(s): elbow_length'),
    ({'upper_arm_length': True}, 'must be a number'),
    ({'weight_sets': {}}, 'weight_sets must name at least one weight set'),
    ({'weight_sets': {'two words': [1] * 6}}, "weight set name 'two words' must be an identifier"),
    ({'weight_sets': [1, 2]}, 'weight_sets must map set names to six weights'),
    ({'neutral_posture_deg': 'up'}, "neutral_posture_deg must be a list of six numbers, got 'up'"),
])
def test_invalid_values_are_rejected_with_the_name(values, message):
    with pytest.raises(ArmModelError) as info:
        arm_model_from_mapping(values)
    assert message in str(info.value)


def test_bad_yaml_file_names_the_file(tmp_path):
    path = tmp_path / 'arm.yaml'
    path.write_text('upper_arm_length: [1,\n')
    with pytest.raises(ArmModelError, match='arm.yaml: not valid YAML'):
        load_arm_model(path)
    path.write_text('- 1\n- 2\n')
    with pytest.raises(ArmModelError, match='must be a mapping'):
        load_arm_model(path)


def test_replace_validates():
    assert ArmModel().replace(upper_arm_length=0.25).upper_arm_length == 0.25
    with pytest.raises(ArmModelError):
        ArmModel().replace(upper_arm_length=-1.0)


def test_unknown_weight_set_and_parameter_are_named():
    with pytest.raises(ArmModelError, match="unknown weight set 'nope'; known: segmental_mass"):
        ArmModel().weights('nope')
    with pytest.raises(ArmModelError, match=r'unknown arm parameter\(s\): elbow'):
        ArmModel().replace(elbow=1.0)


def test_an_empty_arm_file_is_the_papers_arm_and_a_directory_is_refused(tmp_path):
    empty = tmp_path / 'empty.yaml'
    empty.write_text('# nothing set\n')
    assert load_arm_model(empty) == ArmModel()
    with pytest.raises(ArmModelError, match=f'{tmp_path}: cannot be read: Is a directory'):
        load_arm_model(tmp_path)


def test_derived_values_are_made_once_per_arm_and_key_and_not_shared():
    made = []

    def lengths(arm):
        made.append(arm)
        return (arm.upper_arm_length, arm.lower_arm_length)
    arm, other = ArmModel(), ArmModel().replace(upper_arm_length=0.3)
    assert arm.derived('lengths', lengths) == (0.2804, 0.3069)
    assert arm.derived('lengths', lengths) == (0.2804, 0.3069)
    assert other.derived('lengths', lengths) == (0.3, 0.3069)
    assert arm.derived('other key', lengths) == (0.2804, 0.3069)
    assert made == [arm, other, arm]
    assert arm == ArmModel() and repr(arm) == repr(ArmModel())  # the cache is no field
    assert ArmModel().replace(upper_arm_length=0.3).derived('lengths', lengths)[0] == 0.3
