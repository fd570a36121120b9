"""Event-based coordination: motion reference s, EE and base references, teleop (Ch. 5)"""
