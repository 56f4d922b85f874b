"""The safety geometry as visualization_msgs/MarkerArray (frame 'world'): each robot's
circles D and D + d, the communication disk R_bar about the reference, and for every robot
in l-l its singular line, P_x and the accessible area."""

import math

from geometry_msgs.msg import Point
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from ..core.accessible_area import accessible_area_polygon
from ..core.ll_control import point_ahead
from .wire import WORLD_FRAME, set_stamp

COLORS = [(0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
          (0.58, 0.4, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5)]


def _marker(ns, mid, namespace, kind, rgb, alpha=1.0, width=0.08):
    m = Marker()
    set_stamp(m.header.stamp, ns)
    m.header.frame_id = WORLD_FRAME
    m.ns, m.id, m.type, m.action = namespace, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = width
    m.color.r, m.color.g, m.color.b = rgb
    m.color.a = alpha
    return m


def _ring(cx, cy, radius, n=48):
    return [Point(x=float(cx + radius * math.cos(a)), y=float(cy + radius * math.sin(a)))
            for a in (2 * math.pi * k / n for k in range(n + 1))]


def safety_markers(ns, sc, poses, modes):
    out = MarkerArray()
    ref = poses[sc.reference.name]
    disk = _marker(ns, 0, 'communication_range', Marker.LINE_STRIP, (0.8, 0.1, 0.1), 0.6)
    disk.points = _ring(ref[0], ref[1], sc.R_bar, 120)
    out.markers.append(disk)
    for i, rb in enumerate(sc.robots):
        x, y, _ = poses[rb.name]
        rgb = COLORS[i % len(COLORS)]
        body = _marker(ns, i, 'body_D', Marker.LINE_STRIP, rgb)
        body.points = _ring(x, y, sc.D)
        clear = _marker(ns, i, 'clearance_D_plus_d', Marker.LINE_STRIP, rgb, 0.5, 0.04)
        clear.points = _ring(x, y, sc.D + sc.d)
        out.markers += [body, clear]
        asg = modes.get(rb.name)
        for kind, ids in (('singular_line', Marker.LINE_LIST), ('target_P_x', Marker.SPHERE),
                          ('accessible_area', Marker.LINE_STRIP)):
            m = _marker(ns, i, kind, ids, rgb, 0.8, 0.6 if kind == 'target_P_x' else 0.06)
            if asg is None:
                m.action = Marker.DELETE
            elif kind == 'singular_line':
                a, b = poses[asg.leaders[0]], poses[asg.leaders[1]]
                dx, dy = b[0] - a[0], b[1] - a[1]
                norm = math.hypot(dx, dy) or 1.0
                ext = 2.0 * sc.R_bar / norm
                m.points = [Point(x=float(a[0] - ext * dx), y=float(a[1] - ext * dy)),
                            Point(x=float(b[0] + ext * dx), y=float(b[1] + ext * dy))]
            elif kind == 'target_P_x':
                m.pose.position.x, m.pose.position.y = map(float, asg.target)
            else:
                poly = accessible_area_polygon(ref, poses[asg.leaders[0]], poses[asg.leaders[1]],
                                               point_ahead(poses[rb.name], sc.D), sc.R_bar)
                m.points = [Point(x=float(px), y=float(py)) for px, py in poly]
            out.markers.append(m)
    return out


def distances_message(links):
    """Every pairwise distance as std_msgs/Float64MultiArray, for plots (Foxglove): data[k] is
    the k-th pair in the scenario's robot order; the dimension's label names them."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=','.join(f'{a}-{b}' for a, b in links),
                                          size=len(links), stride=len(links))]
    msg.data = [float(d) for _, d in links.values()]
    return msg
