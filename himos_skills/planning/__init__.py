"""Grid planning for the navigation skills: shortest paths, waypoints, and path following."""
