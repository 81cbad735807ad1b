# The UVMS of mjcf/uvms/uvms.xml (documented in mjcf/uvms/README.md): a BlueROV2 Heavy (8 T200
# thrusters, asymmetric limits [-40.2, 50] N) carrying a Reach Alpha 5 arm (joints E, D, C, B;
# the jaw left out), 10 DoF, fresh water. Its gain sets are `uvms` (conf/controller/*.yaml).
defaults:
  - schema_plant
  - _self_

name: uvms
mjcf: mjcf/uvms/uvms.xml
ee_site: ee
base_site: base
keyframe: work
quadratic_drag: true
gain_set: uvms
tuned_gain_set: tuned_uvms  # controller.gain_set=tuned selects it
