# The paper's 40 % model error: the controller uses 1.4 M and 1.4 C; its linear D (the fluid's
# Stokes term, dof_damping) and g (gravity, buoyancy, joint springs) stay exact, the rest is
# unmodelled in every case (docs/known-model.md).
defaults:
  - schema_model_error
  - _self_

name: paper
inertia_scale: 1.4
coriolis_scale: 1.4
