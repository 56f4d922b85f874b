"""Scenario parameters on a node: declared from the core's schema with descriptors, read back
flat, validated by the core. A bad file stops the node with a message naming the parameter."""

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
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


def bounds_text(prm):
    """The core's bounds of a Param in words (a descriptor's range is inclusive and the
    core's are mostly exclusive, so the description carries them)."""
    out = []
    if prm.low is not None:
        out.append(f"{'>' if prm.low_open else '>='} {prm.low:g}")
    if prm.high is not None:
        out.append(f'< {prm.high:g}')
    return f" ({' and '.join(out)})" if out else ''


def descriptor(prm, read_only=True):
    """A ParameterDescriptor for a core Param: its description with the bounds, its type.
    (No floating_point_range: rcl's ranges are inclusive; the core checks the bounds.)"""
    return ParameterDescriptor(description=prm.description + bounds_text(prm),
                               type=_TYPES[prm.kind][1], read_only=read_only)


def declare_scenario(node):
    """Declare the scenario parameters and return the validated core Scenario.

    The node is made with ``automatically_declare_parameters_from_overrides`` (common.
    NODE_OPTIONS), so what the file and the command line gave is declared already, as
    given: it is read back as it is and the core checks it, exactly as the offline runner
    reads the same file; the rest is declared once, with its default. Raises ScenarioError
    naming the first parameter that is missing, unknown, of the wrong type or out of bounds.
    """
    from ..core.scenario import SCENARIO_PARAMETERS
    from .node_params import ALL
    given = node.get_parameters_by_prefix('')
    if 'robots' not in given:
        node.declare_parameter('robots', _TYPES['string_array'][0],
                               descriptor(SCENARIO_PARAMETERS['robots']))
    robots = node.get_parameter('robots').value
    if robots is None:
        raise ScenarioError('robots: missing; pass the scenario file with --params-file')
    flat = {'robots': list(robots) if isinstance(robots, (list, tuple)) else robots}
    schema = parameter_schema(flat)
    own = ALL | {'use_sim_time', 'start_type_description_service'}
    unknown = sorted(k for k in given if k not in schema and k not in own)
    if unknown:
        raise ScenarioError(f'{unknown[0]}: unknown parameter for this scenario')
    for key, prm in schema.items():
        if key == 'robots':
            continue
        if key not in given:
            node.declare_parameter(key, _TYPES[prm.kind][0] if prm.default is None else
                                   prm.default, descriptor(prm))
        try:
            value = node.get_parameter(key).value
        except ParameterUninitializedException:
            continue                # missing: the core's check names it
        if prm.kind.endswith('array') and not isinstance(value, (str, bool, int, float)):
            value = list(value)         # rclpy gives arrays as array.array or list
        if value is not None:
            flat[key] = value
    return scenario_from_parameters(flat)


def declare_own(node, spec):
    """A node's own parameters: {name: (default, description)}; returns {name: value}.
    Each is declared once (a value the file or the command line gave is declared already)."""
    given = node.get_parameters_by_prefix('')
    out = {}
    for name, (default, text) in spec.items():
        if name not in given:
            node.declare_parameter(name, default, ParameterDescriptor(description=text))
        value = node.get_parameter(name).value
        if isinstance(default, (bool, str)):
            ok = type(value) is type(default)
        else:                       # a number: an integer given for a double is fine
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not ok:
            raise ScenarioError(f'{name}: expected {type(default).__name__}, got {value!r}')
        out[name] = float(value) if isinstance(default, float) else value
    return out
