"""Control: one control evaluation, state in, actuator commands out. The task stack
(:mod:`.tasks`, :mod:`.references`), the hierarchy (7)-(11) (:mod:`.hierarchy`,
:mod:`.spectral`), the laws (:mod:`.laws`: the law base and registry, Table 1's laws, the
baselines) and the controller that runs them (:mod:`.controller`). Imports the plants, the
compiled kernels and the base modules, never the simulation above it.
"""
