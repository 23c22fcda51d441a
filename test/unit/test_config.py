from dataclasses import dataclass
from typing import Literal, Optional

import pytest

from model_aided_nav.core.config import ConfigError, from_mapping, load, merge, override, \
    param, to_mapping


@dataclass(frozen=True, kw_only=True)
class Inner:
    rate_hz: float = param(1.0, unit='Hz', lo=0.1, hi=20.0)
    lever_m: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit='m')


@dataclass(frozen=True, kw_only=True)
class Outer:
    name: str = param()
    mode: Literal['dvl', 'model'] = param('dvl')
    inner: Inner = param(Inner())
    items: tuple[Inner, ...] = param(())
    limit: Optional[float] = param(None, unit='m', lo=0.0)
    count: int = param(3, lo=1)
    flag: bool = param(False)


def test_defaults_nesting_and_conversion():
    config = from_mapping(Outer, {'name': 'x', 'inner': {'rate_hz': 2},
                                  'items': [{'lever_m': [1, 2, 3]}], 'limit': 4})
    assert config.inner.rate_hz == 2.0 and isinstance(config.inner.rate_hz, float)
    assert config.items[0].lever_m == (1.0, 2.0, 3.0)
    assert config.limit == 4.0 and config.mode == 'dvl'


@pytest.mark.parametrize('data, message', [
    ({}, 'name: required key is missing'),
    ({'name': 'x', 'inner': {'rate_hzz': 1}},
     "inner.rate_hzz: unknown key; did you mean 'rate_hz'? (known: lever_m"),
    ({'name': 'x', 'inner': {'rate_hz': 50}}, 'inner.rate_hz: 50.0 Hz is outside [0.1, 20.0]'),
    ({'name': 'x', 'inner': {'rate_hz': 'fast'}}, "inner.rate_hz: expected a number, got 'fast'"),
    ({'name': 'x', 'inner': {'rate_hz': float('nan')}}, 'inner.rate_hz: must be finite'),
    ({'name': 'x', 'inner': {'lever_m': [1, 2]}}, 'inner.lever_m: expected 3 values, got 2'),
    ({'name': 'x', 'items': [{}, {'rate_hz': 0}]}, 'items[1].rate_hz: 0.0 Hz is outside'),
    ({'name': 'x', 'mode': 'both'}, "mode: must be one of ['dvl', 'model'], got 'both'"),
    ({'name': 'x', 'limit': -1}, 'limit: -1.0 m is outside [0.0, inf]'),
    ({'name': 'x', 'count': 2.5}, 'count: expected an integer, got 2.5'),
    ({'name': 'x', 'flag': 'yes'}, "flag: expected true or false, got 'yes'"),
    ({'name': 'x', 'inner': 3}, 'inner: expected a mapping, got 3'),
])
def test_errors_name_the_key(data, message):
    with pytest.raises(ConfigError) as err:
        from_mapping(Outer, data)
    assert message in str(err.value)


def test_override_and_round_trip():
    config = from_mapping(Outer, {'name': 'x'})
    changed = override(config, {'inner': {'rate_hz': 5.0}})
    assert changed.inner.rate_hz == 5.0 and changed.name == 'x'
    assert from_mapping(Outer, to_mapping(changed)) == changed
    with pytest.raises(ConfigError, match='inner.rate_hz'):
        override(config, {'inner': {'rate_hz': 99.0}})
    assert merge({'a': {'b': 1, 'c': 2}}, {'a': {'c': 3}}) == {'a': {'b': 1, 'c': 3}}


def test_files_name_themselves(tmp_path):
    good = tmp_path / 'good.yaml'
    good.write_text('outer:\n  name: y  # a unit comment\n')
    assert load(Outer, good, section='outer').name == 'y'
    bad = tmp_path / 'bad.yaml'
    bad.write_text('outer:\n  name: [unclosed\n')
    with pytest.raises(ConfigError, match=r'bad.yaml: line \d+ invalid YAML'):
        load(Outer, bad, section='outer')
    with pytest.raises(ConfigError, match='missing.yaml: cannot read'):
        load(Outer, tmp_path / 'missing.yaml')
    wrong = tmp_path / 'wrong.yaml'
    wrong.write_text('outer:\n  name: 1\n')
    with pytest.raises(ConfigError, match=r'wrong.yaml: outer.name: expected a string'):
        load(Outer, wrong, section='outer')


def test_a_ros_parameter_file_is_a_navigation_config(tmp_path):
    from model_aided_nav.io.settings import load_nav_config
    plain = tmp_path / 'nav.yaml'
    plain.write_text('fusion:\n  dvl:\n    mounting: {translation_m: [1.0, 0.0, 0.5]}\n')
    ros = tmp_path / 'params.yaml'
    ros.write_text('/**:\n  ros__parameters:\n    use_sim_time: true\n'
                   '    fusion:\n      dvl:\n        mounting: {translation_m: [1.0, 0.0, 0.5]}\n'
                   'fusion_node:\n  ros__parameters:\n    ros: {odometry_rate_hz: 20.0}\n'
                   '    fusion: {history_s: 30.0}\n')
    a, b = load_nav_config(plain), load_nav_config(ros)
    assert a.fusion.dvl.mounting == b.fusion.dvl.mounting
    assert a.fusion.dvl.mounting.translation_m == (1.0, 0.0, 0.5)
    assert b.fusion.history_s == 30.0
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    fusion: {history_s: -1.0}\n')
    with pytest.raises(ConfigError, match=r'bad.yaml: fusion.history_s'):
        load_nav_config(bad)


