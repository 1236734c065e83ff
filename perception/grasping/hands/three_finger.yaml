# Our three-finger hand (three_finger.urdf): a thumb opposing two fingers on an 80 x 80 x 20 mm palm.
# Joint angles: positive flexes a finger towards the opposing side (thumb towards +y, fingers towards -y).
name: three_finger
urdf: three_finger.urdf
base_link: palm
joints: [thumb_proximal_joint, thumb_distal_joint, index_proximal_joint, index_distal_joint,
         middle_proximal_joint, middle_distal_joint]
touch_links: [thumb_distal, index_distal, middle_distal]
primary_link: thumb_distal
primary_contact:          # the thumb's pad near its tip, in thumb_distal's frame (the box face at y = +8 mm)
  point: [0.0, 0.008, 0.025]
  normal: [0.0, 1.0, 0.0]   # out of the pad, towards the two fingers
approach: [0.0, 0.0, 1.0]   # the palm normal: the fingers grow along +z
open: [-0.3, 0.0, -0.3, 0.0, -0.3, 0.0]   # straight fingers splayed out: ~90 mm between the pads
eigengrasps:
  - [1.5, 1.2, 1.5, 1.2, 1.5, 1.2]        # e0 power: proximal and distal flex together, wrapping the object
  - [0.52, 0.2, 0.52, 0.2, 0.52, 0.2]     # e1 pinch: mostly proximal; the fingertip pads meet at a = 1
closing_steps: 40
grip_force: 30.0            # N, the squeeze a lift test may apply
