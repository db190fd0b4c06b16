# Cylinder 1 (paper, Section III-B): three small cylinders in a row on a table, the middle one
# the target; its neighbours block the side approaches. The arm starts tucked.
vgc_scene: 1
name: cylinder_1
robot: fetch
group: arm_with_torso
start: tuck
target: cylinder_target
fixed_grasp: {face: round, theta: 0.0, s: -0.01, alpha: 0.0}
objects:
  - id: table
    type: box
    dimensions: [0.8, 1.6, 0.72]
    pose: {position: [1.0, 0.0, 0.36], quaternion_xyzw: [0, 0, 0, 1]}
  - id: cylinder_left
    type: cylinder
    dimensions: [0.12, 0.03]
    pose: {position: [0.75, 0.11, 0.78], quaternion_xyzw: [0, 0, 0, 1]}
  - id: cylinder_target
    type: cylinder
    dimensions: [0.12, 0.03]
    pose: {position: [0.75, 0.0, 0.78], quaternion_xyzw: [0, 0, 0, 1]}
  - id: cylinder_right
    type: cylinder
    dimensions: [0.12, 0.03]
    pose: {position: [0.75, -0.11, 0.78], quaternion_xyzw: [0, 0, 0, 1]}
