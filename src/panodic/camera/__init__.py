"""panodic.camera"""
