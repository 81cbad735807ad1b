"""Jobs: one experiment as a job from Hydra overrides to files. Composition
(:mod:`.compose`), user law modules (:mod:`.user_laws`), the Python front door
(:mod:`.api`: ``vmsctl.run``, ``vmsctl.sweep``), a job's files (:mod:`.jobfiles`), the results
dataset (:mod:`.results_db`) and MLflow tracking (:mod:`.tracking`). The top layer of
``vmsctl``: imports the simulation below it, never ``benchmarks``.
"""
