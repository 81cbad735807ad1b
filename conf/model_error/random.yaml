# A random model error (vmsctl/uncertainty.py): the controller's own copy of the model with
# every link's mass, principal inertias and COM, every buoyancy carrier's volume and CB, each
# known linear-damping coefficient (fluid, and each dof's dof_damping), each joint spring's
# stiffness (static_spread) and each actuator gain perturbed independently:
# factors 1 + spread U(-1, 1), offsets length_scale spread U(-1, 1) per axis; seeded.
# The controller's M, C, g, D all come from it; the plant stays the true one.
defaults:
  - schema_model_error
  - _self_

name: random
kind: random
inertia_scale: 1.0
coriolis_scale: 1.0
spread: 0.4  # +-40 %
length_scale: 0.02  # m (the AIAUV's CG-CB distance)
static_spread: 0.02  # +-2 % on each link's weight and buoyancy (volume)
seed: ${seed}
