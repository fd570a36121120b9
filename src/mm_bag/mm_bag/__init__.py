"""mm_bag: ``mm-bag info``, ``export`` and ``play`` for the stack's rosbag2-style MCAP recordings
(see docs/mm_bag.md)."""
