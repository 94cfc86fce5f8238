# sgolam.yaml with the authors' camera timing (issue #20; docs/mapping.md, "Frames"): teleported
# navigation draws only the robot's trace on the way and takes its frame where it arrives, an
# opening takes no frame until it is over; the local explorer's steps each take one, as before.
tree: sgolam_per_action
mode: eval
map: {frames: per_action}
root:
  include: sgolam.yaml
