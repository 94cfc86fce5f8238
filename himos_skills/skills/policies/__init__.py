"""Low-level policies the local exploration skill can run."""
