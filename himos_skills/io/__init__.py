"""Loading user files with positions kept, so validation errors can name file, line and key."""
