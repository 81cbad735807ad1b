"""MJCF generators, one module per model, over one XML writer (:mod:`.xml`):

- :mod:`.aiauv`: the eel-like AIAUV snake of the paper (``mjcf/aiauv/aiauv.xml``);
- :mod:`.uvms`: the vehicle with a manipulator (``mjcf/uvms/uvms.xml``);
- :mod:`.space`: the free-floating space manipulator (``mjcf/space/space.xml``).

Each runs as ``python -m vmsctl.plants.generators.<model>`` (docs/plants.md).
"""
