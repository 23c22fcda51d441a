"""The one sensor table: the core's and the shell's agree, and each entry is complete."""

import numpy as np

from model_aided_nav.core import aiding
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.fusion_config import FusionConfig
from model_aided_nav.core.sensors import AIDING, OBSERVES, SENSORS
from model_aided_nav.io import topics
from model_aided_nav.io.fusion_inputs import INPUTS, SENSOR_OF_NODE_TOPIC, SENSOR_OF_TOPIC
from model_aided_nav.io.tf_mountings import SENSOR_TOPICS


def test_every_core_sensor_arrives_by_one_input_and_no_other():
    assert list(INPUTS) == list(SENSORS)
    assert len(SENSOR_OF_TOPIC) == len(INPUTS)  # one topic each


def test_each_aiding_sensor_has_a_section_with_noise_and_a_gate():
    config = FusionConfig()
    for name, sensor in AIDING.items():
        section = getattr(config, sensor.section)
        assert isinstance(section.noise(), aiding.Noise), name
        assert 0.5 <= section.gate.probability <= 1.0, name
    assert set(OBSERVES) == {'dvl', 'depth', 'fix'}


def test_the_filter_counts_gates_and_weighs_what_the_table_lists():
    fusion = Fusion(FusionConfig())
    assert list(fusion.stats) == list(SENSORS)
    assert set(fusion.consistency) == set(fusion.noise_models) == set(AIDING)
    assert set(fusion.mounts) == {'dvl', 'depth', 'fix', 'heading'}
    assert np.allclose(fusion.mounts['dvl'].r_b, FusionConfig().dvl.mounting.r_b_m(
        FusionConfig().imu.mounting))


def test_the_topics_of_the_table_are_in_the_contract():
    for put in INPUTS.values():
        assert put.topic in topics.CONTRACT, put
        assert put.node_topic is None or put.node_topic in topics.CONTRACT, put
    assert SENSOR_OF_NODE_TOPIC['aiding/water_velocity'] == 'model'  # dl too, through the switch
    assert SENSOR_TOPICS == {'imu': 'imu/data_raw', 'dvl': 'dvl/twist', 'depth': 'pressure',
                             'fix': 'fix', 'heading': 'compass'}
