# The CI variant of scenario space: 7 s, steady state after the same 5 s transient.
defaults:
  - space
  - _self_

name: space_short
duration: 7.0
transient: 5.0
