"""mapf-gym: execute MAPF plans on simulated differential-drive robots."""
