"""The safety geometry as visualization_msgs/MarkerArray (frame 'world'): each robot's
circles D and D + d, the communication disk R_bar about the reference, and for every robot
in l-l its singular line, P_x and the accessible area. Written as raw CDR (cdr.MarkerData):
rclpy builds such a message slowly (docs/performance.md)."""

import math

from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker

from ..core.accessible_area import accessible_area_polygon
from ..core.ll_control import point_ahead
from ..wire.cdr import MarkerData, encode_marker_array
from ..wire.messages import WORLD_FRAME

COLORS = [(0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
          (0.58, 0.4, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5)]


def _marker(mid, namespace, kind, rgb, alpha=1.0, width=0.08, points=(),
            position=(0.0, 0.0, 0.0), action=Marker.ADD):
    return MarkerData(namespace, mid, kind, action, position=position,
                      scale=(width, width, width), color=(*rgb, alpha), points=points)


def _ring(cx, cy, radius, n=48):
    return tuple((float(cx + radius * math.cos(a)), float(cy + radius * math.sin(a)), 0.0)
                 for a in (2 * math.pi * k / n for k in range(n + 1)))


def safety_markers(ns, sc, poses, modes):
    """The MarkerArray of the safety geometry at ``ns``, as CDR bytes (cdr.MarkerData)."""
    ref = poses[sc.reference.name]
    out = [_marker(0, 'communication_range', Marker.LINE_STRIP, (0.8, 0.1, 0.1), 0.6,
                   points=_ring(ref[0], ref[1], sc.R_bar, 120))]
    for i, rb in enumerate(sc.robots):
        x, y, _ = poses[rb.name]
        rgb = COLORS[i % len(COLORS)]
        out.append(_marker(i, 'body_D', Marker.LINE_STRIP, rgb, points=_ring(x, y, sc.D)))
        out.append(_marker(i, 'clearance_D_plus_d', Marker.LINE_STRIP, rgb, 0.5, 0.04,
                           points=_ring(x, y, sc.D + sc.d)))
        assignment = modes.get(rb.name)
        for kind, ids in (('singular_line', Marker.LINE_LIST), ('target_P_x', Marker.SPHERE),
                          ('accessible_area', Marker.LINE_STRIP)):
            width = 0.6 if kind == 'target_P_x' else 0.06
            if assignment is None:
                out.append(_marker(i, kind, ids, rgb, 0.8, width, action=Marker.DELETE))
            elif kind == 'singular_line':
                a, b = poses[assignment.leaders[0]], poses[assignment.leaders[1]]
                dx, dy = b[0] - a[0], b[1] - a[1]
                norm = math.hypot(dx, dy) or 1.0
                ext = 2.0 * sc.R_bar / norm
                out.append(_marker(i, kind, ids, rgb, 0.8, width, points=(
                    (float(a[0] - ext * dx), float(a[1] - ext * dy), 0.0),
                    (float(b[0] + ext * dx), float(b[1] + ext * dy), 0.0))))
            elif kind == 'target_P_x':
                px, py = map(float, assignment.target)
                out.append(_marker(i, kind, ids, rgb, 0.8, width, position=(px, py, 0.0)))
            else:
                lead_a, lead_b = assignment.leaders
                poly = accessible_area_polygon(ref, poses[lead_a], poses[lead_b],
                                               point_ahead(poses[rb.name], sc.D), sc.R_bar)
                out.append(_marker(i, kind, ids, rgb, 0.8, width,
                                   points=tuple((float(px), float(py), 0.0) for px, py in poly)))
    return encode_marker_array(ns, WORLD_FRAME, out)


def distances_message(links):
    """Every pairwise distance as std_msgs/Float64MultiArray, for plots (Foxglove): data[k] is
    the k-th pair in the scenario's robot order; the dimension's label names them."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=','.join(f'{a}-{b}' for a, b in links),
                                          size=len(links), stride=len(links))]
    msg.data = [float(d) for _, d in links.values()]
    return msg
