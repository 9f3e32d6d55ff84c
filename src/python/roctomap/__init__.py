"""roctomap: long-term semantic mapping with a 3D lidar (Recurrent-OctoMap).

The C++ pipeline from Python, numpy arrays in and out:

    import roctomap
    bundle = roctomap.load_bundle("bundle.h5")            # or Detector(...) / FusionLstm(...)
    m = roctomap.SemanticMap(bundle["map_config"], bundle["fusion"])
    day = roctomap.SemanticKittiSequence("data", "08")
    offset = roctomap.day_time_offset("data", "08")
    for i in range(len(day)):
        m.integrate(day[i], day.pose(i), day.time(i) + offset, detector=bundle["detector"])
    cells = m.cells(since=offset)                         # dict of arrays: centre, label, probs, ...

Errors are roctomap.Error (DataError for a bad file, WeightsError, InvalidArgument)
with the messages of the command line.
"""
from ._roctomap import *  # noqa: F401,F403
from ._roctomap import __version__  # noqa: F401
