# The CI variant of scenario uvms (tests/test_gate.py): 4 s, steady state after 3 s.
defaults:
  - uvms
  - _self_

name: uvms_short
duration: 4.0
transient: 3.0
