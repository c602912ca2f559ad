"""panodic.rigs"""
