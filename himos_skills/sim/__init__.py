"""The PyBullet side: apartments, articulated doors and containers, targets, robots, camera."""
