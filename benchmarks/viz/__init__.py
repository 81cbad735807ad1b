"""Video and playback: render a run's frames to mp4 / gif (:mod:`.render`,
``python -m benchmarks.render``), replay them in MuJoCo's viewer (:mod:`.replay`,
``python -m benchmarks.replay``), both over :mod:`.playback`; docs/video.md.
"""
