# The ETS-VII space manipulator of mjcf/space/space.xml (documented in mjcf/space/README.md): a
# 2552 kg free-flying base with six body-axis wrench actuators and a 6-DoF arm, 12 DoF, no gravity,
# no fluid. Its gain sets are `space` (conf/controller/*.yaml).
defaults:
  - schema_plant
  - _self_

name: space
mjcf: mjcf/space/space.xml
ee_site: ee
base_site: base
keyframe: work
quadratic_drag: false
linear_damping: false
gain_set: space
tuned_gain_set: tuned_space  # controller.gain_set=tuned selects it
