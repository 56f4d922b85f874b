"""Recording, reading and recovering rosbag2 (MCAP) bags of a run."""
