"""The suite's ROS 2 nodes, one module each: thin wiring of ``wpg_core`` objects to topics."""
