"""Non-time-based base tracking (Ch. 2-3) and base reference/force modes (Ch. 5-6)"""
