"""Where the package's shared files (config/) are, installed or in a source checkout."""

import os
import sys

PACKAGE = 'formation_ros'


def share_directories():
    """Candidate share/formation_ros folders: a source checkout this code runs from (an
    editable install), the ament index, this prefix."""
    dirs = []
    src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if os.path.isfile(os.path.join(src, 'package.xml')):
        dirs.append(src)
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(get_package_share_directory(PACKAGE))
    except Exception:   # not installed through an ament index: try the others
        pass
    dirs.append(os.path.join(sys.prefix, 'share', PACKAGE))
    return dirs


def resolve_config(name):
    """A scenario file by path, or by name ('paper_outside') from the package's config/."""
    if os.path.isfile(name):
        return name
    if os.path.isdir(name):
        raise FileNotFoundError(f'{name}: is a directory; expected a scenario file (a ROS 2 '
                                'parameter file) or a name from config/')
    base = name if name.endswith(('.yaml', '.yml')) else name + '.yaml'
    for d in share_directories():
        cand = os.path.join(d, 'config', base)
        if os.path.isfile(cand):
            return cand
    raise FileNotFoundError(f'scenario {name!r}: no such file, and no {base} in the '
                            f'config/ of {PACKAGE}')
