# Expert labelling of good finger-tip regions per object class and task (thesis 4.6.3,
# Table 2), read by perception/grasping/regions.py.
#
# classes: <class>: <task>: a list of rules; a surface point is good when any rule holds.
# A rule names one mesh part (perception/objects.py) and may narrow it with
#   link: [a, b]      keypoint names; with from / to (either may be left out, meaning
#   from: f, to: t    unbounded): f <= ((p - a) . (b - a)) / |b - a|^2 <= t, the fraction
#                     of the point's projection onto the segment a -> b
#   z_above: h        p.z >= lowest + h * (highest - lowest) of the part (resting pose)
#   clear_of: part    the point is more than `clearance` metres from that part's surface
#   clearance: d      (default 0.02, a Franka finger's width)
# Every region is a place where a parallel gripper of 80 mm opening can put its two
# finger tips on opposite faces of the part: narrower than ~75 mm across there.
#
# transfer: <target class>: <source class>: {target keypoint: source keypoint} relabels a
# source class's task model for the target class (thesis H2); the source's links must map
# onto links of the target.

classes:
  screwdriver:               # handle Ø ~28 mm, shaft Ø ~6 mm
    tool_use:                # the handle, keeping off its rounded end and the ferrule
      - {part: handle, link: [handle_end, handle_shaft], from: 0.1, to: 0.9}
    handover:                # the shaft, presenting the handle to the person
      - {part: shaft}
  cup:                       # body Ø 70-90 mm: too wide to span, so the rim wall
    tool_use:                # pour: the handle, leaving the rim free
      - {part: handle}
    handover:                # the rim wall (upper 35 %), one finger inside, one outside,
      - {part: body, z_above: 0.65, clear_of: handle, clearance: 0.02}   # handle left free
  hammer:                    # handle ~32 x 22 mm, head block ~30 x 26 mm
    tool_use:                # the lower half of the handle, near its end
      - {part: handle, link: [handle_end, head_centre], from: 0.05, to: 0.5}
    handover:                # the head, presenting the handle
      - {part: head}
  spoon:                     # handle ~13 x 4 mm, bowl ~34 x 12 mm across
    tool_use:                # the far half of the handle from the bowl
      - {part: handle, link: [handle_end, neck], from: 0.05, to: 0.5}
    handover:                # the neck and the bowl's rear, presenting the handle end
      - {part: handle, link: [handle_end, neck], from: 0.6}
      - {part: bowl, link: [neck, bowl_tip], to: 0.6}
  brush:                     # handle ~22 x 13 mm, head ~48 x 22 mm
    tool_use:                # the handle, off its end and the joint with the head
      - {part: handle, link: [handle_end, handle_head], from: 0.1, to: 0.9}
    handover:                # the head (not the bristles), presenting the handle
      - {part: head}
  dustpan:                   # handle ~24 x 18 mm, pan walls 3.5 mm plate
    tool_use:                # the handle, off its end and its mount on the back wall
      - {part: handle, link: [handle_end, handle_pan], from: 0.1, to: 0.9}
    handover:                # the upper half of the back wall and sides (both faces),
      - {part: pan, z_above: 0.5, clear_of: handle, clearance: 0.02}   # handle left free

transfer:
  brush:
    screwdriver: {handle_end: handle_end, handle_head: handle_shaft, head_tip: shaft_tip}
  dustpan:
    screwdriver: {handle_end: handle_end, handle_pan: handle_shaft, pan_front: shaft_tip}
