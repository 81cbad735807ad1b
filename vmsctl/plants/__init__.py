"""Plants: the MuJoCo model handle (:mod:`.plant`), its known model terms (:mod:`.dynamics`,
:mod:`.known_model`), the actuator map and allocation (:mod:`.allocation`), the actuator
authority per DoF (:mod:`.authority`), and the MJCF generators of the three models
(:mod:`.generators`). Imports only the base modules (``vmsctl.errors``, ``vmsctl.config``).
"""
