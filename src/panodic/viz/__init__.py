"""panodic.viz"""
