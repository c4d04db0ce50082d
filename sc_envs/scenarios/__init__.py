"""Mission geometry: orbits, ground targets, pointing schedules."""
