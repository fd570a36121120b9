"""1 kHz singularity-free hybrid PUMA 560 controller (Ch. 4)"""
