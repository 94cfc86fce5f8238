# Hand-made test apartment: two 4x4 m rooms joined by one 0.9 m doorway with a door at x = 4.
name: two_rooms
split: seen
rooms:
  - {name: left, kind: living_room, min: [0, 0], max: [4, 4]}
  - {name: right, kind: bedroom, min: [4, 0], max: [8, 4]}
walls:
  - {start: [0, 0], end: [8, 0]}
  - {start: [8, 0], end: [8, 4]}
  - {start: [8, 4], end: [0, 4]}
  - {start: [0, 4], end: [0, 0]}
  - {start: [4, 0], end: [4, 1.55]}
  - {start: [4, 2.45], end: [4, 4]}
doors:
  - {name: d0, hinge: [4, 1.55], yaw: 1.5707963, width: 0.9, opens: right}
furniture:
  - {name: table, center: [2, 3], size: [1.2, 0.8, 0.75]}
container_areas:
  - {start: [0.4, 0.31], end: [3.5, 0.31], facing: 1.5707963}
  - {start: [4.5, 3.69], end: [7.5, 3.69], facing: -1.5707963}
