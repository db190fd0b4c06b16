# Box Shelf (paper, Section III-B): three large boxes (25 x 25 x 8 cm, standing) in a row on the
# middle board of a shelf, the middle one the target; the arm starts reaching into the
# compartment below. The board above leaves no room for a grasp from the top.
vgc_scene: 1
name: box_shelf
robot: fetch
group: arm_with_torso
start:  # gripper inside the lower compartment, beneath the target
  torso_lift_joint: 0.1889
  shoulder_pan_joint: -0.2676
  shoulder_lift_joint: 0.9165
  upperarm_roll_joint: -1.2249
  elbow_flex_joint: -0.9451
  forearm_roll_joint: 1.8463
  wrist_flex_joint: -0.7141
  wrist_roll_joint: -1.0994
target: box_target
fixed_grasp: {face: front, theta: 0.0, s: 0.0}
objects:
  - id: shelf_base
    type: box
    dimensions: [0.4, 1.0, 0.4]
    pose: {position: [0.95, 0.0, 0.2], quaternion_xyzw: [0, 0, 0, 1]}
  - id: shelf_middle_board
    type: box
    dimensions: [0.4, 1.0, 0.02]
    pose: {position: [0.95, 0.0, 0.79], quaternion_xyzw: [0, 0, 0, 1]}
  - id: shelf_top_board
    type: box
    dimensions: [0.4, 1.0, 0.02]
    pose: {position: [0.95, 0.0, 1.24], quaternion_xyzw: [0, 0, 0, 1]}
  - id: shelf_left_wall
    type: box
    dimensions: [0.4, 0.02, 1.25]
    pose: {position: [0.95, 0.51, 0.625], quaternion_xyzw: [0, 0, 0, 1]}
  - id: shelf_right_wall
    type: box
    dimensions: [0.4, 0.02, 1.25]
    pose: {position: [0.95, -0.51, 0.625], quaternion_xyzw: [0, 0, 0, 1]}
  - id: shelf_back
    type: box
    dimensions: [0.02, 1.04, 1.25]
    pose: {position: [1.16, 0.0, 0.625], quaternion_xyzw: [0, 0, 0, 1]}
  - id: box_left
    type: box
    dimensions: [0.25, 0.08, 0.25]
    pose: {position: [0.905, 0.15, 0.925], quaternion_xyzw: [0, 0, 0, 1]}
  - id: box_target
    type: box
    dimensions: [0.25, 0.08, 0.25]
    pose: {position: [0.905, 0.0, 0.925], quaternion_xyzw: [0, 0, 0, 1]}
  - id: box_right
    type: box
    dimensions: [0.25, 0.08, 0.25]
    pose: {position: [0.905, -0.15, 0.925], quaternion_xyzw: [0, 0, 0, 1]}
