"""panodic.surface"""
