# No model error: the controller's M, C, g (gravity, buoyancy, joint springs) and linear D (the
# fluid's Stokes term, dof_damping) are MuJoCo's, exactly. Exact except for the terms the
# controller does not model, which every run lists in metrics.json "unmodelled" (fluid beyond
# the Stokes term, contacts, joint limits, frictionloss, ...; docs/known-model.md) and names in
# its warnings when they act.
defaults:
  - schema_model_error
  - _self_

name: none
inertia_scale: 1.0
coriolis_scale: 1.0
