# A work cell for the panda (example-robot-data), in the robot's base frame [m, rad].
# The arm stands on the table top: its base link does not move, so it is not tested
# against the table, every other link is. A camera post stands on the table to the
# arm's front right, where some elbow-out postures swing through.
obstacles:
  - name: table
    shape: box
    size: [1.4, 1.0, 0.04]        # full sides along x, y, z
    position: [0.35, 0.0, -0.02]  # its top face is z = 0, where the base stands
  - name: post
    shape: cylinder               # axis along its own z
    radius: 0.03
    length: 1.0
    position: [0.20, -0.35, 0.50] # from the table top up to z = 1.0
    rpy: [0.0, 0.0, 0.0]
