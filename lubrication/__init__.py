"""lubrication package."""
