"""MuJoCo hardware substitute: physics at 1 kHz, sensors, /clock, scenario events"""
