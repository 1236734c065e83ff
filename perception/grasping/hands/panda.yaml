# The Franka Panda parallel gripper of pybullet_data (the hand links of the arm's URDF).
name: panda
urdf: pybullet_data:franka_panda/panda.urdf
links: [panda_hand, panda_leftfinger, panda_rightfinger, panda_grasptarget]
base_link: panda_hand
joints: [panda_finger_joint1, panda_finger_joint2]
touch_links: [panda_leftfinger, panda_rightfinger]
primary_link: panda_leftfinger
primary_contact:          # the centre of the left finger's flat pad (the hull face y = 0, z 36-54 mm), in panda_leftfinger's frame
  point: [0.0, 0.0, 0.045]
  normal: [0.0, -1.0, 0.0]  # out of the pad, towards the other finger
approach: [0.0, 0.0, 1.0]   # the hand moves along its z axis towards the object
open: [0.04, 0.04]
eigengrasps:
  - [-0.04, -0.04]          # both fingers close together
closing_steps: 40
grip_force: 70.0            # N, the Franka hand's maximum continuous grasp force (thesis 5.1)
