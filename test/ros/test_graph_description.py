"""The nodes subscribe and publish what ``io.graph`` says, so the graph built from it is theirs."""

from importlib import import_module

import pytest

from model_aided_nav.core.switch import SwitchConfig
from model_aided_nav.io.graph import GRAPH, started

INFRASTRUCTURE = {'/parameter_events', '/rosout', '/clock', '/tf', '/tf_static'}


def topics_of(entities):
    return {e.topic_name for e in entities} - INFRASTRUCTURE


@pytest.mark.parametrize('name', list(GRAPH))
def test_each_node_subscribes_and_publishes_what_the_graph_says(ros_context, name):
    node = import_module(f'model_aided_nav.nodes.{name}').NODE(context=ros_context)
    try:
        described = GRAPH[name]
        assert node.get_name() == name
        # The switch subscribes the one model topic its mode reads, of the ones described.
        assert topics_of(node.subscriptions) <= {f'/{t}' for t in described.inputs}
        assert topics_of(node.subscriptions) & {f'/{t}' for t in described.inputs}
        assert {f'/{t}' for t in described.outputs} <= topics_of(node.publishers)
    finally:
        node.destroy_node()


def test_the_model_source_runs_when_the_mode_reads_it():
    def names(**switch):
        return [n.name for n in started(SwitchConfig(**switch))]
    assert names(mode='dvl') == ['fusion_node', 'ins_node', 'aiding_switch_node']
    assert names(mode='model')[-1] == 'vehicle_model_node'
    assert names(mode='dl')[-1] == 'surge_estimator_node'
    assert names(mode='auto', model_source='dl')[-1] == 'surge_estimator_node'
