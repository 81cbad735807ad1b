# The CI variant of scenario uvms: 7 s, steady state after the same 5 s transient.
defaults:
  - uvms
  - _self_

name: uvms_short
duration: 7.0
transient: 5.0
