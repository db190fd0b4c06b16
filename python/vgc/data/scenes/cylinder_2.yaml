# Cylinder 2 (paper, Section III-B): the Cylinder 1 scene from an easy start, the gripper
# already above the table in front of the row.
vgc_scene: 1
name: cylinder_2
robot: fetch
group: arm_with_torso
start:  # gripper at (0.6, -0.25, 0.95), pointing forward
  torso_lift_joint: 0.3861
  shoulder_pan_joint: 0.0738
  shoulder_lift_joint: 0.5559
  upperarm_roll_joint: -1.1442
  elbow_flex_joint: 1.9787
  forearm_roll_joint: 0.6173
  wrist_flex_joint: -2.0649
  wrist_roll_joint: 1.4417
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
