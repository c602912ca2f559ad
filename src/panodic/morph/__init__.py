"""panodic.morph"""
