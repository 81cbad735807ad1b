# The AIAUV of mjcf/aiauv/aiauv.xml (documented in mjcf/aiauv/README.md), with MuJoCo's quadratic fluid drag.
defaults:
  - schema_plant
  - _self_

name: aiauv
mjcf: mjcf/aiauv/aiauv.xml  # relative: to the working dir, then the project root
ee_site: ee
base_site: base
keyframe: c_shape
quadratic_drag: true
tuned_gain_set: tuned_aiauv  # controller.gain_set=tuned selects it
