# The CI variant of scenario space (tests/test_gate.py): 4 s, steady state after 3 s.
defaults:
  - space
  - _self_

name: space_short
duration: 4.0
transient: 3.0
