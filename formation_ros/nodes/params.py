"""Scenario parameters on a node: declared from the core's schema with descriptors, read back
flat, validated by the core. A bad file stops the node with a message naming the parameter."""

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from ..core.scenario import ScenarioError, parameter_schema, scenario_from_parameters

_TYPES = {
    'double': (Parameter.Type.DOUBLE, ParameterType.PARAMETER_DOUBLE),
    'integer': (Parameter.Type.INTEGER, ParameterType.PARAMETER_INTEGER),
    'string': (Parameter.Type.STRING, ParameterType.PARAMETER_STRING),
    'double_array': (Parameter.Type.DOUBLE_ARRAY, ParameterType.PARAMETER_DOUBLE_ARRAY),
    'string_array': (Parameter.Type.STRING_ARRAY, ParameterType.PARAMETER_STRING_ARRAY),
    'bool': (Parameter.Type.BOOL, ParameterType.PARAMETER_BOOL),
}


def descriptor(prm, read_only=True):
    """A ParameterDescriptor for a core Param: description, type, range where it has one."""
    desc = ParameterDescriptor(description=prm.description, type=_TYPES[prm.kind][1],
                               read_only=read_only)
    if prm.kind == 'double' and (prm.low is not None or prm.high is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=prm.low if prm.low is not None else -1e300,
            to_value=prm.high if prm.high is not None else 1e300, step=0.0)]
    return desc


def declare_scenario(node):
    """Declare the scenario parameters and return the validated core Scenario.

    Raises ScenarioError naming the first parameter that is missing, unknown or out of bounds.
    """
    overrides = set(node._parameter_overrides)      # rclpy keeps the file's values here
    from ..core.scenario import SCENARIO_PARAMETERS
    robots_prm = SCENARIO_PARAMETERS['robots']
    node.declare_parameter('robots', _TYPES['string_array'][0], descriptor(robots_prm))
    robots = node.get_parameter('robots').value
    flat = {'robots': list(robots) if robots is not None else None}
    if flat['robots'] is None:
        raise ScenarioError('robots: missing; pass the scenario file with --params-file')
    schema = parameter_schema(flat)
    from .node_params import ALL
    own = ALL | {'use_sim_time'}
    unknown = sorted(k for k in overrides if k not in schema and k not in own)
    if unknown:
        raise ScenarioError(f'{unknown[0]}: unknown parameter for this scenario')
    for key, prm in schema.items():
        if key == 'robots':
            continue
        initial = _TYPES[prm.kind][0] if prm.default is None else prm.default
        try:
            node.declare_parameter(key, initial, descriptor(prm))
        except Exception as exc:
            if key not in overrides:
                raise ScenarioError(f'{key}: {exc}') from None
            # out of the descriptor's range: read it anyway, so that the core's check below
            # refuses it with the bound it breaks (the same message as the offline runner)
            try:
                node.declare_parameter(key, initial, ParameterDescriptor(
                    description=prm.description, type=_TYPES[prm.kind][1], read_only=True))
            except Exception as exc2:           # the wrong type: rclpy names it
                raise ScenarioError(f'{key}: {exc2}') from None
        try:
            value = node.get_parameter(key).value
        except ParameterUninitializedException:
            continue                # missing: the core's check names it
        if value is not None:
            flat[key] = list(value) if prm.kind.endswith('array') else value
    return scenario_from_parameters(flat)


def declare_own(node, spec):
    """A node's own parameters: {name: (default, description)}; returns {name: value}."""
    out = {}
    for name, (default, text) in spec.items():
        node.declare_parameter(name, default, ParameterDescriptor(description=text))
        out[name] = node.get_parameter(name).value
    return out