def test_config_files_overlay_in_order_and_resolve_files_beside_them(tmp_path):
    from model_aided_nav.io.settings import load_nav_config
    vehicle_dir = tmp_path / 'vehicle'
    vehicle_dir.mkdir()
    (vehicle_dir / 'auv.yaml').write_text('name: auv\n')
    base = vehicle_dir / 'nav.yaml'
    base.write_text('interfaces: {vehicle: auv.yaml}\nfusion:\n'
                    '  imu: {gyro_arw_deg_rt_h: 0.4, rate_hz: 50.0}\n'
                    '  dvl: {sigma_m_s: 0.02}\n')
    mission = tmp_path / 'mission.yaml'
    mission.write_text('fusion:\n  dvl: {covariance: message}\n  imu: {rate_hz: 200.0}\n')
    config = load_nav_config([base, mission])
    assert config.interfaces.vehicle == str((vehicle_dir / 'auv.yaml').resolve())
    assert config.fusion.imu.gyro_arw_deg_rt_h == (0.4, 0.4, 0.4)  # one number: every axis
    assert config.fusion.imu.rate_hz == 200.0  # the later file wins
    assert config.fusion.dvl.sigma_m_s == 0.02 and config.fusion.dvl.covariance == 'message'
    # A package name is not a file beside the YAML: it stays a name.
    assert load_nav_config(mission).interfaces.vehicle == 'remus100'
    mission.write_text('fusion:\n  dvl: {covariance: mine}\n')
    with pytest.raises(ConfigError, match=r'nav.yaml \+ .*mission.yaml: fusion.dvl.covariance'):
        load_nav_config([base, mission])


def test_the_model_errors_are_the_vehicle_files_identified_ones_unless_the_config_sets_them(
        tmp_path):
    from model_aided_nav.core.config import to_mapping
    from model_aided_nav.core.fusion_config import INFLATED_MODEL_SIGMA_M_S, MODEL_SIGMA_M_S
    from model_aided_nav.core.vehicle import load_vehicle
    from model_aided_nav.io.resources import find
    from model_aided_nav.io.settings import load_nav_config
    from model_aided_nav.io.vehicle_model import fusion_config
    import yaml

    vehicle = to_mapping(load_vehicle(find('config/vehicles', 'remus100')))
    vehicle['model']['sigma_m_s'] = [0.003, 0.0003, 0.07]
    vehicle['model']['manoeuvre_sigma_m_s'] = [0.004, 0.002, 0.08]
    (tmp_path / 'plain.yaml').write_text(yaml.safe_dump(vehicle))  # not identified
    vehicle['identification'] = {'validation': {'held_out': '25 % of the fit bags'}}
    (tmp_path / 'identified.yaml').write_text(yaml.safe_dump(vehicle))
    nav = tmp_path / 'nav.yaml'

    def model_sigma(vehicle_file, extra=''):  # out of a turn, in one (Algorithm 1)
        nav.write_text(f'interfaces: {{vehicle: {vehicle_file}}}\n{extra}')
        fusion = fusion_config(load_nav_config(nav))
        return (fusion.process_noise().model_sigma,
                fusion.process_noise(inflated=True).model_sigma)

    assert model_sigma('identified.yaml') == ((0.003, 0.0003, 0.07), (0.004, 0.002, 0.08))
    assert model_sigma('plain.yaml') == (MODEL_SIGMA_M_S, INFLATED_MODEL_SIGMA_M_S)
    assert model_sigma('identified.yaml', 'fusion: {colored: {model_sigma_m_s: 0.01}}') == \
        ((0.01, 0.01, 0.01), (0.004, 0.002, 0.08))  # what the configuration states wins
    assert model_sigma('identified.yaml', 'fusion: {model: {inflated_model_sigma_m_s: 0.2}}') \
        == ((0.003, 0.0003, 0.07), (0.2, 0.2, 0.2))
    # The manoeuvres' own error state (fusion.model.transient) takes the file's correlation
    # time there; without one, Algorithm 1's.
    def transient_tau(vehicle_file, extra='fusion: {model: {transient: true}}'):
        nav.write_text(f'interfaces: {{vehicle: {vehicle_file}}}\n{extra}')
        return fusion_config(load_nav_config(nav)).process_noise(inflated=True).transient_tau_s

    assert transient_tau('identified.yaml') == (60.0, 60.0, 300.0)
    vehicle['model']['manoeuvre_tau_s'] = [20.0, 10.0, 150.0]
    (tmp_path / 'identified.yaml').write_text(yaml.safe_dump(vehicle))
    assert transient_tau('identified.yaml') == (20.0, 10.0, 150.0)
    assert transient_tau('identified.yaml', 'fusion: {model: {transient_tau_s: 5.0}}') == \
        (5.0, 5.0, 5.0)
    # A file of an older identify: its sigma_m_s meant all flight, so it is refused, not read.
    vehicle['model']['turn_sigma_m_s'] = vehicle['model'].pop('manoeuvre_sigma_m_s')
    (tmp_path / 'older.yaml').write_text(yaml.safe_dump(vehicle))
    with pytest.raises(ConfigError, match=r'older.yaml: model.turn_sigma_m_s: .*identify again'):
        model_sigma('older.yaml')
