# Box Table (paper, Section III-B): three 15 x 15 x 6 cm boxes on a table, the target occluded
# by the box in front of it; the arm starts tucked.
vgc_scene: 1
name: box_table
robot: fetch
group: arm_with_torso
start: tuck
target: box_target
fixed_grasp: {face: front, theta: 1.2, s: 0.03}
objects:
  - id: table
    type: box
    dimensions: [0.8, 1.6, 0.72]
    pose: {position: [1.0, 0.0, 0.36], quaternion_xyzw: [0, 0, 0, 1]}
  - id: box_front
    type: box
    dimensions: [0.15, 0.06, 0.15]
    pose: {position: [0.72, 0.0, 0.795], quaternion_xyzw: [0, 0, 0, 1]}
  - id: box_target
    type: box
    dimensions: [0.15, 0.06, 0.15]
    pose: {position: [0.92, 0.0, 0.795], quaternion_xyzw: [0, 0, 0, 1]}
  - id: box_side
    type: box
    dimensions: [0.15, 0.06, 0.15]
    pose: {position: [0.85, 0.3, 0.795], quaternion_xyzw: [0, 0, 0.3826834, 0.9238795]}
