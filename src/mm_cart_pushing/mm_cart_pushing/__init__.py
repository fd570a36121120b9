"""Cart EKF, cart motion and force planning (Ch. 6)"""
