# greedy.yaml with sparse frames (issue #20; docs/mapping.md, "Frames"): teleported navigation
# takes a frame at every 4th waypoint (2 m, inside the camera's range) and where it arrives,
# drawing the robot's trace at every one; an opening takes its frame when it is over; the
# local explorer's steps each take one, as before.
tree: greedy_sparse
mode: eval
map: {frames: sparse}
root:
  include: greedy.yaml
