"""panodic.io"""
