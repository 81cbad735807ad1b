"""Simulation: one closed-loop run from a configuration to its metrics. The experiment
(:mod:`.experiment`), the scenario (:mod:`.scenario`), disturbances (:mod:`.disturbances`),
model uncertainty and sensing (:mod:`.uncertainty`), the loop (:mod:`.loop`) with its compiled
callback (:mod:`.compiled_callback`), the recorder and metrics (:mod:`.recorder`),
diagnostics and health (:mod:`.diagnostics`, :mod:`.health`), the saved time series and frames
(:mod:`.timeseries`, :mod:`.recording`), and the config checks (:mod:`.validate`).
"""
